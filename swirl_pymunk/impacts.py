"""Two-body impacts in pymunk: the harness behind the engine's impact probe and the benchmarks. CGS units.

Two kinds of measurement, both on a dish at rest (amplitude 0):

* :func:`probe` (the engine contract's ``impacts``, used by ``swirl stress``): restitution of a head-on
  disk-disk and disk-wall impact (the wall struck mid-segment of the kinematic ring) against the Scene's
  e, and the spin an oblique wall impact (v_n = 10 cm/s, slip 1 cm/s, mu = 0.5) leaves;
* :func:`errors` (``swirl bench accuracy``): relative errors against the closed forms of a head-on
  disk-disk impact, a radial wall strike half-way between a ring vertex and a segment middle (where the
  faceting tilts the normal: ``wall_kick`` is the sideways speed it gives, over the impact speed) and a
  sliding oblique strike on a long straight wall (spin = -mu (1 + e) v_n m r / I).
"""

from __future__ import annotations

import math

import numpy as np

from reference_dem.scene import Scene

from .config import PymunkConfig
from .engine import run_steps, simulate
from .space import COLUMNS, add_disk, add_wall, build_space, materials, new_space

#: Impact speed [cm/s] and dish radius [cm] of the probe's set-ups.
PROBE_SPEED = 10.0
PROBE_DISH_RADIUS = 20.0


def two_body_rows(scene: Scene, config: PymunkConfig, pos, vel, duration: float) -> np.ndarray:
    """Body rows (:meth:`PymunkSystem.read`, (N+1, 6), row 0 the dish) after ``duration`` [s] (at least 4
    steps) from lab-frame ``pos`` [cm] and ``vel`` [cm/s] (N, 2); no checks, no validation of dt."""
    system = build_space(scene, config, np.asarray(pos, float), np.asarray(vel, float))
    run_steps(system, 0, max(4, math.ceil(duration / config.dt)))
    return system.read()


def probe(config: PymunkConfig, stiffness: float | None = None) -> dict[str, float]:
    """Head-on disk-disk and disk-wall restitution and the oblique-impact spin at ``config``.

    Returns ``e_disk``, ``e_wall`` (measured restitution), ``e_disk_err``, ``e_wall_err`` (relative errors
    against the Scene's), ``spin`` [rad/s]. ``stiffness`` [dyn/cm] (default the paper's Y) only sets the
    Scene's restitution through gamma_N and Y, which pymunk is configured with.
    """
    stiffness = Scene().stiffness if stiffness is None else stiffness
    out: dict[str, float] = {}
    big_r = PROBE_DISH_RADIUS
    phi = math.pi / config.wall_segments  # a segment's midpoint
    nrm = np.array([math.cos(phi), math.sin(phi)])
    tan = np.array([-nrm[1], nrm[0]])
    c = COLUMNS["vel"]
    v0 = PROBE_SPEED
    for kind, mu, slip in (("disk", 0.0, 0.0), ("wall", 0.0, 0.0), ("oblique", 0.5, 1.0)):
        sc = Scene(n=2 if kind == "disk" else 1, amplitude=0.0, dish_radius=big_r, mu_disk=mu, mu_wall=mu,
                   stiffness=stiffness)  # fmt: skip
        r = sc.disk_radius
        if kind == "disk":
            pos = [[-(r + 0.01), 0.0], [r + 0.01, 0.0]]
            vel = [[v0 / 2, 0.0], [-v0 / 2, 0.0]]
        else:
            pos = [(big_r - r - 0.01) * nrm]
            vel = [v0 * nrm + slip * tan]
        rows = two_body_rows(sc, config, pos, vel, 0.02)
        if kind == "disk":
            u = rows[2, c] - rows[1, c]
            out["e_disk"] = float(u / v0)
            out["e_disk_err"] = float(abs(u / v0 - sc.restitution_disk) / sc.restitution_disk)
        elif kind == "wall":
            u = -float(rows[1, c : c + 2] @ nrm)
            out["e_wall"] = float(u / v0)
            out["e_wall_err"] = float(abs(u / v0 - sc.restitution_wall) / sc.restitution_wall)
        else:
            out["spin"] = float(rows[1, COLUMNS["spin"]])
    return out


def errors(config: PymunkConfig) -> dict[str, float]:
    """Relative errors ``e_disk``, ``e_wall``, ``spin_wall`` against the closed forms, and ``wall_kick``
    (sideways speed / impact speed of a radial strike between a vertex and a segment middle)."""
    out = {}
    sc = Scene(n=2, amplitude=0.0)
    v0 = 15.0
    init = {"pos": np.array([[-1.0, 0.3], [1.0, 0.3]]), "vel": np.array([[v0, 0.0], [-v0, 0.0]])}
    tr = simulate(sc, config, periods=0.25, seed=0, initial=init, sample_every=10, fields=("vel",))
    v = tr.vel[-1]
    out["e_disk"] = abs((v[1, 0] - v[0, 0]) / (2 * v0) - sc.restitution_disk) / sc.restitution_disk
    sc1 = Scene(n=1, amplitude=0.0)
    # radial strike half-way between a vertex and a segment middle: faceting tilts the normal
    phi = 0.5 * math.pi / config.wall_segments
    u = np.array([math.cos(phi), math.sin(phi)])
    init = {"pos": 2.0 * u[None, :], "vel": v0 * u[None, :]}
    tr = simulate(sc1, config, periods=0.5, seed=0, initial=init, sample_every=10, fields=("vel",))
    vv = tr.vel[-1, 0]
    radial, tangential = vv @ u, vv[1] * u[0] - vv[0] * u[1]
    out["e_wall"] = abs(-radial / v0 - sc1.restitution_wall) / sc1.restitution_wall
    out["wall_kick"] = abs(tangential) / v0
    # oblique strike on a straight wall (sliding throughout): spin = -mu (1+e) v_n m r / I
    scene = Scene(n=1)
    space = new_space(scene, config)
    mat = materials(scene)
    r_s = config.wall_thickness / 2
    verts = [(x, -r_s) for x in (-200.0, -100.0, 0.0, 100.0, 200.0)]
    add_wall(space, space.static_body, verts, r_s, mat, closed=False)
    r, vt, vn = scene.disk_radius, 20.0, 5.0
    body = add_disk(space, scene, mat, (0.0, r + 0.2), (vt, -vn))
    for _ in range(int(round(0.2 / config.dt))):
        space.step(config.dt)
    spin_exact = -scene.mu_wall * (1 + scene.restitution_wall) * vn * scene.mass * r / scene.inertia
    out["spin_wall"] = abs(body.angular_velocity - spin_exact) / abs(spin_exact)
    return out

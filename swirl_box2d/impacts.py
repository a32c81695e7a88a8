"""Two-body impacts in Box2D: the engine's impact probe and the benchmark's impact errors. CGS units.

* :func:`probe` (the engine contract's ``impacts``, used by ``swirl stress``): restitution of a head-on
  disk-disk and disk-wall impact (the wall struck mid-facet of the kinematic ring) against the Scene's e, and
  the spin an oblique wall impact (v_n = 10 cm/s, slip 1 cm/s, mu = 0.5) leaves;
* :func:`errors` (``swirl bench accuracy``): relative errors against the closed forms of a head-on disk-disk
  impact, a radial wall strike half-way between a ring vertex and a facet middle (``wall_kick``: the sideways
  speed the faceting gives, over the impact speed) and a sliding oblique strike on a long straight wall
  (spin = -mu (1 + e) v_n m r / I).
"""

from __future__ import annotations

import math

import numpy as np

from reference_dem.scene import Scene

from .config import Box2DConfig
from .engine import simulate
from .world import add_disk, add_ring, new_world

#: Impact speed [cm/s] and dish radius [cm] of the probe's set-ups.
PROBE_SPEED = 10.0
PROBE_DISH_RADIUS = 20.0


def _final_velocity(scene: Scene, config: Box2DConfig, pos, vel, duration: float):
    """Lab-frame (velocities (N, 2) [cm/s], spins (N,) [rad/s]) after ``duration`` [s] from ``pos``, ``vel``."""
    init = {"pos": np.asarray(pos, float), "vel": np.asarray(vel, float)}
    tr = simulate(scene, config, periods=duration / scene.period, initial=init, sample_every=1)
    return tr.vel[-1], tr.spin[-1]


def probe(config: Box2DConfig, stiffness: float | None = None) -> dict[str, float]:
    """Head-on disk-disk and disk-wall restitution and the oblique-impact spin at ``config``.

    Returns ``e_disk``, ``e_wall``, ``e_disk_err``, ``e_wall_err`` (relative errors against the Scene's),
    ``spin`` [rad/s]. ``stiffness`` [dyn/cm] (default the paper's Y) only sets the Scene's restitution.
    """
    stiffness = Scene().stiffness if stiffness is None else stiffness
    big_r, v0 = PROBE_DISH_RADIUS, PROBE_SPEED
    phi = math.pi / config.wall_segments  # a facet's middle
    nrm = np.array([math.cos(phi), math.sin(phi)])
    tan = np.array([-nrm[1], nrm[0]])
    out: dict[str, float] = {}
    for kind, mu, slip in (("disk", 0.0, 0.0), ("wall", 0.0, 0.0), ("oblique", 0.5, 1.0)):
        sc = Scene(n=2 if kind == "disk" else 1, amplitude=0.0, dish_radius=big_r, mu_disk=mu, mu_wall=mu,
                   stiffness=stiffness)
        r = sc.disk_radius
        if kind == "disk":
            v, _ = _final_velocity(sc, config, [[-(r + 0.01), 0.0], [r + 0.01, 0.0]],
                                   [[v0 / 2, 0.0], [-v0 / 2, 0.0]], 0.02)
            e = float((v[1, 0] - v[0, 0]) / v0)
            out.update(e_disk=e, e_disk_err=abs(e - sc.restitution_disk) / sc.restitution_disk)
            continue
        v, spin = _final_velocity(sc, config, [(big_r - r - 0.01) * nrm], [v0 * nrm + slip * tan], 0.02)
        if kind == "wall":
            e = -float(v[0] @ nrm) / v0
            out.update(e_wall=e, e_wall_err=abs(e - sc.restitution_wall) / sc.restitution_wall)
        else:
            out["spin"] = float(spin[0])
    return out


def errors(config: Box2DConfig) -> dict[str, float]:
    """Relative errors ``e_disk``, ``e_wall``, ``spin_wall`` against the closed forms, and ``wall_kick``."""
    out = {}
    sc = Scene(n=2, amplitude=0.0)
    v0 = 15.0
    v, _ = _final_velocity(sc, config, [[-1.0, 0.3], [1.0, 0.3]], [[v0, 0.0], [-v0, 0.0]], 0.1)
    out["e_disk"] = abs((v[1, 0] - v[0, 0]) / (2 * v0) - sc.restitution_disk) / sc.restitution_disk
    sc1 = Scene(n=1, amplitude=0.0)
    phi = 0.5 * math.pi / config.wall_segments  # half-way between a vertex and a facet middle
    u = np.array([math.cos(phi), math.sin(phi)])
    v, _ = _final_velocity(sc1, config, [2.0 * u], [v0 * u], 0.2)
    radial, tangential = v[0] @ u, v[0, 1] * u[0] - v[0, 0] * u[1]
    out["e_wall"] = abs(-radial / v0 - sc1.restitution_wall) / sc1.restitution_wall
    out["wall_kick"] = abs(tangential) / v0
    # Oblique strike on a straight wall (sliding throughout): spin = -mu (1 + e) v_n m r / I.
    scene = Scene(n=1)
    world = new_world(config)
    wall = world.CreateStaticBody()
    y = -config.skin / config.length_unit
    add_ring(wall, [(x / config.length_unit, y) for x in (-200.0, -100.0, 0.0, 100.0, 200.0)], scene, config,
             closed=False)
    r, vt, vn = scene.disk_radius, 20.0, 5.0
    body = add_disk(world, scene, config, (0.0, r + 0.2), (vt, -vn))
    for _ in range(int(round(0.2 / config.dt))):
        world.Step(config.dt, config.velocity_iterations, config.position_iterations)
    spin_exact = -scene.mu_wall * (1 + scene.restitution_wall) * vn * scene.mass * r / scene.inertia
    out["spin_wall"] = abs(body.angularVelocity - spin_exact) / abs(spin_exact)
    return out

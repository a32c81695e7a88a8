"""Two-body impacts in the full MuJoCo model: the engine's impact probe and the contact measurements. CGS units.

All on a still dish (amplitude 0) of radius ``PROBE_DISH_RADIUS``, through :func:`swirl_mujoco.simulate`:

* :func:`head_on_phases`: head-on disk-disk or disk-wall restitution for impacts at ``phases`` phases within
  a step (the wall struck mid-capsule), whose mean the damping fit sets to the Scene's e;
* :func:`oblique_wall`: a disk striking the wall with normal speed v_n and slip v_t: normal restitution,
  tangential over normal impulse, and the slip left at the end (a stuck impact leaves slip ~ 0);
* :func:`probe`: the engine contract's ``impacts`` (as pymunk's and the soft-disk engine's).
"""

from __future__ import annotations

import math

import numpy as np

from reference_dem.scene import Scene

from .config import MujocoConfig
from .engine import simulate

PROBE_SPEED = 10.0
PROBE_DISH_RADIUS = 20.0


def _scene(kind: str, mu: float = 0.0, **kw) -> Scene:
    return Scene(n=2 if kind == "disk" else 1, amplitude=0.0, dish_radius=PROBE_DISH_RADIUS, mu_disk=mu, mu_wall=mu,
                 **kw)


def _run(scene: Scene, config: MujocoConfig, pos, vel, spin=None, duration: float = 0.02):
    n = scene.n
    init = {"pos": np.asarray(pos, float).reshape(n, 2), "vel": np.asarray(vel, float).reshape(n, 2),
            "spin": np.zeros(n) if spin is None else np.asarray(spin, float)}
    steps = max(4, math.ceil(duration / config.dt))
    tr = simulate(scene, config, periods=steps * config.dt / scene.period, initial=init, sample_every=steps,
                  fields=("vel", "spin"))
    return tr.vel[-1], tr.spin[-1]


def wall_normal(config: MujocoConfig) -> np.ndarray:
    """Unit vector to the middle of capsule 0, where the wall's normal is radial."""
    phi = math.pi / config.wall_segments
    return np.array([math.cos(phi), math.sin(phi)])


def head_on_phases(config: MujocoConfig, kind: str, phases: int = 8, speed: float = PROBE_SPEED,
                   **scene_kw) -> np.ndarray:
    """Head-on restitution of ``kind`` ("disk"/"wall") impacts at ``phases`` phases within a step, (phases,)."""
    scene = _scene(kind, **scene_kw)
    r, dt = scene.disk_radius, config.dt
    out = np.empty(phases)
    for j in range(phases):
        gap = 0.01 + speed * dt * (j + 0.5) / phases  # closing gap: contact starts at phase j of a step
        if kind == "disk":
            pos = [[-(r + gap / 2), 0.0], [r + gap / 2, 0.0]]
            (v, _) = _run(scene, config, pos, [[speed / 2, 0.0], [-speed / 2, 0.0]])
            out[j] = (v[1, 0] - v[0, 0]) / speed
        else:
            u = wall_normal(config)
            (v, _) = _run(scene, config, [(scene.dish_radius - r - gap) * u], [speed * u])
            out[j] = -float(v[0] @ u) / speed
    return out


def oblique_wall(config: MujocoConfig, v_n: float, v_t: float, mu: float = 0.5, **scene_kw) -> dict[str, float]:
    """A disk hits the wall (mid-capsule) with normal speed ``v_n`` and slip ``v_t`` [cm/s], no spin.

    Returns ``e_n`` (outgoing over incoming normal speed), ``ratio`` (tangential over normal impulse; mu when
    it slides throughout), ``slip_out`` (contact-point slip after the impact [cm/s]) and ``slip_in``.
    """
    scene = _scene("wall", mu, **scene_kw)
    r = scene.disk_radius
    u = wall_normal(config)
    t = np.array([-u[1], u[0]])
    v, w = _run(scene, config, [(scene.dish_radius - r - 0.01) * u], [v_n * u + v_t * t])
    vn_out, vt_out = float(v[0] @ u), float(v[0] @ t)
    j_n, j_t = v_n + (-vn_out), v_t - vt_out  # per unit mass, along -u and -t
    return {"e_n": -vn_out / v_n, "ratio": j_t / j_n, "slip_in": v_t, "slip_out": vt_out + float(w[0]) * r}


def probe(config: MujocoConfig, stiffness: float | None = None) -> dict[str, float]:
    """Head-on disk-disk and disk-wall restitution (mean over 8 impact phases) and the oblique-impact spin.

    Returns ``e_disk``, ``e_wall``, their relative errors ``e_disk_err``, ``e_wall_err`` against the Scene's,
    and ``spin`` [rad/s] of the oblique wall impact (v_n = 10 cm/s, slip 1 cm/s, mu = 0.5).
    """
    stiffness = Scene().stiffness if stiffness is None else stiffness
    out: dict[str, float] = {}
    for kind in ("disk", "wall"):
        e = float(head_on_phases(config, kind, stiffness=stiffness).mean())
        ref = _scene(kind, stiffness=stiffness).restitution(kind)
        out[f"e_{kind}"] = e
        out[f"e_{kind}_err"] = abs(e - ref) / ref
    scene = _scene("wall", 0.5, stiffness=stiffness)
    r = scene.disk_radius
    u = wall_normal(config)
    t = np.array([-u[1], u[0]])
    _, w = _run(scene, config, [(scene.dish_radius - r - 0.01) * u], [PROBE_SPEED * u + 1.0 * t])
    out["spin"] = float(w[0])
    return out

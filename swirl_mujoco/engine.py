"""The swirled dish in MuJoCo: the loop between frames and checks, batched in C. CGS units.

The model (:mod:`swirl_mujoco.model`) drives the dish with MuJoCo's own dynamics, so between two stops (a safety
check every ``check_every`` steps, every frame) one ``mujoco.mj_step(model, data, nstep)`` call advances all
steps without Python; at a stop the state is read, checked, recorded if it is a frame, and the dish re-pinned
on its circle. Memory holds only the frames asked for.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from reference_dem.accumulate import Recorder, RunAccumulator, check_frames_fit
from reference_dem.errors import SimulationError
from reference_dem.placement import initial_state
from reference_dem.scene import Scene
from reference_dem.schedule import make_schedule
from reference_dem.trajectory import OPTIONAL_FIELDS, Trajectory

from .config import MujocoConfig
from .contact import contact_params
from .model import DISK0, build, layout, pin_dish, ring_geometry, set_state

ENGINE_NAME = "mujoco"


class MujocoSystem:
    """A compiled model and its data for one Scene; disk i at qpos/qvel[DISK0 + 3 i : DISK0 + 3 i + 3]."""

    def __init__(self, scene: Scene, config: MujocoConfig) -> None:
        import mujoco

        self.scene, self.config = scene, config
        self.params = contact_params(scene, config)
        self.model = build(scene, config, self.params)
        self.data = mujoco.MjData(self.model)
        self.wall_radius_error = ring_geometry(scene, config)[2]

    def set(self, pos, vel, angle=None, spin=None, t: float = 0.0) -> None:
        n = self.scene.n
        angle = np.zeros(n) if angle is None else angle
        spin = np.zeros(n) if spin is None else spin
        set_state(self.model, self.data, self.scene, pos, vel, angle, spin, t)

    def step(self, nstep: int) -> None:
        """Advance ``nstep`` steps in one MuJoCo call."""
        import mujoco

        if nstep > 0:
            mujoco.mj_step(self.model, self.data, nstep)

    def disks(self) -> tuple[np.ndarray, np.ndarray]:
        """Views of the disks' qpos (N, 3 or 7) and qvel (N, 3 or 6) (:func:`swirl_mujoco.model.layout`)."""
        n = self.scene.n
        nq, nv = layout(self.config)
        return self.data.qpos[DISK0:].reshape(n, nq), self.data.qvel[DISK0:].reshape(n, nv)

    def planar(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Lab-frame (x, y) (N, 2) [cm], (vx, vy) (N, 2) [cm/s], angle about z (N,) [rad] and spin about z (N,)
        [rad/s]; on the floor the angle is the yaw of the body's x axis and the spin the lab-frame omega_z."""
        q, v = self.disks()
        if not self.config.floor:
            return q[:, :2], v[:, :2], q[:, 2], v[:, 2]
        w, x, y, z = q[:, 3], q[:, 4], q[:, 5], q[:, 6]
        yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        # The ball joint's qvel is the angular velocity in the body frame: lab omega_z = (third row of R) . omega.
        wb = v[:, 3:6]
        spin = 2 * (x * z - w * y) * wb[:, 0] + 2 * (y * z + w * x) * wb[:, 1] + (1 - 2 * (x * x + y * y)) * wb[:, 2]
        return q[:, :2], v[:, :2], yaw, spin

    def dish(self) -> np.ndarray:
        return self.data.qpos[:DISK0].copy()

    def check(self, t: float) -> None:
        """SimulationError on NaN, a disk outside the dish or a penetration deeper than configured."""
        scene, cfg = self.scene, self.config
        q, v = self.disks()
        if not (np.isfinite(q).all() and np.isfinite(v).all()):
            bad = ~(np.isfinite(q).all(1) & np.isfinite(v).all(1))
            raise SimulationError("NaN or infinite disk state", disk=int(np.argmax(bad)), time=t)
        if self.config.floor and (np.abs(q[:, 2] - scene.disk_radius) > scene.disk_radius).any():
            i = int(np.argmax(np.abs(q[:, 2] - scene.disk_radius)))
            raise SimulationError(f"sphere left the floor (centre height {q[i, 2]:.4g} cm, radius "
                                  f"{scene.disk_radius} cm)", disk=i, time=t)
        rel = q[:, :2] - self.data.qpos[:DISK0]
        rad = np.sqrt((rel * rel).sum(1))
        i = int(np.argmax(rad))
        limit = cfg.max_overlap_fraction * scene.disk_radius
        if rad[i] > scene.dish_radius:
            raise SimulationError(f"disk outside the dish (centre {rad[i]:.4g} cm from the dish centre, wall at "
                                  f"{scene.dish_radius} cm): tunnelled through the wall", disk=i, time=t)
        ncon = self.data.ncon
        if ncon:
            dist = self.data.contact.dist[:ncon]
            j = int(np.argmin(dist))
            if -dist[j] > limit:
                g1, g2 = (int(g) for g in self.data.contact.geom[j])
                body = self.model.geom_bodyid[[g1, g2]]
                disk = int(max(body)) - 2  # bodies: world, dish, disks
                what = "disk-disk" if min(body) >= 2 else "disk-wall"
                raise SimulationError(f"{what} penetration {-dist[j]:.4g} cm deeper than max_overlap_fraction*radius "
                                      f"= {limit:.4g} cm", disk=disk, time=t)


def _initial(scene: Scene, seed: int, initial: dict[str, Any] | None):
    if initial is None:
        pos, vel = initial_state(scene, seed)
        return pos, vel, None, None
    out = []
    for name, shape in (("pos", (scene.n, 2)), ("vel", (scene.n, 2)), ("angle", (scene.n,)), ("spin", (scene.n,))):
        arr = initial.get(name)
        if arr is None:
            if name in ("pos", "vel"):
                raise ValueError(f"initial[{name!r}] is required")
            out.append(None)
            continue
        arr = np.asarray(arr, dtype=float)
        if arr.shape != shape:
            raise ValueError(f"initial[{name!r}] must have shape {shape}, got {arr.shape}")
        ok = np.isfinite(arr).reshape(scene.n, -1).all(1)
        if not ok.all():
            raise SimulationError(f"NaN or infinite initial {name}", disk=int(np.flatnonzero(~ok)[0]), time=0.0)
        out.append(arr)
    return tuple(out)


def simulate(
    scene: Scene,
    config: MujocoConfig | None = None,
    *,
    periods: float,
    settle: float = 0.0,
    sample_every: int | None = None,
    seed: int = 0,
    fields: Sequence[str] = OPTIONAL_FIELDS,
    initial: dict[str, Any] | None = None,
    progress: Callable[[float], None] | None = None,
    keep_frames: int | None = None,
) -> Trajectory:
    """Run the swirled dish in MuJoCo and return the sampled frames (as ``swirl_pymunk.simulate``).

    Args:
        scene: the physical set-up (one Scene; MuJoCo runs one system per call here).
        config: engine configuration (default :class:`MujocoConfig`()).
        periods: recorded drive periods; settle: unrecorded periods before (see make_schedule).
        sample_every: steps between frames (default about 50 frames a period).
        seed: seed of the initial placement (ignored for positions when ``initial`` is given).
        fields: optional Trajectory fields to record, any of "vel", "angle", "spin".
        initial: optional lab-frame state at t = 0: dict with "pos" (N, 2) [cm], "vel" (N, 2) [cm/s] and
            optional "angle" (N,) [rad], "spin" (N,) [rad/s].
        progress: optional callable(fraction_done), called at most about 200 times.
        keep_frames: None (default) keeps every frame; an integer k >= 1 keeps the last k and accumulates the
            observables while the run goes (``info["summary"]``; memory independent of the run's length).

    Raises:
        SimulationError: NaN or infinite initial state; NaN, a disk outside the dish or a deep penetration
            (checked every ``config.check_every`` steps and at every frame).
        StabilityError: a dt refused by :meth:`MujocoConfig.validate`.
    """
    config = MujocoConfig() if config is None else config
    if not isinstance(scene, Scene):
        raise TypeError(f"swirl_mujoco.simulate runs one Scene, got {type(scene).__name__}; run a list with "
                        "studies.engines.get('mujoco').simulate(scenes, ...)")
    if not isinstance(config, MujocoConfig):
        raise TypeError(f"config must be a MujocoConfig, got {type(config).__name__}")
    fields = tuple(fields)
    unknown = set(fields) - set(OPTIONAL_FIELDS)
    if unknown:
        raise ValueError(f"unknown field(s) {sorted(unknown)}; choose from {OPTIONAL_FIELDS}")
    config.validate(scene)
    sched = make_schedule(scene.period, config.dt, periods, settle, sample_every)
    if keep_frames is None:
        check_frames_fit(sched.n_frames, scene.n, fields)
    setup0 = time.perf_counter()
    pos, vel, angle, spin = _initial(scene, seed, initial)
    system = MujocoSystem(scene, config)
    system.set(pos, vel, angle, spin, 0.0)
    # wall_s times the stepping loop (checks and recording included), as every engine reports it; the
    # placement and the model's construction are setup_s.
    wall0 = time.perf_counter()

    frame_steps = sched.settle_steps + sched.sample_every * np.arange(sched.n_frames)
    total = int(frame_steps[-1])
    n_t, n, dt = sched.n_frames, scene.n, config.dt
    acc = None if keep_frames is None else RunAccumulator(scene, sched, keep_frames, engine=ENGINE_NAME,
                                                          config=config.to_dict(), seed=int(seed), fields=fields)
    rec = Recorder(n_t, np.array([0, n]), fields, None if acc is None else [acc], dish=True)
    out_pos, out_vel, out_angle, out_spin, dish_pos = rec.pos, rec.vel, rec.angle, rec.spin, rec.dish
    dish_err = 0.0
    stops = np.union1d(np.arange(0, total + 1, config.check_every), frame_steps)
    every = max(1, -(-len(stops) // 200))
    frame_of = {int(s): j for j, s in enumerate(frame_steps)}
    k = 0
    model, data = system.model, system.data
    for i_stop, stop in enumerate(stops.tolist()):
        system.step(stop - k)
        k = stop
        t = k * dt
        system.check(t)
        j = frame_of.get(k)
        if j is not None:
            j = rec.row(j)
            xy, vxy, ang, spn = system.planar()
            dish_pos[j] = data.qpos[:DISK0]
            dish_err = max(dish_err, float(np.hypot(*(dish_pos[j] - scene.dish_position(t)))))
            out_pos[j] = xy
            if out_vel is not None:
                out_vel[j] = vxy
            if out_angle is not None:
                out_angle[j] = ang
            if out_spin is not None:
                out_spin[j] = spn
        pin_dish(model, data, scene, t)  # the disks' recoil on the (heavy) dish cannot accumulate
        if progress is not None and (i_stop % every == 0 or i_stop == len(stops) - 1):
            progress(k / total if total else 1.0)

    import mujoco

    rec.flush(n_t - rec.base)
    info = {
        "wall_s": time.perf_counter() - wall0,
        "setup_s": wall0 - setup0,
        "steps": total,
        "dt": dt,
        "mujoco_version": mujoco.__version__,
        "wall_radius_error": system.wall_radius_error,
        "dish_position_error": dish_err,
        "stiffness_disk": system.params["disk"][0],
        "stiffness_wall": system.params["wall"][0],
        "damping_disk": system.params["disk"][1],
        "damping_wall": system.params["wall"][1],
        "initial": "given" if initial is not None else "placement",
        "floor": config.floor,
    }
    if acc is not None:
        acc.meta["info"] = info
        return acc.tail()
    t_frames = sched.frame_times()
    return Trajectory(
        t=t_frames,
        pos=out_pos,
        vel=out_vel,
        angle=out_angle,
        spin=out_spin,
        dish_pos=dish_pos,
        dish_vel=scene.dish_velocity(t_frames),
        scene=scene,
        engine=ENGINE_NAME,
        config=config.to_dict(),
        seed=int(seed),
        info=info,
    )


def omega_contact(scene: Scene) -> float:
    """Undamped angular frequency sqrt(Y / m_eff) of the stiffer (disk-disk) contact [rad/s]."""
    return math.sqrt(scene.stiffness / scene.m_eff_disk)

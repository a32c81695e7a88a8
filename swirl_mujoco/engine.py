"""The swirled dish in MuJoCo: the loop between frames and checks, batched in C. CGS units.

The model (:mod:`swirl_mujoco.model`) drives the dish with MuJoCo's own dynamics, so between two stops of the
core's run driver (:mod:`reference_dem.driver`: a safety check every ``check_every`` steps, every frame) one
``mujoco.mj_step(model, data, nstep)`` call advances all steps without Python; at a stop the state is
checked and read if it is a frame, and the dish is re-pinned on its circle before the next steps.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from reference_dem import driver
from reference_dem.errors import SimulationError
from reference_dem.floor_contact import FloorContact
from reference_dem.scene import Scene
from reference_dem.state import State, initial_arrays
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


class MujocoStepper(driver.Stepper):
    """The MuJoCo model under the core's run driver (:mod:`reference_dem.driver`): one Scene a run. Its stops
    are the grid (every ``check_every`` steps and the frames): the dish is re-pinned at each, before the steps
    that follow, so the stops are part of its numbers. On the floor each frame's sphere heights also go to the
    core's floor-contact record (:mod:`reference_dem.floor_contact`, ``info["floor_contact"]``) and, where every
    frame is kept, to the Trajectory's ``z``."""

    engine_name, config_class, records_dish = ENGINE_NAME, MujocoConfig, True

    def build(self, scenes: list[Scene], config: MujocoConfig, starts: list[State]) -> None:
        (scene,), (st,) = scenes, starts
        pos, vel, angle, spin = initial_arrays(scene.n, st.pos, st.vel, st.angle, st.spin)
        self.scene, self.dt = scene, config.dt
        self.system = MujocoSystem(scene, config)
        self.system.set(pos, vel, angle, spin, 0.0)
        self.dish_err = 0.0
        # The floor's heights, read at the frames only (a planar run reads none).
        self.contact = FloorContact(scene.disk_radius) if config.floor else None
        self.rec_z = np.empty((self.schedule.n_frames, scene.n)) if config.floor else None

    def step(self, k0: int, k1: int) -> None:
        system = self.system
        # The disks' recoil on the (heavy) dish cannot accumulate: back on its circle at every stop.
        pin_dish(system.model, system.data, self.scene, k0 * self.dt)
        system.step(k1 - k0)

    def check(self, k: int) -> None:
        self.system.check(k * self.dt)

    def read(self, k: int) -> driver.Frame:
        xy, vxy, ang, spn = self.system.planar()
        dish = self.system.data.qpos[:DISK0]
        self.dish_err = max(self.dish_err, float(np.hypot(*(dish - self.scene.dish_position(k * self.dt)))))
        if self.contact is not None:
            z = self.system.disks()[0][:, 2]
            self.contact.add(z)
            self.rec_z[(k - self.schedule.settle_steps) // self.schedule.sample_every] = z
        return xy, vxy, ang, spn, dish

    def system_extras(self, s: int) -> tuple[dict[str, Any], dict[str, Any]]:
        if self.contact is None:
            return {}, {}
        return {"floor_contact": self.contact.result()}, {"z": self.rec_z}

    def info(self) -> dict[str, Any]:
        import mujoco

        params = self.system.params
        condim = self.system.config.contact_condims(self.scene)
        return {"mujoco_version": mujoco.__version__, "wall_radius_error": self.system.wall_radius_error,
                "dish_position_error": self.dish_err, "stiffness_disk": params["disk"][0],
                "stiffness_wall": params["wall"][0], "damping_disk": params["disk"][1],
                "damping_wall": params["wall"][1], "floor": self.system.config.floor,
                "condim_disk": condim["disk"], "condim_wall": condim["wall"]}


def simulate(
    scene: Scene,
    config: MujocoConfig | None = None,
    *,
    periods: float,
    settle: float = 0.0,
    sample_every: int | None = None,
    seed: int = 0,
    fields: Sequence[str] = OPTIONAL_FIELDS,
    initial: State | dict[str, Any] | None = None,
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
        initial: optional lab-frame state at t = 0: a :class:`~reference_dem.state.State` (or a dict with "pos"
            (N, 2) [cm], "vel" (N, 2) [cm/s] and optional "angle" (N,) [rad], "spin" (N,) [rad/s]).
        progress: optional callable(fraction_done), called at most about 200 times.
        keep_frames: None (default) keeps every frame; an integer k >= 1 keeps the last k and accumulates the
            observables while the run goes (``info["summary"]``; memory independent of the run's length).

    Raises:
        SimulationError: NaN or infinite initial state; NaN, a disk outside the dish or a deep penetration
            (checked every ``config.check_every`` steps and at every frame).
        StabilityError: a dt refused by :meth:`MujocoConfig.validate`.
    """
    return driver.simulate(MujocoStepper(), scene, config, periods=periods, settle=settle,
                           sample_every=sample_every, seed=seed, fields=fields, initial=initial,
                           progress=progress, keep_frames=keep_frames)


def omega_contact(scene: Scene) -> float:
    """Undamped angular frequency sqrt(Y / m_eff) of the stiffer (disk-disk) contact [rad/s]."""
    return math.sqrt(scene.stiffness / scene.m_eff_disk)

"""The swirled dish in pymunk (Chipmunk2D): a kinematic ring of segments and dynamic disks. CGS units.

Design:

* **Dish, disks, materials**: the space is built by ``swirl_pymunk/space.py`` (kinematic ring of M
  segments, shape materials whose products are the Scene's, see its docstring).
* **Drive without drift**: before the step t_k -> t_{k+1} the body gets the chord velocity
  u = (x_d(t_{k+2}) - x_d(t_{k+1})) / dt of the *next* interval and the position x_d(t_{k+1}) - u dt.
  Chipmunk first integrates positions (so the ring lands on x_d(t_{k+1}) up to one rounding), then
  solves the contacts with the wall moving at u: the velocity it will have while the disks move with
  the solved velocities. Positions are set every step, so no error accumulates.
* No gravity, no damping, no sleeping; solver mode BASELINE (deterministic).
* State is read with ``pymunk.batch`` into numpy at checks and frames only.
* **Dish frame** (``PymunkConfig.frame = "dish"``): the dish translates without rotating, so in its frame
  the wall is static and the only fictitious force is the uniform -m a_d(t). With u_k the lab wall's chord
  velocity over [t_k, t_{k+1}], a disk's dish-frame state is (x - x_d(t_k), v - u_k) and step k gets the
  gravity g_k = -(u_{k+1} - u_k) / dt = -(x_d(t_{k+2}) - 2 x_d(t_{k+1}) + x_d(t_k)) / dt^2. Chipmunk
  integrates positions with the old velocities, then adds gravity before it solves the contacts, so the
  relative positions, the velocities the solver starts from and the disks' free flight are the lab
  frame's (the lab solves with the wall at u_{k+1}, the dish frame with the disks shifted by -(u_{k+1} -
  u_k)). Two things differ: the bounce target (Chipmunk fixes e times the approach speed before the
  gravity is added: in the lab frame it includes the wall's velocity change of the step, so a disk
  pressed on by the accelerating wall is thrown back at up to e |a_d| dt, in the dish frame not) and the
  order in which the solver visits contacts (the static wall's shapes sit in another index). Frames are
  transformed back with the same x_d and u (``space.to_lab_frame``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pymunk
import pymunk.batch as pb

from reference_dem import driver
from reference_dem.dish_frame import DishError, fictitious_gravity
from reference_dem.scene import Scene
from reference_dem.state import State
from reference_dem.trajectory import OPTIONAL_FIELDS, Trajectory

from .config import PymunkConfig
from .guard import BRUTE_MAX_N, Guard, check_state  # noqa: F401 - re-exported (the benchmarks time the check)
from .space import (  # noqa: F401 - re-exported: the space is part of the engine's public API
    COLUMNS,
    Materials,
    PymunkSystem,
    add_disk,
    add_wall,
    build_space,
    materials,
    new_space,
    ring_geometry,
    to_dish_frame,
    to_lab_frame,
    wall_velocity,
)

ENGINE_NAME = "pymunk"
#: The engine code written into every Trajectory (``Trajectory.engine_code``).
ENGINE_CODE = "swirl_pymunk"


def dish_schedule(scene: Scene, dt: float, k0: int, k1: int) -> tuple[list, list]:
    """Per-step dish (position [cm], velocity [cm/s]) to set before steps k0..k1-1 (module docstring:
    "Drive without drift"); two lists of k1 - k0 (x, y) tuples, at time step ``dt`` [s]."""
    k = np.arange(k0 + 1, k1 + 2, dtype=float)
    x = scene.dish_position(k * dt)  # x_d(t_{k+1}) ... x_d(t_{k1+1})
    u = (x[1:] - x[:-1]) / dt  # chord velocity over [t_{k+1}, t_{k+2}]
    p = x[:-1] - u * dt
    return list(map(tuple, p.tolist())), list(map(tuple, u.tolist()))


def gravity_schedule(scene: Scene, dt: float, k0: int, k1: int) -> list:
    """Per-step fictitious gravity [cm/s^2] of the dish frame for steps k0..k1-1 (module docstring: "Dish
    frame"): -(x_d(t_{k+2}) - 2 x_d(t_{k+1}) + x_d(t_k)) / dt^2 (the core's
    :func:`reference_dem.dish_frame.fictitious_gravity` with lag 0), a list of k1 - k0 (x, y) tuples."""
    return list(map(tuple, fictitious_gravity(scene, dt, k0, k1).tolist()))


#: Steps of dish settings computed at a time (two lists of tuples, ~0.2 MB): one numpy call per chunk, not per stop.
CHUNK = 2048


class Drive:
    """The per-step dish settings of a run (:func:`dish_schedule`, or :func:`gravity_schedule` in the dish
    frame), computed ``chunk`` steps at a time and applied by :meth:`run`. Both schedules are elementwise in
    the step index, so the chunking does not change a value (the steps are the same as :func:`run_steps`')."""

    def __init__(self, system: PymunkSystem, chunk: int = CHUNK, end: int | None = None) -> None:
        self.system, self.chunk, self.end = system, max(1, int(chunk)), end  # end: the run's last step, if known
        self._k0, self._a, self._b = 0, [], []  # settings of steps _k0 .. _k0 + len(_a) - 1
        # Looked up once (run() is called at every stop): the C functions pymunk's setters and Space.step call,
        # with the space's and the dish's Chipmunk pointers (:func:`_chipmunk_calls`), else the properties'
        # setters and Space.step (``dish.position = p`` would go through pymunk's generic __setattr__ first: a
        # Python frame per set, ~5 % of a step at N = 42).
        (self._set_position, self._set_velocity, self._set_gravity, self._step, self._dish,
         self._space) = drive_calls(system.space, system.dish)

    def _fill(self, k0: int) -> None:
        sc, dt = self.system.scene, self.system.config.dt
        k1 = k0 + (self.chunk if self.end is None else max(1, min(self.chunk, self.end - k0)))
        if self.system.frame == "dish":
            self._a = gravity_schedule(sc, dt, k0, k1)
        else:
            self._a, self._b = dish_schedule(sc, dt, k0, k1)
        self._k0 = k0

    def run(self, k0: int, k1: int) -> None:
        """Advance from step k0 (t = k0 dt) to step k1: the hot loop, no Python callbacks."""
        space, dish, dt, step = self._space, self._dish, self.system.config.dt, self._step
        set_position, set_velocity, set_gravity = self._set_position, self._set_velocity, self._set_gravity
        while k0 < k1:
            if not self._k0 <= k0 < self._k0 + len(self._a):
                self._fill(k0)
            i0, i1 = k0 - self._k0, min(k1, self._k0 + len(self._a)) - self._k0
            if self.system.frame == "dish":
                for g in self._a[i0:i1]:
                    set_gravity(space, g)
                    step(space, dt)
            else:
                for p, u in zip(self._a[i0:i1], self._b[i0:i1], strict=True):
                    set_position(dish, p)
                    set_velocity(dish, u)
                    step(space, dt)
            k0 = self._k0 + i1


def _chipmunk_calls(space: pymunk.Space, dish: pymunk.Body) -> tuple | None:
    """(set position, set velocity, set gravity, step, dish, space) as the C calls pymunk makes: Chipmunk's
    ``cpBodySetPosition``, ``cpBodySetVelocity``, ``cpSpaceSetGravity`` and ``cpSpaceStep`` through pymunk's
    cffi ``lib``, with the dish's and the space's Chipmunk pointers. What is skipped is pymunk's Python around
    them, ~110 opcodes a step: an assert per setter, and Space.step's bookkeeping for bodies added since the
    last step, shapes removed and objects added or callbacks queued during it, of which the engine's space
    has none (it registers no collision handler). The same C calls in the same order: the same numbers
    (tests/core/test_impulse_reference.py, tests/pymunk/test_pymunk_plain_loop.py). None (the public calls
    then) for a threaded space (pymunk steps it with cpHastySpaceStep), a space with collision handlers or queued
    work, or a pymunk without these internals."""
    try:
        if getattr(space, "threaded", False) or space._handlers or space._post_step_callbacks or space._add_later:
            return None
        lib = pb.lib
        return (lib.cpBodySetPosition, lib.cpBodySetVelocity, lib.cpSpaceSetGravity, lib.cpSpaceStep, dish._body,
                space._space)
    except Exception:  # noqa: BLE001 - any drift of pymunk's internals: the public calls instead
        return None


def drive_calls(space: pymunk.Space, dish: pymunk.Body) -> tuple:
    """(set position, set velocity, set gravity, step, dish, space), each setter called as ``f(dish, value)``
    or ``f(space, value)`` and the step as ``step(space, dt)``: Chipmunk's C functions where
    :func:`_chipmunk_calls` allows them, else pymunk's property setters and ``Space.step``. The engine's
    :class:`Drive` and :func:`plain_loop_times` both step through this, so the plain loop is a floor of the
    engine's own drive (the same calls, the same fallback)."""
    direct = _chipmunk_calls(space, dish)
    if direct is not None:
        return direct
    return (type(dish).position.fset, type(dish).velocity.fset, type(space).gravity.fset, type(space).step, dish,
            space)


def run_steps(system: PymunkSystem, k0: int, k1: int) -> None:
    """Advance from step k0 (t = k0 dt) to step k1: the hot loop, no Python callbacks."""
    if k1 > k0:
        Drive(system, k1 - k0).run(k0, k1)


def stop_steps(frame_steps: np.ndarray, check_every: int) -> np.ndarray:
    """Steps at which the state is read: step 0 (the start), every frame, and checks filling any gap longer
    than ``check_every`` steps between them (the core's rule "gaps", :func:`reference_dem.driver.stop_steps`)."""
    return driver.stop_steps(frame_steps, check_every, "gaps")


def plain_loop(scene: Scene, config: PymunkConfig, pos: np.ndarray, vel: np.ndarray, steps: int) -> float:
    """Wall seconds of ``steps`` steps of a plain pymunk script on the space :func:`simulate` builds (same
    scene, dt, iterations, wall, frame): ``dish.position = p; dish.velocity = u; space.step(dt)`` (dish frame:
    ``space.gravity = g``) with the values of :func:`dish_schedule` computed before, no checks, no recording,
    no reads -- the cost floor the engine is benchmarked against (``swirl bench scaling``). Made through the
    engine's own calls (:func:`drive_calls`: Chipmunk's ``cpBodySetPosition``, ``cpBodySetVelocity``,
    ``cpSpaceStep`` directly where the engine makes them), so the floor skips what the engine skips. The space
    is dropped after the timing, outside it.

    The dish is pinned on its path as the engine's drive pins it (module docstring, "Drive without drift"), so
    the loop integrates the engine's trajectory bit for bit (tests/pymunk/test_pymunk_plain_loop.py) and a ratio
    of the two is the engine's own work. A loop setting the velocity alone moves the dish one step's travel
    ahead of x_d(t) (it integrates the chords of the next interval): a different trajectory, which from the
    benchmark's start at N = 300 made 7 % fewer contacts than the engine's (``swirl bench impulse-plain``'s
    notes, studies/results/bench/pymunk/bench_pymunk_plain.md)."""
    return plain_loop_times(scene, config, pos, vel, steps)[0]


def plain_loop_times(scene: Scene, config: PymunkConfig, pos: np.ndarray, vel: np.ndarray, steps: int,
                     tweak: Callable[[pymunk.Space], None] | None = None) -> tuple[float, float]:
    """:func:`plain_loop`'s (wall, process) seconds; ``tweak``, if given, changes the built space first (the
    benchmarks' settings pymunk has and the config does not, e.g. ``collision_persistence``)."""
    system = build_space(scene, config, pos, vel)
    if tweak is not None:
        tweak(system.space)
    dt = config.dt
    # The calls the engine's Drive makes (drive_calls: Chipmunk's C functions, or the public ones where pymunk
    # has work of its own, decided after the tweak as the engine decides on its space): a floor of the drive.
    set_position, set_velocity, set_gravity, step, dish, space = drive_calls(system.space, system.dish)
    if config.frame == "dish":  # the same loop in the dish frame: the static wall, a gravity per step
        gs = gravity_schedule(scene, dt, 0, steps)
        t0, c0 = time.perf_counter(), time.process_time()
        for g in gs:
            set_gravity(space, g)
            step(space, dt)
    else:
        ps, us = dish_schedule(scene, dt, 0, steps)
        t0, c0 = time.perf_counter(), time.process_time()
        for p, u in zip(ps, us, strict=True):
            set_position(dish, p)
            set_velocity(dish, u)
            step(space, dt)
    out = time.perf_counter() - t0, time.process_time() - c0
    system.close()
    return out


class PymunkStepper(driver.Stepper):
    """The pymunk space under the core's run driver (:mod:`reference_dem.driver`): one Scene a run."""

    engine_name, engine_code, config_class = ENGINE_NAME, ENGINE_CODE, PymunkConfig
    stops, records_dish = "gaps", True
    config_hints = {"DemConfig": "; a DemConfig runs with reference_dem.simulate"}

    def check_start(self, scene: Scene, config: PymunkConfig, state: State) -> None:
        driver.check_travel(scene, config, state, config.travel_limit(scene),
                            "a quarter of the wall or disk thickness")

    def build(self, scenes: list[Scene], config: PymunkConfig, starts: list[State]) -> None:
        (scene,), (st,) = scenes, starts
        self.scene, self.dt = scene, config.dt
        self.system = build_space(scene, config, st.pos, st.vel, st.angle, st.spin, t0=0.0)
        self.drive = Drive(self.system, end=self.schedule.total_steps)
        self.dish_err = DishError(scene)  # the lab's kinematic dish against x_d(t); the dish frame's wall stays
        self.guard = Guard(self.system, scene.n)
        # Every stop reads into this one array and the frames are views of it (the driver copies them into its
        # record before the next stop): no array is made or sliced per stop.
        rows = self._rows = self.system.read()  # (N+1, 6); its values are overwritten at the first stop
        c, cv = COLUMNS["pos"], COLUMNS["vel"]
        self._views = (rows[1:, c : c + 2], rows[1:, cv : cv + 2], rows[1:, COLUMNS["angle"]],
                       rows[1:, COLUMNS["spin"]], rows[0, c : c + 2])
        self._k = -1  # the step the rows were read at

    def step(self, k0: int, k1: int) -> None:
        self.drive.run(k0, k1)

    def check(self, k: int) -> None:
        self._k = k  # after a step (k > 0) the space's contacts are these positions'
        self.guard(self.system.read_into(self._rows), k * self.dt, k > 0)

    def read(self, k: int) -> driver.Frame:
        if self._k != k:
            self.system.read_into(self._rows)
            self._k = k
        p, v, angle, spin, dish = self._views
        t = k * self.dt
        if self.system.frame == "dish":  # back to the lab with the x_d and u the start was transformed with
            p, v = to_lab_frame(self.scene, self.dt, t, p, v)
            return p, v, angle, spin, self.scene.dish_position(t)
        x, y = dish.tolist()
        self.dish_err.add(t, x, y)
        return p, v, angle, spin, dish

    def info(self) -> dict[str, Any]:
        system = self.system
        return {"pymunk_version": pymunk.version, "chipmunk_version": pymunk.chipmunk_version,
                "wall_radius_error": system.wall_radius_error, "dish_position_error": self.dish_err.value,
                "dual_shapes": system.materials.dual, "frame": system.config.frame}

    def close(self) -> None:
        self.system.close()  # teardown: freeing the space is then O(N) (PymunkSystem.close)


def simulate(
    scene: Scene,
    config: PymunkConfig | None = None,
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
    """Run the swirled dish in pymunk and return the sampled frames.

    Args:
        scene: the physical set-up.
        config: engine configuration (default ``PymunkConfig()``).
        periods: recorded drive periods; settle: unrecorded periods before (see make_schedule).
        sample_every: steps between frames (default about 50 frames a period).
        seed: seed of the initial placement (ignored for positions when ``initial`` is given).
        fields: optional Trajectory fields to record, any of "vel", "angle", "spin".
        initial: optional lab-frame state at t = 0: a :class:`~reference_dem.state.State` (or a dict with
            "pos" (N, 2), "vel" (N, 2) and optional "angle" (N,), "spin" (N,)).
        progress: optional callable(fraction_done), called at most about 200 times.
        keep_frames: None (default) keeps every frame; an integer k >= 1 keeps the last k and accumulates the
            observables while the run goes (``info["summary"]``; memory independent of the run's length).

    Raises:
        SimulationError: NaN or infinite initial state; NaN, a disk outside the dish or a deep overlap
            (checked every ``config.check_every`` steps and at every frame).
        StabilityError: a dt refused by :meth:`PymunkConfig.validate`.
    """
    return driver.simulate(PymunkStepper(), scene, config, periods=periods, settle=settle,
                           sample_every=sample_every, seed=seed, fields=fields, initial=initial,
                           progress=progress, keep_frames=keep_frames)

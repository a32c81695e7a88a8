"""The numpy soft-disk reference engine: ``simulate(scenes, config, periods=...)``. CGS units.

All systems of a batch live in one set of flat arrays (rows offsets[s]:offsets[s+1] belong to system s);
pairs are formed only inside a system, and every per-element operation is the same as for the system run
alone, so a batched system reproduces its lone trajectory to round-off (in practice bit for bit).

The run is the core's driver (:mod:`reference_dem.driver`; :class:`SoftDiskStepper`): a step is
``integ.step()`` then ``forces.commit()`` (the accepted step's last force evaluation stores any per-contact
law state, see :mod:`.laws`); the driver checks every ``check_every`` steps and at the frames, and records.
Every Trajectory's ``config`` is the DemConfig's ``to_dict()``, which names the tangential law.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from .. import driver
from ..errors import SimulationError
from ..scene import Scene
from ..state import State
from ..trajectory import Trajectory
from .compiled import resolve as resolve_backend
from .config import DemConfig
from .contact import ContactForces
from .integrators import make_integrator

#: Most progress callbacks per run (the driver's).
PROGRESS_CALLS = driver.PROGRESS_CALLS


#: The engine code written into every Trajectory (``Trajectory.engine_code``).
ENGINE_CODE = "reference_dem"


def model_name(config: DemConfig) -> str:
    """The model a config runs, as the registry names it: ``dem`` with the paper's viscous tangential law,
    ``dem-<law>`` with another (``dem-spring``: Cundall-Strack), so a Trajectory says which law made it."""
    return "dem" if config.tangential == "viscous" else f"dem-{config.tangential}"


class SoftDiskStepper(driver.Stepper):
    """The soft-disk engine under the core's run driver (:mod:`reference_dem.driver`): a batch of Scenes in one
    set of flat arrays, on the numpy path (:class:`NumpyPath`, stepped by the driver's stop loop) or the
    compiled one (:class:`.compiled.engine.CompiledPath`, the driver's batched form)."""

    engine_code, config_class, batches = ENGINE_CODE, DemConfig, True
    config_hints = {"PymunkConfig": "; a PymunkConfig runs with swirl_pymunk.simulate"}

    def model_name(self, config: DemConfig) -> str:
        return model_name(config)

    def prepare(self, scenes: list[Scene], config: DemConfig) -> None:
        self.backend = resolve_backend(config)  # before any work: "numba" without numba fails here
        self.config, self.count, self.floor = config, len(scenes), None

    def take_initial(self, scenes: list[Scene], config: DemConfig, inits: list) -> list:
        """On the floor a start may also give z, vz and spin vectors (``reference_dem.state.FLOOR_KEYS``): kept
        here."""
        self.extras = None
        if not config.floor:
            return inits
        from ..state import split_floor_initial

        split = [split_floor_initial(ini, sc.n, "initial" if len(scenes) == 1 else f"initial[{k}]")
                 for k, (sc, ini) in enumerate(zip(scenes, inits, strict=True))]
        self.extras = [b for _, b in split]
        return [a for a, _ in split]

    def build(self, scenes: list[Scene], config: DemConfig, starts: list[State]) -> None:
        if config.floor:  # the floor keeps its own loop (floor_run.run) for now: run_all
            self.scenes, self.starts, self.owns_loop, self.floor = scenes, starts, True, None
            return
        if self.backend == "numba":
            from .compiled.engine import CompiledPath

            path = CompiledPath(scenes, config, starts, self.schedule.sample_every)
        else:
            path = NumpyPath(scenes, config, starts)
        self.path, self.batched = path, self.backend == "numba"
        # The path's methods bound here: the driver calls them directly (no forwarding frame per stop).
        self.step, self.check, self.read, self.advance = path.step, path.check, path.read, path.advance

    def run_all(self, rec, progress) -> None:
        from .floor_run import run as run_floor

        states = [(s.pos.copy(), s.vel.copy(), s.angle.copy(), s.spin.copy()) for s in self.starts]
        extras = self.extras if self.extras is not None else [{} for _ in self.scenes]
        self.floor = run_floor(self.scenes, self.config, self.schedule, states, extras, rec, progress,
                               PROGRESS_CALLS, self.backend)

    def system_extras(self, s: int) -> tuple[dict, dict]:
        run = self.floor
        if run is None:
            return {}, {}
        lo, hi = int(sum(sc.n for sc in self.scenes[:s])), int(sum(sc.n for sc in self.scenes[:s + 1]))
        fields = {} if run.get("z") is None else {"z": run["z"][:, lo:hi].copy(),
                                                  "spin_xyz": run["spin_xyz"][:, lo:hi].copy()}
        return {"floor": run["floor"][s], "floor_contact": run["floor_contact"][s]}, fields

    def info(self) -> dict:
        run = self.floor
        if run is not None:
            builds, spins, backend = run["neighbour_builds"], run["spins_integrated"], run["backend"]
        else:
            builds, spins, backend = self.path.builds, self.path.dim == 3, self.backend
        return {"integrator": self.config.integrator, "systems_in_batch": self.count, "neighbour_builds": builds,
                "spins_integrated": spins, "backend": backend}


class NumpyPath:
    """The numpy path: ContactForces and a registered integrator, stepped in Python (the reference). Each
    accepted step is ``integ.step()`` then ``forces.commit()`` (see the module docstring)."""

    def __init__(self, scenes: list[Scene], config: DemConfig, starts: list[State]) -> None:
        self.dt = config.dt
        self.forces = forces = ContactForces(scenes, config)
        self.dim = dim = 3 if forces.friction else 2
        self.ang0 = np.concatenate([s.angle for s in starts])
        self.spin0 = np.concatenate([s.spin for s in starts])
        q0, v0 = np.zeros((forces.m, dim)), np.zeros((forces.m, dim))
        q0[:, :2] = np.concatenate([s.pos for s in starts])
        v0[:, :2] = np.concatenate([s.vel for s in starts])
        if dim == 3:
            q0[:, 2], v0[:, 2] = self.ang0, self.spin0
        self.integ = make_integrator(config.integrator, forces, self.dt)
        self.integ.start(0.0, q0, v0)

    @property
    def builds(self) -> int:
        return self.forces.neighbours.builds

    def step(self, k0: int, k1: int) -> None:
        step, commit = self.integ.step, self.forces.commit
        for _ in range(k1 - k0):
            step()
            commit()  # the step is accepted: laws with per-contact state store it (trial evaluations do not)

    def check(self, k: int) -> None:
        t = k * self.dt
        bad = self.forces.first_bad(t, self.integ.q, self.integ.v)
        if bad is not None:
            disk, why = bad
            s = int(self.forces.system[disk])
            raise SimulationError(why, system=s, disk=disk - int(self.forces.offsets[s]), time=t)

    def read(self, k: int) -> driver.Frame:
        q, v = self.integ.q, self.integ.v
        if self.dim == 3:
            return q[:, :2], v[:, :2], q[:, 2], v[:, 2], None
        return q[:, :2], v[:, :2], self.ang0 + self.spin0 * (k * self.dt), self.spin0, None

    def advance(self, *args: object) -> None:  # pragma: no cover - the numpy path runs the stop loop
        raise NotImplementedError


def simulate(
    scenes: Scene | Sequence[Scene],
    config: DemConfig | None = None,
    *,
    periods: float,
    settle: float = 0.0,
    sample_every: int | None = None,
    seed: int | Sequence[int] = 0,
    fields: Sequence[str] = ("vel", "angle", "spin"),
    initial: dict | Sequence[dict | None] | None = None,
    progress: Callable[[float], None] | None = None,
    keep_frames: int | None = None,
) -> Trajectory | list[Trajectory]:
    """Integrate one Scene (returns a Trajectory) or a batch (a sequence; returns a list).

    Args:
        scenes: a Scene or a sequence of Scenes (any mix of N, parameters, seeds); all must share the
            drive period (one schedule for the batch).
        config: engine configuration (default ``DemConfig()``); dt is validated against every scene.
        periods, settle, sample_every: recorded periods, unrecorded settling periods and steps between
            frames (see :func:`make_schedule`); the first frame is at t = settle_steps * dt.
        seed: int, or one per scene: seed of :func:`initial_state`.
        fields: optional Trajectory fields to record, a subset of ("vel", "angle", "spin").
        initial: lab-frame state at t = 0: a :class:`~reference_dem.state.State` (or a dict with pos (N,2),
            vel (N,2) and optionally angle (N,), spin (N,)); a list of such or None for a batch. Overrides
            ``seed`` placement.
        progress: optional callable(fraction_done), called at most ~200 times.
        keep_frames: None (default) keeps every recorded frame. An integer k >= 1 keeps only the last k
            frames and accumulates the observables while the run goes (:mod:`reference_dem.accumulate`:
            memory independent of the run's length); they are in ``info["summary"]``.

    Raises:
        StabilityError: dt past the integrator's stability limit (unless config.force).
        SimulationError: a NaN, a disk more than its radius outside the wall, or an overlap deeper than
            ``config.max_overlap_fraction`` of the radius (names system, disk, time).
    """
    return driver.simulate(SoftDiskStepper(), scenes, config, periods=periods, settle=settle,
                           sample_every=sample_every, seed=seed, fields=fields, initial=initial,
                           progress=progress, keep_frames=keep_frames)

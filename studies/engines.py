"""One door per engine: the registry ``ENGINES`` of engine objects, and the contract for adding one. CGS units.

Every study, benchmark, stress test and ``swirl run`` reaches an engine only through this module
(``get(name)`` or ``ENGINES``); nothing outside the engines themselves branches on an engine's name
(``tests/studies/test_house.py`` greps for it). CLI choices (``--engine``, ``--engines``) and per-engine options
(``--dt-<name>``, ``--set-<name>``) are generated from the registry.

Adding an engine (the written contract, in the spirit of scipy's ``OdeSolver``)
------------------------------------------------------------------------------
Subclass :class:`Engine`, set the class attributes and implement :meth:`Engine.simulate`,
:meth:`Engine.guard_limit` and :meth:`Engine.impacts`, then add one instance to ``ENGINES``:

``name``
    the engine label written into every results row, Trajectory and figure legend (lower case, no spaces;
    a contract with users: never rename).
``label``
    one line for legends and ``--help``.
``contact_model``
    the contact law in words, recorded in every results row (``contact_model`` column) and ``swirl run``.
``config_class``
    a frozen dataclass with ``to_dict``/``from_dict``/``replace``, a ``dt`` field [s] and ``validate(scene)``
    raising ``StabilityError``; its fields are the engine's ``--set KEY=VALUE`` settings.
``batched``
    True if one call integrates many systems together (one task may then carry many points).
``cost_per_disk_step``
    seconds of one core per disk per step at the default config, for progress ETAs and task balancing
    (measured, see the subclass); :meth:`cost` turns it into a run's estimate. The sweep runner
    (``studies/sweep.py``) uses only :meth:`cost`, ``batched``, ``contact_model`` and :meth:`simulate`.

``DEFAULT_STUDY_ENGINES`` names the engines the studies run unless ``--engines`` says otherwise.

:meth:`simulate` takes a sequence of Scenes (one seed each) and returns, per system and in order, either
its :class:`~reference_dem.Trajectory` (with ``engine == name``) or the :class:`~reference_dem.SimulationError`
that stopped it: one failing system never costs the others. Configuration errors (``StabilityError``,
``ValueError``) are raised before any work.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from collections.abc import Callable, Sequence
from typing import Any, ClassVar

from reference_dem import Scene, SimulationError, StabilityError, Trajectory

#: Optional Trajectory fields recorded by default.
DEFAULT_FIELDS = ("vel", "angle", "spin")

Progress = Callable[[float], None] | None
Result = Trajectory | SimulationError


def _convert(value: str, annotation: Any, default: Any) -> Any:
    kind = type(default) if default is not None else str
    if isinstance(annotation, str):
        kind = {"int": int, "float": float, "bool": bool, "str": str}.get(annotation.split("|")[0].strip(), kind)
    elif annotation in (int, float, bool, str):
        kind = annotation
    if kind is bool:
        low = value.strip().lower()
        if low in ("1", "true", "yes", "on"):
            return True
        if low in ("0", "false", "no", "off"):
            return False
        raise ValueError(f"expected a boolean (true/false), got {value!r}")
    try:
        return kind(value)
    except ValueError:
        raise ValueError(f"expected {kind.__name__}, got {value!r}") from None


class Engine:
    """Base class of the engines in ``ENGINES``: see the module docstring for the contract."""

    name: ClassVar[str] = ""
    label: ClassVar[str] = ""
    contact_model: ClassVar[str] = ""
    config_class: ClassVar[type] = type(None)
    batched: ClassVar[bool] = False
    cost_per_disk_step: ClassVar[float] = 1e-5
    #: Settings that :meth:`default_config` fixes for this engine (e.g. a contact law), as config fields.
    config_defaults: ClassVar[dict[str, Any]] = {}
    #: True if :meth:`simulate` takes ``keep_frames=k``: keep the last k frames and accumulate the
    #: observables while running (``reference_dem.accumulate``; ``info["summary"]``), so a run's memory
    #: does not grow with its length. Callers use :func:`reference_dem.observables.run_summary` either way.
    streams: ClassVar[bool] = False

    # ---- configuration ---------------------------------------------------------------------------------
    def default_config(self) -> Any:
        return self.config_class(**self.config_defaults)

    def make_config(self, settings: dict[str, str] | None = None, **typed: Any) -> Any:
        """The default config with ``settings`` (strings, from ``--set KEY=VALUE``) and typed overrides
        (``None`` values are ignored, so ``dt=args.dt`` keeps the default when the option was not given)."""
        cls = self.config_class
        fields = {f.name: f for f in dataclasses.fields(cls)}
        try:
            hints = typing.get_type_hints(cls)
        except Exception:
            hints = {}
        base = self.default_config()
        changes: dict[str, Any] = {}
        for key, raw in (settings or {}).items():
            if key not in fields:
                raise ValueError(f"--set {key}={raw}: {cls.__name__} has no setting {key!r}; settings: "
                                 f"{', '.join(sorted(fields))}")
            try:
                changes[key] = _convert(raw, hints.get(key, fields[key].type), getattr(base, key))
            except ValueError as exc:
                raise ValueError(f"--set {key}={raw}: {exc}") from None
        changes.update({k: v for k, v in typed.items() if v is not None})
        return dataclasses.replace(base, **changes) if changes else base

    def config_from_dict(self, values: dict[str, Any]) -> Any:
        """Rebuild a config from its ``to_dict()`` (e.g. read back from a table or settings file)."""
        return self.config_class.from_dict(values)

    # ---- running ---------------------------------------------------------------------------------------
    def simulate(
        self,
        scenes: Sequence[Scene],
        config: Any,
        *,
        periods: float,
        settle: float = 0.0,
        seeds: Sequence[int],
        sample_every: int | None = None,
        fields: Sequence[str] = DEFAULT_FIELDS,
        initial: Sequence[dict | None] | None = None,
        progress: Progress = None,
    ) -> list[Result]:  # pragma: no cover - abstract
        raise NotImplementedError

    def simulate_one(self, scene: Scene, config: Any, *, seed: int = 0, initial: dict | None = None,
                     **kw: Any) -> Trajectory:
        """One system; raises its SimulationError instead of returning it."""
        (out,) = self.simulate([scene], config, seeds=[seed], initial=[initial], **kw)
        if isinstance(out, SimulationError):
            raise out
        return out

    def guard_limit(self, scene: Scene, config: Any) -> float:  # pragma: no cover - abstract
        """Largest dt [s] that ``config.validate(scene)`` accepts (inf if none)."""
        raise NotImplementedError

    def cost(self, scene: Scene, config: Any, periods: float, settle: float = 0.0) -> float:
        """Estimated seconds of one core to run ``scene`` for ``settle + periods`` drive periods."""
        steps = (periods + settle) * scene.period / config.dt
        return steps * max(scene.n, 1) * self.disk_step_cost(config)

    def disk_step_cost(self, config: Any) -> float:
        """Seconds of one core per disk per step under ``config`` (default: ``cost_per_disk_step``)."""
        return self.cost_per_disk_step

    def impacts(self, config: Any, stiffness: float | None = None) -> dict[str, float]:  # pragma: no cover
        """The two-body impact probe at ``config``: restitution of a head-on disk-disk and disk-wall impact
        (``e_disk``, ``e_wall`` and their relative errors ``e_disk_err``, ``e_wall_err`` against the Scene's
        values) and the spin [rad/s] an oblique wall impact (v_n = 10 cm/s, slip 1 cm/s, mu = 0.5) leaves
        (``spin``). ``stiffness`` [dyn/cm] defaults to the paper's Y."""
        raise NotImplementedError


def _bisect_guard(ok: Callable[[float], bool]) -> float:
    lo, hi = 1e-9, 10.0
    if ok(hi):
        return math.inf
    for _ in range(60):
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def one_by_one(run: Callable[..., Trajectory], scenes: Sequence[Scene], seeds: Sequence[int],
               inits: Sequence[dict | None], progress: Progress) -> list[Result]:
    """``run(scene, seed=, initial=, progress=)`` for each system in turn; a system that raises its
    SimulationError gets it as its result, so one failure never costs the others."""
    out: list[Result] = []
    for k, (sc, sd, ini) in enumerate(zip(scenes, seeds, inits, strict=True)):
        sub = None if progress is None else (lambda x, k=k: progress((k + x) / len(scenes)))
        try:
            out.append(run(sc, seed=int(sd), initial=ini, progress=sub))
        except SimulationError as exc:
            out.append(exc)
    return out


class DemEngine(Engine):
    """The soft-disk engine (``reference_dem.dem``; numpy, or its numba kernel) with the paper's viscous law."""

    streams = True

    name = "dem"
    label = "soft disks (paper's viscous law)"
    contact_model = "soft spring-dashpot, viscous tangential (paper)"
    batched = True
    #: Measured on the numpy path: the batched N = 1..42 ensemble costs 3.8-5.8 us per system-step at ~21
    #: disks a system (studies/results/bench_dem.md), ~2.5e-7 s per disk-step; lone systems pay more.
    cost_per_disk_step = 4e-7
    #: The same on the numba backend: 0.74 us per system-step of the ensemble (studies/results/
    #: bench_backend.md), ~3.5e-8 s per disk-step; a study task also pays its observables (~2x here).
    cost_per_disk_step_compiled = 7e-8

    def disk_step_cost(self, config):
        from reference_dem.dem.compiled import resolve

        return self.cost_per_disk_step_compiled if resolve(config) == "numba" else self.cost_per_disk_step

    @property
    def config_class(self) -> type:  # type: ignore[override]
        from reference_dem.dem import DemConfig

        return DemConfig

    def simulate(self, scenes, config, *, periods, settle=0.0, seeds, sample_every=None, fields=DEFAULT_FIELDS,
                 initial=None, progress=None, keep_frames=None):
        from reference_dem.dem import simulate

        scenes = list(scenes)
        seeds = [int(s) for s in seeds]
        inits = [None] * len(scenes) if initial is None else list(initial)
        kw = dict(periods=periods, settle=settle, sample_every=sample_every, fields=tuple(fields),
                  keep_frames=keep_frames)
        try:
            return list(simulate(scenes, config, seed=seeds, initial=inits, progress=progress, **kw))
        except SimulationError as exc:
            if len(scenes) == 1:
                return [exc]
        # A batch failed: rerun its systems one by one, so only the failing one is lost.
        return one_by_one(lambda sc, **one: simulate(sc, config, **one, **kw), scenes, seeds, inits, progress)

    def guard_limit(self, scene, config):
        return float(config.stability(scene)["dt_limit"])

    def impacts(self, config, stiffness=None):
        from reference_dem.dem.impacts import probe

        return probe(config, stiffness)


class PymunkEngine(Engine):
    """Chipmunk2D through pymunk (``swirl_pymunk``): a kinematic ring wall and impulse contacts."""

    streams = True

    name = "pymunk"
    label = "impulse contacts (pymunk)"
    contact_model = "rigid impulses, Coulomb friction (Chipmunk)"
    batched = False
    #: Measured: 11.4 simulated s per CPU s at N = 42, dt = 5e-4 s (studies/results/bench_pymunk.md):
    #: 2000 steps/s * 42 disks -> ~1.0e-5 s per disk-step, wall ring included.
    cost_per_disk_step = 1.0e-5

    @property
    def config_class(self) -> type:  # type: ignore[override]
        from swirl_pymunk import PymunkConfig

        return PymunkConfig

    def simulate(self, scenes, config, *, periods, settle=0.0, seeds, sample_every=None, fields=DEFAULT_FIELDS,
                 initial=None, progress=None, keep_frames=None):
        from swirl_pymunk import simulate

        scenes = list(scenes)
        inits = [None] * len(scenes) if initial is None else list(initial)
        kw = dict(periods=periods, settle=settle, sample_every=sample_every, fields=tuple(fields),
                  keep_frames=keep_frames)
        return one_by_one(lambda sc, **one: simulate(sc, config, **one, **kw), scenes, seeds, inits, progress)

    def guard_limit(self, scene, config):
        def ok(dt: float) -> bool:
            try:
                config.replace(dt=dt, force=False).validate(scene)
            except StabilityError:
                return False
            return True

        return _bisect_guard(ok)

    def impacts(self, config, stiffness=None):
        from swirl_pymunk.impacts import probe

        return probe(config, stiffness)


#: The engines by name, in the order CLIs list them.
class DemSpringEngine(DemEngine):
    """The numpy soft-disk engine with the Cundall-Strack tangential spring (``DemConfig.tangential="spring"``,
    ``reference_dem.dem.laws.CundallStrack``): the same engine and normal law, a different tangential law."""

    name = "dem-spring"
    label = "soft disks, Cundall-Strack spring"
    contact_model = "soft spring-dashpot, Cundall-Strack tangential spring with history (default k_t = 2/7 Y)"
    config_defaults = {"tangential": "spring"}
    #: Measured: the spring law costs 1.3x the viscous law per system-step in the batched N = 1..42 ensemble
    #: (142 vs 109 us per batch step, same run; H1's report for issue 12).
    cost_per_disk_step = 5.2e-7

    def simulate(self, scenes, config, **kw):
        out = super().simulate(scenes, config, **kw)
        # The soft-disk engine labels its Trajectories "dem"; this entry's runs carry their own name.
        return [dataclasses.replace(r, engine=self.name) if isinstance(r, Trajectory) else r for r in out]


class MujocoEngine(Engine):
    """MuJoCo (``swirl_mujoco``, optional extra ``mujoco``): soft-constraint contacts solved by convex optimisation,
    planar disks and a ring wall on a driven body. The registry loads without mujoco; running it then raises one
    line saying how to install it."""

    name = "mujoco"
    label = "soft constraints (MuJoCo)"
    contact_model = "soft constraints, regularised friction cone, no tangential spring (MuJoCo)"
    batched = False
    #: Measured at dt = 2e-4 s (studies/results/bench_mujoco.md): 150-650 us a step at N = 20-42 on the shared
    #: machine, ~1.2e-5 s per disk-step (the elliptic-cone Newton solve dominates in dense packs).
    cost_per_disk_step = 1.2e-5

    @property
    def config_class(self) -> type:  # type: ignore[override]
        from swirl_mujoco.config import MujocoConfig

        return MujocoConfig

    def simulate(self, scenes, config, *, periods, settle=0.0, seeds, sample_every=None, fields=DEFAULT_FIELDS,
                 initial=None, progress=None):
        from swirl_mujoco import require, simulate

        require()
        scenes = list(scenes)
        inits = [None] * len(scenes) if initial is None else list(initial)
        kw = dict(periods=periods, settle=settle, sample_every=sample_every, fields=tuple(fields))
        return one_by_one(lambda sc, **one: simulate(sc, config, **one, **kw), scenes, seeds, inits, progress)

    def guard_limit(self, scene, config):
        return float(config.dt_limit(scene))

    def impacts(self, config, stiffness=None):
        from swirl_mujoco import require
        from swirl_mujoco.impacts import probe

        require()
        return probe(config, stiffness)


ENGINES: dict[str, Engine] = {e.name: e for e in (DemEngine(), DemSpringEngine(), PymunkEngine(), MujocoEngine())}

#: The engines a study runs when ``--engines`` is not given: the set behind the committed results (kept
#: fixed for their reproducibility); an engine added to ``ENGINES`` later joins a study by ``--engines``.
DEFAULT_STUDY_ENGINES: tuple[str, ...] = ("dem", "pymunk")


def names() -> list[str]:
    """Engine names, in registry order (CLI choices)."""
    return list(ENGINES)


def get(name: str) -> Engine:
    """The engine called ``name``; a ValueError naming the choices otherwise."""
    try:
        return ENGINES[name]
    except KeyError:
        raise ValueError(f"unknown engine {name!r}; choose from {', '.join(ENGINES)}") from None


# ---- compatibility with the pre-registry call sites (to be removed once every caller uses get()) --------


def config_class(name: str) -> type:
    return get(name).config_class


def make_config(name: str, settings: dict[str, str] | None = None, **typed: Any) -> Any:
    return get(name).make_config(settings, **typed)


def config_from_dict(name: str, values: dict[str, Any]) -> Any:
    return get(name).config_from_dict(values)


def simulate(name: str, scenes: Sequence[Scene], config: Any, *, seeds: Sequence[int], **kw: Any) -> list[Trajectory]:
    """Run ``scenes`` on engine ``name``; raises the first system's SimulationError (old behaviour)."""
    out = get(name).simulate(scenes, config, seeds=seeds, **kw)
    for r in out:
        if isinstance(r, SimulationError):
            raise r
    return out


__all__ = ["DEFAULT_FIELDS", "DEFAULT_STUDY_ENGINES", "ENGINES", "DemEngine", "DemSpringEngine", "Engine",
           "MujocoEngine", "PymunkEngine", "get", "names"]

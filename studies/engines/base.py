"""The base class of every engine entry, with the written contract for adding one. CGS units.

Adding an engine (in the spirit of scipy's ``OdeSolver``): one module ``studies/engines/<name>.py`` with a
subclass of :class:`Engine`, one line in ``studies/engines/__init__.py`` (``ENGINES``), one optional-dependency
line in ``pyproject.toml``. Nothing else: every study, benchmark, stress test and figure asks the entry (its
attributes and methods below) and falls back on the generic defaults here when the entry says nothing.

Required
--------
``name``
    the registry name (the model): written into the ``engine`` column of every results row, figure legends and
    the CLI choices (``--engine``, ``--engines``, ``--dt-<name>``, ``--set-<name>``). Lower case, no spaces; a
    contract with users: never rename.
``label``
    one line for legends and ``--help``.
``contact_model``
    the contact law in words, recorded in every results row (``contact_model`` column) and by ``swirl run``.
``config_class``
    a frozen dataclass with ``to_dict``/``from_dict``/``replace``, a ``dt`` field [s] and ``validate(scene)``
    raising ``StabilityError`` (or ``ValueError``) for a scene it cannot run; its fields are the entry's
    ``--set KEY=VALUE`` settings.
:meth:`simulate`
    see its docstring: a sequence of Scenes (one seed each) in, per system and in order either its
    :class:`~reference_dem.Trajectory` or the :class:`~reference_dem.SimulationError` that stopped it out.
:meth:`guard_limit`
    the largest dt [s] ``config.validate(scene)`` accepts (``inf`` if none).

Optional (generic defaults)
---------------------------
``batched``
    True if one call integrates many systems together (one task may then carry many points); default False.
``cost_per_disk_step``
    seconds of one core per disk per step at the default config (measured), for progress ETAs and task
    balancing; :meth:`cost` turns it into a run's estimate.
``config_defaults``
    config fields this entry fixes (e.g. a contact law), applied by :meth:`default_config`.
``in_default_studies``
    True if the studies run this entry when ``--engines`` is not given (``DEFAULT_STUDY_ENGINES``).
``studies``
    names of studies (beyond the default set) this entry joins by default, or whose role it plays
    (e.g. ``"stiffness"``: the entry whose tangential spring the stiffness study varies; ``"reversal"``: one
    of the main study's engines that ``make study`` and ``make study-full`` run, asking
    ``engines.for_study("reversal")``, while ``swirl study reversal`` without ``--engines`` keeps the default
    set behind the committed folders).
``style``
    colour and marker of the entry in every figure (``{"color": ..., "marker": ...}``); None: the next of
    ``studies.figures.FALLBACK_STYLES``.
:meth:`impacts`
    the two-body impact probe (restitution and spin; see its docstring); default: NotImplementedError (the
    stress test's impact columns and the generic bench family need it).
:meth:`stress_profile`
    a :class:`StressProfile` (dt families and ladders, theory limits, spin reference, presets of the stress
    test); default: one family at the defaults, a dt ladder around :meth:`guard_limit`.
:meth:`bench_family`
    the work-precision family of ``swirl bench accuracy`` (``studies.bench.families.Family``: settings grid,
    references, Pareto default); default: the default config alone.
:meth:`wall_face`
    distance [cm] from the dish centre to the wall's inner face at polar angle ``phi`` (the oblique-impact
    table aims there); default: the dish radius (a round wall).
``unused_scene_fields`` / :meth:`scene_fields_unused`
    Scene fields the entry's physics does not read (with a given config): a value set for one is warned
    about by ``swirl run`` and the studies; default: none.
``benches``
    modules of the entry's own benchmarks (``swirl bench <COMMAND>``): each defines ``COMMAND``, ``HELP``,
    ``add_arguments(parser)`` and ``run(args) -> int``; its docstring is the command's description.
"""

from __future__ import annotations

import dataclasses
import math
import time
import typing
from collections.abc import Callable, Mapping, Sequence
from typing import Any, ClassVar

import numpy as np

from reference_dem import Scene, SimulationError, StabilityError, Trajectory, make_schedule
from reference_dem.placement import initial_state
from reference_dem.state import State, as_state
from reference_dem.trajectory import OPTIONAL_FIELDS

#: Optional Trajectory fields recorded by default.
DEFAULT_FIELDS = ("vel", "angle", "spin")
#: Polar angle [rad] where the oblique-impact table strikes the wall: a round wall looks the same at every
#: angle; a faceted one (pymunk's 96-segment ring) is struck at a segment's middle. The committed table uses
#: pi / 96 for every engine.
WALL_ANGLE = math.pi / 96

Progress = Callable[[float], None] | None
Result = Trajectory | SimulationError


def _convert(value: str, annotation: Any, default: Any) -> Any:
    kind = type(default) if default is not None else str
    if isinstance(annotation, str):
        kind = {"int": int, "float": float, "bool": bool, "str": str}.get(annotation.split("|")[0].strip(), kind)
    elif annotation in (int, float, bool, str):
        kind = annotation
    else:  # an optional setting (float | None, default None): its first non-None type
        kinds = [a for a in typing.get_args(annotation) if a in (int, float, bool, str)]
        kind = kinds[0] if kinds else kind
    if kind is not str and value.strip().lower() == "none" and type(None) in typing.get_args(annotation):
        return None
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


@dataclasses.dataclass(frozen=True)
class StressProfile:
    """What ``swirl stress`` knows about one engine (every hook optional; None: the generic behaviour).

    ``families``: the dt section's setting families, (label, config overrides) each; None: one family named
    after the engine at its defaults. ``ladder(settings, label, overrides) -> list of dt [s]``: the dt values
    scanned for a family; None: steps of sqrt 2 around :meth:`Engine.guard_limit` at N = 2.
    ``spin_reference(settings, scene) -> config overrides``: the converged run whose oblique-impact spin the
    impact errors are measured against; None: no spin error. ``theory(label, stiffness_factor) -> {name: dt
    [s]}``: theoretical dt limits (``theory_<name>`` columns of limits.csv); None: none. ``overlay(ax, label,
    group)``: lines drawn over the engine's dt map; None: the guard's limit at the paper's scene.
    ``stiffness_note``: words added to the dt map's stiffness axis. ``presets``: preset name -> settings keys
    this engine adds to the stress settings (e.g. its dt list, its long-run length ``long_<name>`` in periods).
    """

    families: tuple[tuple[str, dict[str, Any]], ...] | None = None
    ladder: Callable[[dict, str, dict], list[float]] | None = None
    spin_reference: Callable[[dict, Scene], dict[str, Any]] | None = None
    theory: Callable[[str, float], dict[str, float]] | None = None
    overlay: Callable[..., None] | None = None
    stiffness_note: str = ""
    presets: dict[str, dict[str, Any]] = dataclasses.field(default_factory=dict)


class Engine:
    """Base class of the entries in ``studies.engines.ENGINES``: see the module docstring for the contract."""

    name: ClassVar[str] = ""
    #: The code that integrates the entry's runs (its package, e.g. ``reference_dem``): several entries (models)
    #: may share one engine code. Recorded as ``engine_code`` in every Trajectory and results row.
    code: ClassVar[str] = ""
    label: ClassVar[str] = ""
    contact_model: ClassVar[str] = ""
    config_class: ClassVar[type] = type(None)
    batched: ClassVar[bool] = False
    cost_per_disk_step: ClassVar[float] = 1e-5
    #: Settings that :meth:`default_config` fixes for this engine (e.g. a contact law), as config fields.
    config_defaults: ClassVar[dict[str, Any]] = {}
    in_default_studies: ClassVar[bool] = False
    studies: ClassVar[frozenset[str]] = frozenset()
    style: ClassVar[dict[str, str] | None] = None
    benches: ClassVar[tuple[str, ...]] = ()
    #: True if :meth:`simulate` takes ``keep_frames=k``: keep the last k frames and accumulate the
    #: observables while running (``reference_dem.accumulate``; ``info["summary"]``), so a run's memory
    #: does not grow with its length. Callers use :func:`reference_dem.observables.run_summary` either way.
    streams: ClassVar[bool] = False
    #: Scene fields the entry's physics never reads (e.g. the viscous tangential rate gamma_t in an engine
    #: without that law): a value given for one has no effect, and ``swirl run`` and the studies warn once.
    unused_scene_fields: ClassVar[tuple[str, ...]] = ()

    def scene_fields_unused(self, config: Any) -> tuple[str, ...]:
        """The Scene fields that a run with ``config`` does not read (default :attr:`unused_scene_fields`)."""
        return self.unused_scene_fields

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

    def _config(self, config: Any) -> Any:
        """``config``, or this entry's default for None; a one-line ValueError for another engine's config."""
        if config is None:
            return self.default_config()
        if not isinstance(config, self.config_class):
            raise ValueError(f"config: engine {self.name!r} takes a {self.config_class.__name__}, got "
                             f"{type(config).__name__}")
        return config

    def has_setting(self, field: str) -> bool:
        """True if the entry's config has the field ``field`` (a ``--set`` key)."""
        return field in {f.name for f in dataclasses.fields(self.config_class)}

    # ---- running ---------------------------------------------------------------------------------------
    @typing.final
    def simulate(
        self,
        scenes: Scene | Sequence[Scene],
        config: Any = None,
        *,
        periods: float,
        settle: float = 0.0,
        seeds: int | Sequence[int] | None = None,
        sample_every: int | None = None,
        fields: Sequence[str] = DEFAULT_FIELDS,
        initial: Sequence[State | dict | None] | None = None,
        progress: Progress = None,
        keep_frames: int | None = None,
    ) -> list[Result]:
        """Run each Scene for ``settle`` unrecorded then ``periods`` recorded drive periods; per system, in
        order, its :class:`~reference_dem.Trajectory` or the :class:`~reference_dem.SimulationError` that
        stopped it (one failing system never costs the others). Not to be overridden: engines implement
        :meth:`_run`.

        Args:
            scenes: a Scene or a sequence of Scenes (N systems).
            config: an instance of ``config_class``; None means this entry's :meth:`default_config`.
            periods, settle: recorded and unrecorded drive periods (> 0, >= 0).
            seeds: one int >= 0 per scene (or one int for all; default 0): the seed of the start.
            sample_every: steps between recorded frames (default: about 50 frames a period).
            fields: optional Trajectory fields to record, a subset of ("vel", "angle", "spin").
            initial: one :class:`~reference_dem.state.State` (or dict of its arrays) or None per scene: the
                lab-frame state at t = 0; None: the crystal start (``reference_dem.placement.initial_state``).
            progress: optional callable(fraction done, 0..1).
            keep_frames: None keeps every frame; k >= 1 (only where ``streams``) keeps the last k and
                accumulates the observables while running (``info["summary"]``).

        Before any work, ValueError (or StabilityError) in one line naming the argument or field: a bad
        scene, seed, initial state, field or run length, a config of another engine, a scene the config
        cannot run (``config.validate(scene)``). Each Trajectory is stamped with ``engine`` = the model that
        ran (:meth:`model_name` of the config), ``engine_code`` = :attr:`code` and ``info["wall_s"]``.
        """
        scenes = _scene_list(scenes)
        config = self._config(config)
        seeds = _seed_list(seeds, len(scenes))
        states = _state_list(initial, scenes)
        fields = _field_list(fields)
        for k, sc in enumerate(scenes):
            make_schedule(sc.period, config.dt, periods, settle, sample_every)
            try:
                config.validate(sc)
            except (StabilityError, ValueError) as exc:
                raise type(exc)(f"scenes[{k}]: {exc}" if len(scenes) > 1 else str(exc)) from None
        starts = [self.start(sc, sd) if st is None else st for sc, sd, st in zip(scenes, seeds, states, strict=True)]
        kw: dict[str, Any] = dict(periods=periods, settle=settle, sample_every=sample_every, fields=fields)
        if keep_frames is not None:
            if not self.streams:
                raise ValueError(f"keep_frames: engine {self.name!r} keeps every frame (streams = False); "
                                 "leave keep_frames at None")
            if isinstance(keep_frames, bool) or not isinstance(keep_frames, int) or keep_frames < 1:
                raise ValueError(f"keep_frames: an integer >= 1, got {keep_frames!r}")
            kw["keep_frames"] = keep_frames  # passed to _run only when given: engines without it never see it
        t0 = time.perf_counter()
        try:
            out = list(self._run(scenes, config, seeds=seeds, states=starts, progress=progress, **kw))
        except SimulationError as exc:
            if len(scenes) == 1:
                out = [exc]
            else:
                # A batch failed as a whole: rerun its systems one by one, so only the failing one is lost.
                out = self.one_at_a_time(
                    lambda sc, seed, state, progress: self._run([sc], config, seeds=[seed], states=[state],
                                                                progress=progress, **kw)[0],
                    scenes, seeds, starts, progress)
        if len(out) != len(scenes):
            raise RuntimeError(f"{type(self).__name__}._run returned {len(out)} results for {len(scenes)} scenes")
        wall = (time.perf_counter() - t0) / len(scenes)
        model = self.model_name(config)
        return [self._stamp(r, model, config, wall) for r in out]

    def _stamp(self, result: Result, model: str, config: Any, wall: float) -> Result:
        if isinstance(result, SimulationError):
            return result
        if isinstance(result, BaseException):
            raise result
        info = dict(result.info)
        info.setdefault("wall_s", wall)
        info.setdefault("dt", config.dt)
        return dataclasses.replace(result, engine=model, engine_code=self.code, info=info)

    def _run(
        self,
        scenes: list[Scene],
        config: Any,
        *,
        seeds: list[int],
        states: list[State],
        periods: float,
        settle: float,
        sample_every: int | None,
        fields: tuple[str, ...],
        progress: Progress,
    ) -> list[Result]:  # pragma: no cover - abstract
        """The engine's work, called by :meth:`simulate` with checked arguments: ``scenes`` (N Scenes, each
        already accepted by ``config.validate``), ``config`` (an instance of ``config_class``), ``seeds`` (N
        ints >= 0), ``states`` (N :class:`~reference_dem.state.State` s, the lab-frame start at t = 0: pos
        (n, 2) [cm], vel (n, 2) [cm/s], angle (n,) [rad], spin (n,) [rad/s]; the crystal start already
        placed), the run length (``settle`` unrecorded then ``periods`` recorded drive periods, a frame every
        ``sample_every`` steps, see ``reference_dem.make_schedule``), ``fields`` (the optional Trajectory
        fields to record) and ``progress`` (None or a callable taking the fraction done, 0..1).

        Returns N results in order: a :class:`~reference_dem.Trajectory` (t (T,) [s], pos (T, n, 2) [cm],
        vel (T, n, 2) [cm/s], angle and spin (T, n), dish_pos and dish_vel (T, 2); lab frame; the first frame
        at t = settle steps x dt; ``info`` with at least ``dt`` and ``steps``) or the
        :class:`~reference_dem.SimulationError` that stopped that system. An engine with ``streams`` also takes
        ``keep_frames`` (an int >= 1, given only when the caller asks for it). It may instead raise one
        SimulationError for a whole batch; :meth:`simulate` then reruns each system alone. Engines that run
        systems one at a time implement it with :meth:`one_at_a_time`."""
        raise NotImplementedError

    def plain_loop(self, scene: Scene, config: Any, initial: dict, steps: int) -> float | None:
        """Wall seconds of ``steps`` steps of a plain script of the engine's library on the same scene, dt and
        solver settings (no checks, no recording): the benchmarks' cost floor. None: no such reference."""
        return None

    def one_at_a_time(self, run_one: Callable[..., Trajectory], scenes: Sequence[Scene], seeds: Sequence[int],
                      states: Sequence[State], progress: Progress) -> list[Result]:
        """``run_one(scene, seed, state, progress)`` for each system in turn (progress scaled to the whole);
        a system that raises its SimulationError gets it as its result, so one failure never costs the
        others."""
        out: list[Result] = []
        for k, (sc, sd, st) in enumerate(zip(scenes, seeds, states, strict=True)):
            sub = None if progress is None else (lambda x, k=k: progress((k + x) / len(scenes)))
            try:
                out.append(run_one(sc, int(sd), st, sub))
            except SimulationError as exc:
                out.append(exc)
        return out

    def start(self, scene: Scene, seed: int) -> State:
        """The crystal start of ``scene`` (``reference_dem.placement.initial_state``): at rest in the dish
        frame. An engine with its own placement overrides this."""
        pos, vel = initial_state(scene, seed)
        return State(pos=pos, vel=vel)

    def model_name(self, config: Any) -> str:
        """The registry name of the model ``config`` runs (default: this entry's ``name``). An engine whose
        config can select another entry's contact law names that entry, so labels follow the law that ran."""
        return self.name

    def simulate_one(self, scene: Scene, config: Any = None, *, seed: int = 0,
                     initial: State | dict | None = None, **kw: Any) -> Trajectory:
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

    # ---- what the studies ask (generic defaults) ------------------------------------------------------
    def stress_profile(self) -> StressProfile:
        """The stress test's knowledge of this entry (default: every hook generic)."""
        return StressProfile()

    def bench_family(self) -> Any:
        """The work-precision family of ``swirl bench accuracy`` (default: the default config alone)."""
        from studies.bench.families import generic_family

        return generic_family(self)

    def wall_face(self, scene: Scene, config: Any, phi: float) -> float:
        """Distance [cm] from the dish centre to the wall's inner face at polar angle ``phi`` [rad]."""
        return scene.dish_radius


def bisect_guard(ok: Callable[[float], bool]) -> float:
    """Largest dt [s] in [1e-9, 10] with ``ok(dt)`` (inf if 10 s passes), by bisection in log dt."""
    lo, hi = 1e-9, 10.0
    if ok(hi):
        return math.inf
    for _ in range(60):
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def validates(config: Any, scene: Scene) -> bool:
    """True if ``config.validate(scene)`` passes."""
    try:
        config.validate(scene)
    except StabilityError:
        return False
    return True


def _scene_list(scenes: Any) -> list[Scene]:
    if isinstance(scenes, Scene):
        return [scenes]
    if isinstance(scenes, (str, bytes)) or not isinstance(scenes, Sequence):
        raise ValueError(f"scenes: expected a Scene or a sequence of Scenes, got {type(scenes).__name__}")
    out = list(scenes)
    if not out:
        raise ValueError("scenes: empty (simulate needs at least one Scene)")
    for k, sc in enumerate(out):
        if not isinstance(sc, Scene):
            raise ValueError(f"scenes[{k}]: expected a Scene, got {type(sc).__name__}")
    return out


def _seed_list(seeds: Any, count: int) -> list[int]:
    if seeds is None:
        seeds = 0
    listed = [seeds] * count if isinstance(seeds, (int, np.integer)) and not isinstance(seeds, bool) else seeds
    if isinstance(listed, (str, bytes)) or not isinstance(listed, Sequence | np.ndarray):
        raise ValueError(f"seeds: expected an integer >= 0 or one per scene, got {type(seeds).__name__}")
    listed = list(listed)
    if len(listed) != count:
        raise ValueError(f"seeds: {len(listed)} seeds for {count} scenes")
    for k, sd in enumerate(listed):
        if isinstance(sd, bool) or not isinstance(sd, (int, np.integer)) or sd < 0:
            raise ValueError(f"seeds[{k}]: a seed is an integer >= 0, got {sd!r}")
    return [int(sd) for sd in listed]


def _state_list(initial: Any, scenes: list[Scene]) -> list[State | None]:
    if initial is None:
        return [None] * len(scenes)
    if isinstance(initial, (State, Mapping)):
        initial = [initial]
    if isinstance(initial, (str, bytes)) or not isinstance(initial, Sequence):
        raise ValueError(f"initial: expected one State (or None) per scene, got {type(initial).__name__}")
    if len(initial) != len(scenes):
        raise ValueError(f"initial: {len(initial)} states for {len(scenes)} scenes")
    return [as_state(st, sc, f"initial[{k}]") for k, (st, sc) in enumerate(zip(initial, scenes, strict=True))]


def _field_list(fields: Any) -> tuple[str, ...]:
    if isinstance(fields, str):
        fields = (fields,)
    out = tuple(fields)
    unknown = sorted(set(out) - set(OPTIONAL_FIELDS))
    if unknown:
        raise ValueError(f"fields: unknown {', '.join(map(repr, unknown))}; choose from {', '.join(OPTIONAL_FIELDS)}")
    return out

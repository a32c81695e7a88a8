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
    (e.g. ``"stiffness"``: the entry whose tangential spring the stiffness study varies).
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
``benches``
    modules of the entry's own benchmarks (``swirl bench <COMMAND>``): each defines ``COMMAND``, ``HELP``,
    ``add_arguments(parser)`` and ``run(args) -> int``; its docstring is the command's description.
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

    def has_setting(self, field: str) -> bool:
        """True if the entry's config has the field ``field`` (a ``--set`` key)."""
        return field in {f.name for f in dataclasses.fields(self.config_class)}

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
        """Run each Scene (seed ``seeds[k]``, initial state ``initial[k]`` or the engine's start) for ``settle``
        unrecorded then ``periods`` recorded drive periods, a frame every ``sample_every`` steps; per system,
        in order, its Trajectory or the SimulationError that stopped it (one failing system never costs the
        others). Configuration errors (StabilityError, ValueError) are raised before any work."""
        raise NotImplementedError

    def plain_loop(self, scene: Scene, config: Any, initial: dict, steps: int) -> float | None:
        """Wall seconds of ``steps`` steps of a plain script of the engine's library on the same scene, dt and
        solver settings (no checks, no recording): the benchmarks' cost floor. None: no such reference."""
        return None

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

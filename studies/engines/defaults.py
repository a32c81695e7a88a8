"""The generic defaults of the engine contract (``studies/engines/base.py``): what an entry that says nothing
gets, so a new engine runs every study, benchmark and stress test. CGS units.

:class:`Defaults` is the base of :class:`~studies.engines.base.Engine`: the optional class attributes
(batching, cost, study membership, style, benches, streaming, unused Scene fields), the configuration layer
(the default config, ``--set KEY=VALUE`` settings parsed against the config dataclass's type hints, a config
read back from a table) and the hooks the studies ask (cost estimate, impact probe, stress profile, bench
family, wall face). :class:`StressProfile` is what the stress test knows about one engine; :func:`bisect_guard`
and :func:`validates` help an entry write its ``guard_limit``.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from collections.abc import Callable, Sequence
from typing import Any, ClassVar

from reference_dem import Scene, StabilityError
from studies.bench.families import generic_family

#: Polar angle [rad] where the oblique-impact table strikes the wall: a round wall looks the same at every
#: angle; a faceted one (pymunk's 96-segment ring) is struck at a segment's middle. The committed table uses
#: pi / 96 for every engine.
WALL_ANGLE = math.pi / 96


def _convert(value: str, annotation: Any, default: Any) -> Any:
    """A ``--set`` value (text) as the config field's type (its annotation, else the default's type)."""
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


class Defaults:
    """The optional part of the contract with its generic values (see ``studies/engines/base.py``'s docstring);
    an entry overrides what it knows. Reads the required ``name`` and ``config_class`` of the entry."""

    name: ClassVar[str]
    config_class: ClassVar[type]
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
    #: Memory one disk of a run takes at least [bytes] (engine state, contacts, placement), from the peak RSS of
    #: large runs over the imports; :meth:`simulate` refuses a batch that cannot fit in the available memory.
    bytes_per_disk: ClassVar[float] = 1024.0
    #: Scene fields the entry's physics never reads (e.g. the viscous tangential rate gamma_t in an engine
    #: without that law): a value given for one has no effect, and ``swirl run`` and the studies warn once.
    unused_scene_fields: ClassVar[tuple[str, ...]] = ()

    #: The project's stress map (``swirl stress``, ``studies/results/stress/limits.csv``): stiffness factor
    #: (Scene.stiffness over the paper's Y) -> the largest dt [s] with every scanned dt up to it stable, for
    #: an entry whose guard lets it run where the map says it is not stable (:meth:`unstable_dt_warning`).
    measured_stable_dt: ClassVar[dict[float, float]] = {}

    def unstable_dt_warning(self, scene: Scene, config: Any, option: str) -> str | None:
        """One line if ``config.dt`` is past the stable dt of :attr:`measured_stable_dt` at the stiffest
        measured factor not above the scene's (stiffer is less stable, so that limit holds a fortiori), naming
        ``option`` (the user's spelling of dt) and the stable range; None otherwise or where nothing was
        measured."""
        factor = scene.stiffness / Scene().stiffness
        known = [f for f in self.measured_stable_dt if f <= factor * (1 + 1e-9)]
        if not known:
            return None
        at = max(known)
        limit = self.measured_stable_dt[at]
        if config.dt <= limit * (1 + 1e-9):
            return None
        return (f"engine {self.name} at {factor:g}x the paper's stiffness: dt = {config.dt:g} s is outside the "
                f"stable range the stress map measured at {at:g}x (dt <= {limit:g} s; studies/results/stress/"
                f"limits.csv); pass {option} {limit:g} or smaller for a stable run")

    def scene_fields_unused(self, config: Any) -> tuple[str, ...]:
        """The Scene fields that a run with ``config`` does not read (default :attr:`unused_scene_fields`)."""
        return self.unused_scene_fields

    def first_use_note(self, config: Any) -> str | None:
        """One line to print before the first run of ``config`` when it will be slow to start (e.g. a kernel
        compiled on first use), or None (default). Said by the commands before their runs start."""
        return None

    #: Config fields that change the contact law itself: a non-default value of one is named in the row's
    #: ``contact_model`` words (:meth:`describe_contact`), besides every changed setting in the labels.
    law_fields: ClassVar[tuple[str, ...]] = ()

    def floor_settings(self, mu_floor: float, mu_roll: float = 0.0) -> dict[str, Any] | None:
        """The config fields that run this entry's disks as spheres on the dish's floor with Coulomb coefficient
        ``mu_floor`` [-] and rolling resistance ``mu_roll`` [-] (0: none; the torque cap over R |F_N|), or None:
        no floor mode (the generic answer), or none with that rolling resistance. ``swirl study floor`` runs
        the entries that answer, with these fields over their config."""
        return None

    #: The name of the rolling-resistance model :meth:`floor_settings` maps ``mu_roll`` onto (figures and tables
    #: say it beside mu_roll: each engine has its own model); "" where there is none.
    rolling_model: ClassVar[str] = ""

    @property
    def has_floor(self) -> bool:
        """Whether the entry has a floor mode (:meth:`floor_settings` answers for a frictionless floor)."""
        return self.floor_settings(0.0) is not None

    # ---- configuration ---------------------------------------------------------------------------------
    def default_config(self) -> Any:
        return self.config_class(**self.config_defaults)

    def changed_settings(self, config: Any) -> dict[str, Any]:
        """The fields of ``config`` that differ from :meth:`default_config`, as run (e.g. ``{"dt": 2.5e-5}``);
        {} for the defaults. Every label of a run (``swirl run``'s header, ``swirl show``, ``swirl report``, the
        figures) names these, so no run is read as the default's."""
        default = self.default_config()
        if not hasattr(config, "to_dict") or not hasattr(default, "to_dict"):
            return {}
        base = default.to_dict()
        return {k: v for k, v in config.to_dict().items() if base.get(k) != v}

    def changed_settings_in(self, config: Any, scene: Scene | None) -> dict[str, Any]:
        """:meth:`changed_settings` of a run of ``config`` on ``scene`` (None: not known), for labels: a field whose
        default is a rule over the Scene (MuJoCo's condim None) and whose value as run is what that rule gives on
        ``scene`` ran the default model, so it is no change. Generic: every default is a value, not a rule.
        Label-only (``studies.physics.LABEL_ONLY``): no part of the physics fingerprint."""
        return self.changed_settings(config)

    def describe_contact(self, config: Any) -> str:
        """The contact law in words as ``config`` runs it (the ``contact_model`` column of a results row, the
        header of ``swirl run``): :attr:`contact_model`, with the non-default :attr:`law_fields` named."""
        law = {k: v for k, v in self.changed_settings(config).items() if k in self.law_fields}
        return self.contact_model + (f" ({settings_text(law)})" if law else "")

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

    # ---- what the studies ask (generic defaults) ------------------------------------------------------
    def plain_loop(self, scene: Scene, config: Any, initial: dict, steps: int) -> float | None:
        """Wall seconds of ``steps`` steps of a plain script of the engine's library on the same scene, dt and
        solver settings (no checks, no recording): the benchmarks' cost floor. None: no such reference."""
        return None

    def cost(self, scene: Scene, config: Any, periods: float, settle: float = 0.0) -> float:
        """Estimated seconds of one core to run ``scene`` for ``settle + periods`` drive periods: the measured
        table's model (``studies.engines.cost``) of :meth:`cost_variant`, else :meth:`disk_step_cost` per
        disk-step."""
        from .cost import run_cost

        return run_cost(self, scene, config, periods, settle)

    def batch_cost(self, scenes: Sequence[Scene], config: Any, periods: float, settle: float = 0.0) -> float:
        """Estimated seconds of one core of one task running ``scenes`` together (a batched engine pays its
        per-step overhead once for the batch; ``studies.engines.cost.batch_cost``)."""
        from .cost import batch_cost

        return batch_cost(self, scenes, config, periods, settle)

    def cost_variant(self, config: Any) -> str:
        """The rows of the measured cost table (``studies/results/bench/cost/engine_cost.csv``) that price a run
        with ``config`` (default: the entry's name)."""
        return self.name

    def cost_variants(self) -> dict[str, dict[str, Any]]:
        """Every name :meth:`cost_variant` can give -> the config overrides that run it: the rows ``python -m
        studies.bench.cost_bench`` measures for this entry (default: the entry's name, its default config)."""
        return {self.name: {}}

    def cost_calibration_periods(self, variant: str) -> float:
        """Periods of the cost benchmark's calibration run of ``variant`` (default 3; longer where a short run's
        per-step cost scatters, shorter where a step is dear)."""
        return 3.0

    def disk_step_cost(self, config: Any) -> float:
        """Seconds of one core per disk per step under ``config``: the generic guess for an entry without rows
        in the measured cost table, and the step budget of ``swirl bench scaling`` (default:
        ``cost_per_disk_step``)."""
        return self.cost_per_disk_step

    def impacts(self, config: Any, stiffness: float | None = None) -> dict[str, float]:
        """The two-body impact probe at ``config``: restitution of a head-on disk-disk and disk-wall impact
        (``e_disk``, ``e_wall`` and their relative errors ``e_disk_err``, ``e_wall_err`` against the Scene's
        values) and the spin [rad/s] an oblique wall impact (v_n = 10 cm/s, slip 1 cm/s, mu = 0.5) leaves
        (``spin``). ``stiffness`` [dyn/cm] defaults to the paper's Y. Default: the three impacts run through
        the entry's own :meth:`simulate` in an undriven dish (:func:`generic_impacts`)."""
        return generic_impacts(self, config, stiffness)

    def stress_profile(self) -> StressProfile:
        """The stress test's knowledge of this entry (default: every hook generic)."""
        return StressProfile()

    def bench_family(self) -> Any:
        """The work-precision family of ``swirl bench accuracy`` (default: the default config alone)."""

        return generic_family(self)

    def wall_face(self, scene: Scene, config: Any, phi: float) -> float:
        """Distance [cm] from the dish centre to the wall's inner face at polar angle ``phi`` [rad]."""
        return scene.dish_radius


#: The generic impact probe: closing speed [cm/s], the gap [cm] the disks start at, the run [s] (a contact lasts
#: ~1e-3 s at the paper's Y; the rebounding disks meet nothing else in it), and the dish radius [cm] of the wall
#: impacts (a wall nearly flat on the disk's scale, as the engines' own probes have it).
PROBE_SPEED, PROBE_GAP, PROBE_DURATION, PROBE_DISH_RADIUS = 10.0, 0.01, 0.02, 20.0


def generic_impacts(entry: Any, config: Any, stiffness: float | None = None) -> dict[str, float]:
    """:meth:`Defaults.impacts` of an entry that defines none, measured with the entry's own ``simulate``
    (amplitude 0, velocities of the last frame): two disks head-on at the dish centre (mu = 0), one disk
    radially into the wall of a 20 cm dish at polar angle 0 (mu = 0; :meth:`Defaults.wall_face` sets where),
    and the same with 1 cm/s of tangential slip at mu = 0.5 (its spin [rad/s]). CGS units. One impact at one
    phase of the time step: an engine whose restitution depends on that phase (MuJoCo's) gives its own
    phase-averaged probe."""
    import numpy as np

    base = Scene() if stiffness is None else Scene(stiffness=stiffness)
    v, gap = PROBE_SPEED, PROBE_GAP
    out: dict[str, float] = {}
    for kind, mu, slip in (("disk", 0.0, 0.0), ("wall", 0.0, 0.0), ("oblique", 0.5, 1.0)):
        sc = base.replace(n=2 if kind == "disk" else 1, amplitude=0.0, mu_disk=mu, mu_wall=mu,
                          dish_radius=base.dish_radius if kind == "disk" else PROBE_DISH_RADIUS)
        r = sc.disk_radius
        if kind == "disk":
            state = {"pos": np.array([[-(r + gap), 0.0], [r + gap, 0.0]]),
                     "vel": np.array([[v / 2, 0.0], [-v / 2, 0.0]])}
        else:
            face = entry.wall_face(sc, config, 0.0)
            state = {"pos": np.array([[face - r - gap, 0.0]]), "vel": np.array([[v, slip]])}
        (tr,) = entry.simulate([sc], config, periods=PROBE_DURATION / sc.period, seeds=[0], initial=[state],
                               fields=("vel", "spin"))
        vel = tr.vel[-1]
        if kind == "disk":
            e = float(vel[1, 0] - vel[0, 0]) / v
            out["e_disk"], out["e_disk_err"] = e, abs(e - sc.restitution("disk")) / sc.restitution("disk")
        elif kind == "wall":
            e = -float(vel[0, 0]) / v
            out["e_wall"], out["e_wall_err"] = e, abs(e - sc.restitution("wall")) / sc.restitution("wall")
        else:
            out["spin"] = float(tr.spin[-1, 0])
    return out


#: Units of config fields in labels.
SETTING_UNITS = {"dt": "s", "skin": "cm", "collision_slop": "cm", "wall_thickness": "cm"}


def settings_text(settings: dict[str, Any]) -> str:
    """``{"tangential_stiffness_ratio": 1.0, "dt": 2.5e-5}`` as "tangential_stiffness_ratio = 1, dt = 2.5e-05 s"
    (floats to 4 significant digits; a tuple of values, settings that differ between rows, joined by "/")."""
    def one(v: Any) -> str:
        if isinstance(v, tuple):
            return " / ".join(one(x) for x in v)
        return f"{v:.4g}" if isinstance(v, float) else str(v)

    return ", ".join(f"{k} = {one(v)}" + (f" {SETTING_UNITS[k]}" if k in SETTING_UNITS else "")
                     for k, v in settings.items())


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


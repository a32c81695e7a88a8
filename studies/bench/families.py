"""Per-engine settings families of the benchmarks, as data keyed by engine name (``FAMILIES``). CGS units.

Each engine's :class:`Family` says which settings trade its cost for accuracy (reference: integrator x dt
from t_c/100 up to the stability limit; pymunk: dt, solver iterations, wall segments, spatial index), how
its impact error is measured, which much finer config is its short-horizon reference and which longer
run its converged observable reference. The benchmark code reads these and never branches on a name.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from reference_dem import DemConfig, Scene
from reference_dem.dem.impacts import head_on, oblique_wall
from studies import engines
from swirl_pymunk import PymunkConfig
from swirl_pymunk.config import STRAIGHTFORWARD
from swirl_pymunk.impacts import errors as pymunk_impact_errors

TC = Scene().contact_time("disk")  # stiffest contact of the paper's parameters [s]

#: Short horizon [s]: 1/20 of a drive period. Position differences between two runs grow ~e-fold every
#: ~8-12 ms in the dense packs (measured: 4e-5 r at 0.025 T to 6e-2 r at 0.25 T for N = 37), so after one
#: full period every setting is saturated at ~1 disk radius (chaos, not accuracy); both are recorded.
HORIZON = Scene().period / 20

#: Timing runs of an engine with ``short_runs`` are this many periods long (a pymunk period is ~30 ms of
#: CPU at N = 37, too short to time on a shared machine).
SHORT_RUN_TIMING_PERIODS = 4


def snap(dt: float, horizon: float = HORIZON) -> float:
    """dt rounded so that the horizon (and so the period) is a whole number of steps: the compared
    positions are then at exactly the same time in every run."""
    return horizon / round(horizon / dt)


@dataclass(frozen=True)
class Setting:
    engine: str  # a name in studies.engines.ENGINES
    family: str  # one line in the plots
    label: str  # unique within the engine
    config: Any
    default: bool = False

    def row(self) -> dict:
        d = {"engine": self.engine, "family": self.family, "label": self.label, "is_default": self.default,
             "dt": self.config.dt}
        d.update(family(self.engine).columns(self.config))
        return d


def dem_settings(quick: bool = False) -> list[Setting]:
    """Verlet from t_c/100 to ~0.9 of its stability limit, Gear-5 from t_c/100 to its limit."""
    lim_v = DemConfig(integrator="verlet").stability(Scene())["dt_limit"]
    lim_g = DemConfig(integrator="gear5").stability(Scene())["dt_limit"]
    default = DemConfig()
    verlet = [TC / 100, TC / 50, TC / 35, 5e-5, 7.5e-5, 0.9 * lim_v]
    gear = [TC / 100, TC / 70, 0.99 * lim_g]
    if quick:
        verlet, gear = [5e-5, 0.9 * lim_v], [0.99 * lim_g]
    out = []
    for dt in verlet:
        cfg = default.replace(integrator="verlet", dt=snap(float(dt)))
        out.append(Setting("dem", "verlet", f"verlet dt={dt:.3g}", cfg, cfg == default))
    for dt in gear:
        cfg = default.replace(integrator="gear5", dt=snap(float(dt)))
        out.append(Setting("dem", "gear5", f"gear5 dt={dt:.3g}", cfg, cfg == default))
    return out


def pymunk_settings(quick: bool = False) -> list[Setting]:
    d = PymunkConfig()
    out = []
    # up to the engine's refusal limit (validate(): deep-overlap guard, dt <= ~1.02e-3 s at the paper's scene)
    dts = [1e-3, 7.5e-4, 5e-4, 2.5e-4] if not quick else [d.dt]
    for dt in dts:
        cfg = d.replace(dt=snap(dt))
        out.append(Setting("pymunk", f"dt (it={d.iterations})", f"dt={dt:g}", cfg, cfg == d))
    if not quick:
        for it in (5, 20, 40):
            out.append(Setting("pymunk", f"iterations (dt={d.dt:g})", f"iterations={it}", d.replace(iterations=it)))
        for m in (48, 192):
            out.append(Setting("pymunk", "wall segments", f"segments={m}", d.replace(wall_segments=m)))
        out.append(Setting("pymunk", "spatial index", "index=hash", d.replace(spatial_index="hash")))
        out.append(Setting("pymunk", "dt (it=20)", "dt=0.0005 it=20", d.replace(dt=5e-4, iterations=20)))
    out.append(Setting("pymunk", "straightforward", "straightforward", STRAIGHTFORWARD))
    return out


def dem_impact_errors(cfg: DemConfig, phases=(0.05, 0.2, 0.37, 0.5, 0.71, 0.95)) -> dict:
    """Max over contact-onset phases of the relative errors against the closed forms."""
    sc = Scene()
    out = {}
    for kind in ("disk", "wall"):
        res = [head_on(kind, cfg.integrator, sc.contact_time(kind) / cfg.dt, phase=p) for p in phases]
        out[f"e_{kind}"] = max(r["e_rel_err"] for r in res)
        out[f"tc_{kind}"] = max(r["tc_rel_err"] for r in res)
    # Oblique wall impact in the rolling regime (slip/v_n = 0.5): the disk leaves rolling, with
    # v_t1 = v_t0 / (1 + k) and spin v_t1 / r (reference_dem.dem.impacts.oblique_wall; clipped normal force).
    wall_sc = Scene(n=1, amplitude=0.0, dish_radius=1e4, mu_disk=0.0, mu_wall=0.5)
    tc_w = wall_sc.contact_time("wall")
    vn, slip = 10.0, 5.0
    r = oblique_wall(cfg.integrator, vn, slip, tc_over_dt=tc_w / cfg.dt, scene=wall_sc)
    k = wall_sc.inertia_factor
    vt1 = -slip / (1.0 + k)  # along t = (0, -1): v_t0 = -slip
    spin_exact = vt1 / wall_sc.disk_radius
    out["spin_wall"] = abs(r["dspin"] - spin_exact) / abs(spin_exact)
    return out


def _dem_obs_subset(settings: list[Setting]) -> set[str]:
    # the observable level for a subset: reference-engine runs are the expensive ones
    return {s.label for s in settings if s.default or s.config.dt >= 7.4e-5
            or (s.config.integrator == "gear5" and s.config.dt > 1.7e-5)}  # fmt: skip


@dataclass(frozen=True)
class Family:
    """One engine's benchmark settings (see the module docstring)."""

    settings: Callable[[bool], list[Setting]]
    #: engine-specific columns of a setting's row
    columns: Callable[[Any], dict]
    #: relative impact errors of a config (keys among bench IMPACT_KEYS)
    impact_errors: Callable[[Any], dict]
    #: the "much smaller dt" of the short-horizon reference
    reference_config: Callable[[], Any]
    #: converged observable reference (quick, full) and its description for the notes
    obs_reference: Callable[[bool], Any]
    describe_reference: Callable[[Any], str]
    #: short runs: time SHORT_RUN_TIMING_PERIODS periods, a warm-up, 2 r + 1 repeats
    short_runs: bool = False
    #: labels run at the observable level in the full benchmark (None: all)
    obs_subset: Callable[[list[Setting]], set[str] | None] = lambda settings: None
    #: extra seeds at the observable level for the default and the ``extra_seed_labels`` settings
    extra_seeds: int = 0
    extra_seed_labels: tuple[str, ...] = ()
    #: plots: one-knob families anchored at the default point
    anchor_at_default: bool = False
    #: the config the default's cost is compared with per simulated second (bench_accuracy_cost.csv)
    cost_baseline: Any = None
    #: how a cost-family label adds to a run's cost estimate (e.g. Gear-5's extra force evaluations)
    cost_factor: Callable[[str], float] = field(default=lambda label: 1.0)


FAMILIES: dict[str, Family] = {
    "dem": Family(
        settings=dem_settings,
        columns=lambda c: {"integrator": c.integrator, "tc_over_dt": TC / c.dt},
        impact_errors=dem_impact_errors,
        reference_config=lambda: DemConfig(integrator="gear5", dt=snap(TC / 200)),
        obs_reference=lambda quick: DemConfig(dt=TC / 35) if quick else DemConfig(dt=TC / 50),
        describe_reference=lambda c: f"verlet dt = {c.dt:.3g} s",
        obs_subset=_dem_obs_subset,
        cost_factor=lambda label: 1.4 if "gear" in label else 1.0,
    ),
    "pymunk": Family(
        settings=pymunk_settings,
        columns=lambda c: {"iterations": c.iterations, "wall_segments": c.wall_segments,
                           "spatial_index": c.spatial_index},
        impact_errors=pymunk_impact_errors,
        reference_config=lambda: PymunkConfig(dt=snap(3.125e-5), iterations=40),
        obs_reference=lambda quick: PymunkConfig(dt=5e-4) if quick else PymunkConfig(dt=1.25e-4, iterations=20),
        describe_reference=lambda c: f"dt = {c.dt:g} s, {c.iterations} iterations",
        short_runs=True,
        extra_seeds=2,
        extra_seed_labels=("straightforward",),
        anchor_at_default=True,
        cost_baseline=STRAIGHTFORWARD,
    ),
}

#: The issue's cross-engine target: (candidate, reference) engine whose default f must agree.
CROSS_CHECK = ("pymunk", "dem")


def _generic(name: str) -> Family:
    """The family of an engine not in FAMILIES: its default config alone, errors from its impact probe,
    references at dt / 8 (short horizon) and at the default (observables)."""
    e = engines.get(name)
    d = e.default_config()

    def probe_errors(c: Any) -> dict:
        imp = e.impacts(c)
        return {"e_disk": imp["e_disk_err"], "e_wall": imp["e_wall_err"]}

    return Family(settings=lambda quick: [Setting(name, "default", "default", d, True)], columns=lambda c: {},
                  impact_errors=probe_errors, reference_config=lambda: d.replace(dt=snap(d.dt / 8)),
                  obs_reference=lambda quick: d, describe_reference=lambda c: f"dt = {c.dt:g} s")  # fmt: skip


def family(name: str) -> Family:
    """The benchmark family of engine ``name`` (FAMILIES, or a generic one from the registry)."""
    return FAMILIES[name] if name in FAMILIES else _generic(name)

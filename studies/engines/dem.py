"""The soft-disk engine (``reference_dem.dem``: numpy, or its numba kernel) and its two registry entries:
``dem`` (the paper's viscous tangential law) and ``dem-spring`` (Cundall-Strack tangential spring). CGS units.

Everything the studies know about these entries lives here: legend style, the stress test's dt families,
ladders, theory limits and spin reference, the work-precision family and its Pareto default, the benchmarks
of the engine itself (``dem_backend``: the compiled backend against numpy).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from reference_dem import Scene
from studies.bench.families import TC, Family, Setting, snap

from .base import Engine, StressProfile
from .defaults import settings_text

#: The paper's normal stiffness Y [dyn/cm]: the stress test scales it.
PAPER_Y = Scene().stiffness


class SoftDiskEngine(Engine):
    """What both soft-disk entries share: the engine, its batching, its guard and its impact probe."""

    code = "reference_dem"
    batched = True
    streams = True
    #: Measured on the numpy path: the batched N = 1..42 ensemble costs 3.8-5.8 us per system-step at ~21
    #: disks a system (studies/results/bench/dem/bench_dem.md), ~2.5e-7 s per disk-step; lone systems pay more.
    cost_per_disk_step = 4e-7
    #: The same on the numba backend: 0.74 us per system-step of the ensemble
    #: (studies/results/bench/dem/bench_backend.md), ~3.5e-8 s per disk-step; a study task also pays its
    #: observables (~2x here).
    cost_per_disk_step_compiled = 7e-8

    rolling_model = "sds, Luding's spring-dashpot-slider"

    def floor_settings(self, mu_floor, mu_roll=0.0):
        """DemConfig's floor (docs/engines.md "On a floor"): rolling resistance is Luding's sds model."""
        return {"floor": True, "mu_floor": float(mu_floor), "floor_rolling": "sds" if mu_roll else "none",
                "mu_roll": float(mu_roll)}

    # ---- label-only (studies.physics.LABEL_ONLY: not in the physics fingerprint) -----------------------------
    def floor_words(self, config):
        """The floor contact as ``config`` runs it, "" off the floor: the floor's spring-dashpot, its Coulomb cap
        on the entry's own tangential law, and its rolling resistance (Luding's sds with its parameters) or none
        (docs/engines.md "On a floor")."""
        if not config.floor:
            return ""
        law = "Cundall-Strack spring" if config.tangential == "spring" else "viscous"
        friction = (f"μ_floor = {config.mu_floor:g} (Coulomb cap on the {law} tangential law)" if config.mu_floor
                    else "frictionless (μ_floor = 0)")
        roll = ("no rolling resistance" if config.floor_rolling == "none" else
                f"μ_roll = {config.mu_roll:g} ({self.rolling_model}: k_r = {config.roll_stiffness_ratio:.4g} k_f, "
                f"c_r = {config.roll_damping_ratio:.4g} m γ_f)")
        return (f"floor: {friction}, k_f = {config.floor_stiffness:g} dyn/cm, damping ratio "
                f"{config.floor_damping_ratio:g}, {roll}")

    def describe_floor_contact(self, config):
        """The ``contact_model`` words of a run on the floor: the entry's words of its sphere contacts (the floor's
        fields at their defaults) and the floor's (:meth:`floor_words`); "" off the floor."""
        from reference_dem.dem.config import FLOOR_FIELDS

        if not config.floor:
            return ""
        planar = self.default_config()
        spheres = self.describe_contact(config.replace(**{k: getattr(planar, k) for k in FLOOR_FIELDS}))
        return f"{spheres}; {self.floor_words(config)}"

    def scene_fields_unused(self, config):
        # The Cundall-Strack law's dashpot is tangential_damping_ratio x gamma_n; the Scene's gamma_t is the
        # viscous law's alone.
        return ("gamma_t",) if getattr(config, "tangential", "viscous") == "spring" else ()

    #: The floor (DemConfig.floor) per disk-step, in units of the planar cost on the same backend: the generic
    #: guess for a floor run without rows in engine_cost.csv (the numpy floor; the compiled floor has its own
    #: rows, :meth:`cost_variants`). numpy: measured at N = 37, mu_floor = 0.5 (docs/engines.md "On a floor"),
    #: 1.96x (viscous) - 2.49x (spring); compiled: studies/results/bench/floor/bench_floor_cost.md; the larger.
    floor_cost_factor = {"numpy": 2.5, "numba": 3.0}

    def disk_step_cost(self, config):
        from reference_dem.dem.compiled import resolve

        backend = resolve(config)
        cost = self.cost_per_disk_step_compiled if backend == "numba" else self.cost_per_disk_step
        return cost * (self.floor_cost_factor[backend] if getattr(config, "floor", False) else 1.0)

    def cost_variant(self, config):
        """The contact law that runs, on the floor or not (with its rolling resistance), and the backend that
        integrates it (``dem-numba``, ``dem-spring-floor-sds-numba``, ...): the compiled backend is ~10x cheaper
        a step, the spring law ~1.3x the viscous one, the floor 1.5-3x the plane (compiled)."""
        from reference_dem.dem.compiled import resolve

        floor = ""
        if getattr(config, "floor", False):
            floor = "-floor-sds" if config.floor_rolling == "sds" else "-floor"
        return f"{self.model_name(config)}{floor}-{resolve(config)}"

    def cost_variants(self):
        """Both backends in the plane; the compiled floor at mu_floor = 0.5 (the floor study's roughest floor),
        with and without the sds rolling resistance (mu_roll = 0.01). The numpy floor has no rows (the generic
        guess, :attr:`floor_cost_factor`)."""
        out = {f"{self.name}-{backend}": {"backend": backend} for backend in ("numpy", "numba")}
        for suffix, roll in (("floor", 0.0), ("floor-sds", 0.01)):
            out[f"{self.name}-{suffix}-numba"] = {"backend": "numba", **self.floor_settings(0.5, roll)}
        return out

    def cost_calibration_periods(self, variant):
        # The compiled soft disks' 12 periods are 0.3 s (3 periods left their per-step costs 30-60 % apart
        # between runs); the numpy path is dear, 0.75 periods are 1-6 CPU s at N = 42.
        return 12.0 if variant.endswith("-numba") else 0.75

    def first_use_note(self, config):
        from reference_dem.dem.compiled import compile_note

        return compile_note(config)

    @property
    def config_class(self) -> type:  # type: ignore[override]
        from reference_dem.dem import DemConfig

        return DemConfig

    def _run(self, scenes, config, *, seeds, states, periods, settle, sample_every, fields, progress,
             keep_frames=None):
        from reference_dem.dem import simulate

        # One batch (the engine raises one SimulationError for it; simulate() then reruns each system alone).
        return list(simulate(scenes, config, seed=seeds, initial=states, periods=periods, settle=settle,
                             sample_every=sample_every, fields=fields, progress=progress, keep_frames=keep_frames))

    def model_name(self, config):
        """The soft-disk model ``config`` runs: this entry while its tangential law is the entry's own, else
        the entry named after that law (``dem``: the paper's viscous law; ``dem-<law>`` another), so a run
        labels itself with the law that ran."""
        from reference_dem.dem.engine import model_name

        return self.name if config.tangential == self.default_config().tangential else model_name(config)

    #: The normal law's clipping and the spring law's parameters (the viscous law's are Scene fields), and the
    #: floor's (reference_dem.dem.config.FLOOR_FIELDS: a run on the floor says so in its contact_model).
    law_fields = ("clip_attraction", "tangential_stiffness_ratio", "tangential_damping_ratio", "tangential_coulomb",
                  "floor", "mu_floor", "floor_stiffness", "floor_damping_ratio", "floor_rolling", "mu_roll",
                  "roll_stiffness_ratio", "roll_damping_ratio")

    def guard_limit(self, scene, config):
        return float(config.stability(scene)["dt_limit"])

    def impacts(self, config, stiffness=None):
        from reference_dem.dem.impacts import probe

        return probe(config, stiffness)


# ---- the stress test's knowledge of the viscous-law entry ---------------------------------------------------
def _ladder(settings: dict, label: str, overrides: dict) -> list[float]:
    # Steps of sqrt 2 around the viscous tangential limit of one contact at the paper's parameters.
    base = DEM.make_config(force=False, **overrides).stability(Scene(n=2))["tangential"]["dt_limit"]
    lo, hi = settings["ladder"][label]
    return [float(f"{base * 2 ** (k / 2):.4g}") for k in range(lo, hi + 1)]


def theory_limits(integrator: str, factor: float) -> dict[str, float]:
    """Theoretical dt limits [s] of one DEM contact at stiffness PAPER_Y * factor (paper's other values)."""
    from reference_dem.dem.stability import dt_limit

    sc = Scene(n=2, stiffness=PAPER_Y * factor)
    rep = DEM.make_config(force=False, integrator=integrator).stability(sc)
    w0 = rep["contacts"]["disk"]["omega0"]
    return {
        "spring_2_over_w0": 2.0 / w0,
        "spring_undamped": dt_limit(integrator, w0, 0.0),
        "normal_damped_disk": rep["contacts"]["disk"]["dt_limit"],
        "normal_damped_wall": rep["contacts"]["wall"]["dt_limit"],
        "tangential_viscous": rep["tangential"]["dt_limit"],
        "guard": rep["dt_limit"],
        "contact_time": rep["contact_time"],
    }


def _overlay_theory(ax, integ: str, g) -> None:  # noqa: ANN001
    fs = np.geomspace(g.stiffness_factor.min(), g.stiffness_factor.max(), 30)
    lim = [theory_limits(integ, f) for f in fs]
    ax.plot([x["normal_damped_disk"] for x in lim], fs, "b--", label="normal (spring-dashpot) limit")
    ax.plot([x["spring_2_over_w0"] for x in lim], fs, "b:", label="2/omega0")
    if integ != "verlet":
        ax.plot([x["spring_undamped"] for x in lim], fs, "c-.", label=f"undamped spring limit ({integ})")
    ax.axvline(lim[0]["tangential_viscous"], color="m", ls="--", label="viscous tangential limit")


# ---- the work-precision family of the viscous-law entry -----------------------------------------------------
def bench_settings(quick: bool = False) -> list:
    """Verlet from t_c/100 to ~0.9 of its stability limit, Gear-5 from t_c/100 to its limit."""
    from reference_dem import DemConfig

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
        out.append(Setting(DEM.name, "verlet", f"verlet dt={dt:.3g}", cfg, cfg == default))
    for dt in gear:
        cfg = default.replace(integrator="gear5", dt=snap(float(dt)))
        out.append(Setting(DEM.name, "gear5", f"gear5 dt={dt:.3g}", cfg, cfg == default))
    return out


def impact_errors(cfg: Any, phases=(0.05, 0.2, 0.37, 0.5, 0.71, 0.95)) -> dict:
    """Max over contact-onset phases of the relative errors against the closed forms."""
    from reference_dem.dem.impacts import head_on, oblique_wall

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


def _obs_subset(settings: list) -> set[str]:
    # the observable level for a subset: reference-engine runs are the expensive ones
    return {s.label for s in settings if s.default or s.config.dt >= 7.4e-5
            or (s.config.integrator == "gear5" and s.config.dt > 1.7e-5)}  # fmt: skip


class DemEngine(SoftDiskEngine):
    """The soft-disk engine with the paper's viscous tangential law: the reference of every study."""

    name = "dem"
    label = "soft disks (paper's viscous law)"
    contact_model = "soft spring-dashpot, viscous tangential (paper)"
    in_default_studies = True
    style = {"color": "#1f4e9c", "marker": "o"}
    benches = ("studies.bench.dem_bench", "studies.bench.dem_backend", "studies.bench.kernel_bench")

    def stress_profile(self) -> StressProfile:
        return StressProfile(
            families=(("verlet", {"integrator": "verlet"}), ("gear5", {"integrator": "gear5"})),
            ladder=_ladder,
            # The converged oblique-impact spin: Gear-5 at t_c/dt = 400.
            spin_reference=lambda settings, sc: {"integrator": "gear5", "dt": sc.contact_time("wall") / 400},
            theory=theory_limits,
            overlay=_overlay_theory,
            presets={"default": {"long_dem": 30.0}, "tiny": {"long_dem": 3.0}},
        )

    def bench_family(self):
        from reference_dem import DemConfig

        return Family(
            settings=bench_settings,
            columns=lambda c: {"integrator": c.integrator, "tc_over_dt": TC / c.dt},
            impact_errors=impact_errors,
            reference_config=lambda: DemConfig(integrator="gear5", dt=snap(TC / 200)),
            obs_reference=lambda quick: DemConfig(dt=TC / 35) if quick else DemConfig(dt=TC / 50),
            describe_reference=lambda c: f"verlet dt = {c.dt:.3g} s",
            obs_subset=_obs_subset,
            cost_factor=lambda label: 1.4 if "gear" in label else 1.0,
        )


class DemSpringEngine(SoftDiskEngine):
    """The soft-disk engine with the Cundall-Strack tangential spring (``DemConfig.tangential="spring"``,
    ``reference_dem.dem.laws.CundallStrack``): the same engine and normal law, a different tangential law."""

    name = "dem-spring"
    bytes_per_disk = 1.5e3  # measured 1.75 kB at N = 1e5 (the dem law: 1.06 kB at N = 2e5, the default)
    label = "soft disks, Cundall-Strack spring"
    contact_model = "soft spring-dashpot, Cundall-Strack tangential spring with history (default k_t = 2/7 Y)"
    config_defaults = {"tangential": "spring"}
    #: It joins the dense study by default and is the entry whose spring the stiffness study varies.
    #: reversal: one of the main study's three contact models (``make study``, ``make study-full``).
    studies = frozenset({"dense", "reversal", "stiffness"})
    style = {"color": "#1e8449", "marker": "^"}

    def describe_contact(self, config):
        """The spring law as run: k_t named as set (the default's words, "default k_t = 2/7 Y", only at 2/7), and
        the other non-default law fields."""
        ratio = config.tangential_stiffness_ratio
        if ratio == self.default_config().tangential_stiffness_ratio:
            return super().describe_contact(config)
        other = {k: v for k, v in self.changed_settings(config).items()
                 if k in self.law_fields and k != "tangential_stiffness_ratio"}
        return (f"soft spring-dashpot, Cundall-Strack tangential spring with history (k_t = {ratio:.4g} Y, not the "
                f"default 2/7 Y{', ' + settings_text(other) if other else ''})")
    #: Measured: the spring law costs 1.3x the viscous law per system-step in the batched N = 1..42 ensemble
    #: (142 vs 109 us per batch step, same run; H1's report for issue 12).
    cost_per_disk_step = 5.2e-7


DEM = DemEngine()
DEM_SPRING = DemSpringEngine()

"""Work-precision of both engines: wall time against three kinds of error. CGS units.

For every setting that trades cost for accuracy (reference: integrator x dt from t_c/100 up to the
stability limit; pymunk: dt, solver iterations, wall segments, spatial index) this module measures

* cost: seconds per simulated second of one system alone, N = 10 and N = 37, timed on one drive period
  from a settled start; median of ``repeats`` runs made in this process, one after the other. The cost
  axis is the process CPU time (single-threaded runs: the wall time on an idle core); the wall time is
  recorded next to it (``wall_n*``), since on the shared machine it mostly measures the other users;
* impact error: restitution (disk-disk, disk-wall), contact time (reference only) and outgoing spin of
  an oblique wall impact, relative to the closed forms;
* short-horizon error: RMS position difference [disk radii] after 1/20 of a drive period (HORIZON) from
  identical settled starts at N = 10 and 37, against the same engine at a much smaller dt; also after one
  full period (``period_rms_*``), where chaos has already saturated the difference at ~1 radius;
* observable error: f and Omega_L at N = 10, 20, 32, 37 (seed-averaged) against a converged longer run of
  the same engine, with the combined statistical error sigma so that noise is not read as error.

``swirl bench accuracy`` (studies/bench/accuracy.py) runs it and writes
studies/results/bench/accuracy/bench_accuracy*. The
settings families per engine are data in studies/bench/families.py; every run goes through studies.engines.
"""

from __future__ import annotations

import functools
import math
import statistics
import time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from reference_dem import Scene
from studies import engines
from studies.engines.defaults import Defaults

from .families import (  # noqa: F401 - re-exported: the benchmark's vocabulary
    HORIZON,
    SHORT_RUN_TIMING_PERIODS,
    TC,
    Family,
    Setting,
    probe_errors,
    snap,
)
from .impact_phases import phase_averaged_impacts

#: The impact errors a family may give (relative to the closed forms), in the tables' order.
IMPACT_KEYS = ("e_disk", "e_wall", "tc_disk", "tc_wall", "spin_wall", "wall_kick")


def family(name: str) -> Family:
    """The benchmark family of engine ``name`` (its entry's ``bench_family()``)."""
    return engines.get(name).bench_family()


def unique(settings: list[Setting]) -> list[Setting]:
    """``settings`` without repeats of the same (engine, config), first kept."""
    seen, out = set(), []
    for s in settings:
        if (s.engine, s.config) not in seen:
            seen.add((s.engine, s.config))
            out.append(s)
    return out


def averages_phases(engine: str) -> bool:
    """True where the impact errors of ``engine``'s settings are the generic one-phase probe's (its family's
    errors are the generic family's :func:`~studies.bench.families.probe_errors` and its entry has no ``impacts``
    of its own: ``defaults.generic_impacts``): :func:`impact_errors` then averages that probe over the impact's
    phase within a step (``studies.bench.impact_phases``), as MuJoCo's own probe is: one phase reads one step
    phase's error, not the setting's."""
    errors, entry = family(engine).impact_errors, engines.get(engine)
    return (isinstance(errors, functools.partial) and errors.func is probe_errors
            and type(entry).impacts is Defaults.impacts)


def impact_errors(s: Setting, phases: int | None = None) -> dict:
    """The impact errors of setting ``s`` (keys among :data:`IMPACT_KEYS`): its family's, or the generic probe's
    averaged over ``phases`` impact phases (default ``impact_phases.PHASES``; :func:`averages_phases`)."""
    if not averages_phases(s.engine):
        return family(s.engine).impact_errors(s.config)
    imp = phase_averaged_impacts(engines.get(s.engine), s.config, phases=phases)
    return {"e_disk": imp["e_disk_err"], "e_wall": imp["e_wall_err"]}


# ---- short horizon and timing -------------------------------------------------------------------------
def settled_start(engine: str, n: int, seed: int = 0, settle: float = 3.0) -> dict:
    """Lab-frame state at an integer number of periods (the dish phase of t = 0) after ``settle`` periods."""
    sc = Scene(n=n)
    e = engines.get(engine)
    tr = e.simulate_one(sc, e.default_config(), periods=1.0, settle=max(settle - 1.0, 0.0), seed=seed)
    assert abs(tr.t[-1] / sc.period - round(tr.t[-1] / sc.period)) < 1e-9
    return {"pos": tr.pos[-1].copy(), "vel": tr.vel[-1].copy(), "angle": tr.angle[-1].copy(),
            "spin": tr.spin[-1].copy()}


def one_period(engine: str, n: int, cfg, start: dict, periods: float = 1.0,
               horizon: float = HORIZON) -> tuple[np.ndarray, float, float, np.ndarray]:
    """Final positions [cm] after ``periods`` from ``start``, the wall time [s] and the process CPU time [s]
    of the run (single-threaded: on a shared machine the CPU time is the wall time the run would take on an
    idle core), and the positions at t = ``horizon`` (a frame every horizon)."""
    sc = Scene(n=n)
    every = max(1, round(min(horizon, periods * sc.period) / cfg.dt))
    # Engines with short runs (pymunk: a period takes only ~30 ms, too short to time on a shared machine)
    # run SHORT_RUN_TIMING_PERIODS periods (cost per simulated second is unchanged); read the one-period frame.
    run = periods * (SHORT_RUN_TIMING_PERIODS if family(engine).short_runs and periods >= 1 else 1)
    sim = engines.get(engine).simulate_one
    c0, t0 = time.process_time(), time.perf_counter()
    tr = sim(sc, cfg, periods=run, settle=0.0, seed=0, initial=start, fields=(), sample_every=every)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    k_end = int(np.argmin(np.abs(tr.t - periods * sc.period)))
    return tr.pos[k_end].copy(), wall / (run / periods), cpu / (run / periods), tr.pos[min(1, len(tr.pos) - 1)].copy()


def reference_config(engine: str):
    """The 'much smaller dt' of the short-horizon reference: t_c/200 Gear-5; pymunk dt = 3.125e-5, 40 it."""
    return family(engine).reference_config()


@dataclass
class ShortHorizon:
    engine: str
    ns: tuple[int, ...] = (10, 37)
    periods: float = 1.0
    starts: dict = field(default_factory=dict)
    refs: dict = field(default_factory=dict)

    def prepare(self, settle: float = 3.0) -> None:
        for n in self.ns:
            self.starts[n] = settled_start(self.engine, n, settle=settle)
            self.refs[n] = one_period(self.engine, n, reference_config(self.engine), self.starts[n],
                                      self.periods)

    def measure(self, s: Setting, repeats: int) -> dict:
        out = {}
        r = Scene().disk_radius
        sim_s = self.periods * Scene().period
        short = family(self.engine).short_runs
        reps = 2 * repeats + 1 if short else repeats  # short runs (pymunk): more repeats
        for n in self.ns:
            walls, cpus = [], []
            if short:
                one_period(self.engine, n, s.config, self.starts[n], 0.25)  # warm-up, not timed
            for _ in range(reps):
                pos, wall, cpu, pos_h = one_period(self.engine, n, s.config, self.starts[n], self.periods)
                walls.append(wall)
                cpus.append(cpu)
            d = pos_h - self.refs[n][3]
            out[f"short_rms_n{n}"] = float(np.sqrt((d * d).sum(1).mean()) / r)
            d = pos - self.refs[n][0]
            out[f"period_rms_n{n}"] = float(np.sqrt((d * d).sum(1).mean()) / r)
            out[f"cost_n{n}"] = statistics.median(cpus) / sim_s
            out[f"cost_n{n}_min"] = min(cpus) / sim_s
            out[f"cost_n{n}_max"] = max(cpus) / sim_s
            out[f"wall_n{n}"] = statistics.median(walls) / sim_s
            out[f"wall_n{n}_min"] = min(walls) / sim_s
            out[f"wall_n{n}_max"] = max(walls) / sim_s
        return out


# ---- observables --------------------------------------------------------------------------------------
def combine_seeds(raw: pd.DataFrame) -> pd.DataFrame:
    """Per (engine, label, n): seed mean; error = max(block errors combined, seed scatter / sqrt k)."""
    rows = []
    for (engine, label, n), g in raw.groupby(["engine", "label", "n"], sort=False):
        good = g[g.status == "ok"]
        k = len(good)
        row = {"engine": engine, "label": label, "n": n, "seeds": k, "failed": len(g) - k}
        for q in ("f", "omega_l"):
            if k == 0:
                row[q], row[q + "_err"] = math.nan, math.nan
                continue
            block = math.sqrt((good[q + "_err"] ** 2).sum()) / k
            scatter = good[q].std(ddof=1) / math.sqrt(k) if k > 1 else 0.0
            row[q], row[q + "_err"] = good[q].mean(), max(block, scatter)
        rows.append(row)
    return pd.DataFrame(rows)


def observable_errors(comb: pd.DataFrame, ref_label: str) -> pd.DataFrame:
    """|Delta| against the reference row per engine and n, sigma combined, and e_eff = max(|Delta|, 2 sigma)."""
    out = []
    for engine, g in comb.groupby("engine", sort=False):
        ref = g[g.label == ref_label].set_index("n")
        for r in g[g.label != ref_label].itertuples():
            if r.n not in ref.index:
                continue
            row = {"engine": engine, "label": r.label, "n": r.n}
            for q in ("f", "omega_l"):
                d = getattr(r, q) - ref.loc[r.n, q]
                sig = math.hypot(getattr(r, q + "_err"), ref.loc[r.n, q + "_err"])
                row.update({f"{q}": getattr(r, q), f"{q}_err": getattr(r, q + "_err"),
                            f"{q}_ref": ref.loc[r.n, q], f"{q}_ref_err": ref.loc[r.n, q + "_err"],
                            f"d_{q}": abs(d), f"sigma_{q}": sig, f"within_{q}": bool(abs(d) <= 2 * sig),
                            f"eff_{q}": max(abs(d), 2 * sig) if math.isfinite(d) else math.inf})
            out.append(row)
    return pd.DataFrame(out)


# ---- Pareto -------------------------------------------------------------------------------------------
def pareto_mask(cost: np.ndarray, err: np.ndarray) -> np.ndarray:
    """True for the non-dominated points (no other point is at most as costly and at most as wrong, and
    strictly better in one). Non-finite errors are never on the front."""
    cost, err = np.asarray(cost, float), np.asarray(err, float)
    ok = np.isfinite(cost) & np.isfinite(err)
    mask = np.zeros(len(cost), bool)
    for i in np.flatnonzero(ok):
        dom = ok & (cost <= cost[i]) & (err <= err[i]) & ((cost < cost[i]) | (err < err[i]))
        mask[i] = not dom.any()
    return mask


def pareto_distance(cost: np.ndarray, err: np.ndarray, i: int) -> float:
    """How far point ``i`` is from the front as a cost factor: the smallest c >= 1 such that the point with
    its cost divided by c is not dominated (1 = on the front). Equals cost_i / (cost of the cheapest
    front point at most as wrong as i)."""
    cost, err = np.asarray(cost, float), np.asarray(err, float)
    if not (math.isfinite(cost[i]) and math.isfinite(err[i])):
        return math.inf
    better = np.isfinite(err) & (err <= err[i])
    return float(cost[i] / cost[better].min())


#: N values whose observable errors the accuracy figure and notes show.
PLOT_OBS_NS = (10, 32, 37)


def obs_pass_table(obs_err: pd.DataFrame) -> pd.DataFrame:
    """Per setting: how many of the (N, f / Omega_L) comparisons with the converged run are outside 2 sigma,
    and the largest |d| / sigma. With ~8 comparisons a setting, one outside 2 sigma happens by chance
    about a third of the time; two or more, or |d| / sigma > 3, is a resolved bias."""
    rows = []
    for (engine, label), g in obs_err.groupby(["engine", "label"], sort=False):
        z = np.r_[(g.d_f / g.sigma_f).to_numpy(), (g.d_omega_l / g.sigma_omega_l).to_numpy()]
        out = [f"{q} N={n}" for q in ("f", "omega_l") for n, dd, ss in zip(g.n, g[f"d_{q}"], g[f"sigma_{q}"],
                                                                        strict=True) if dd > 2 * ss]
        rows.append({"engine": engine, "label": label, "comparisons": len(z), "outside_2sigma": len(out),
                     "max_z": float(np.nanmax(z)), "which": ", ".join(out)})
    return pd.DataFrame(rows)

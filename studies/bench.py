"""``swirl bench accuracy`` and ``swirl bench scaling``: run time against error, cost against size (issue 6).

    swirl bench accuracy [--quick] [--jobs 2] [--repeats 3] [--out studies/results]
    swirl bench scaling  [--quick] [--repeats 3] [--out studies/results]
    swirl bench profile  [--out studies/results]

accuracy writes bench_accuracy.csv (tidy: one row per setting x error quantity, with the cost),
bench_accuracy_settings.csv (one row per setting: cost and every error), bench_accuracy_obs_runs.csv (f and
Omega_L of every run), bench_accuracy_obs.csv (seed means against the converged runs),
bench_accuracy_cost.csv (pymunk default vs straightforward per simulated second, N = 10..42),
bench_accuracy_<engine>.png (log-log error vs wall time, one line per family, Pareto front circled) and
bench_accuracy.md (the verdicts). scaling writes bench_scaling*.csv, bench_scaling.png and bench_scaling.md.
Timings are medians of repeats made one after the other in the same process; the observable runs go to a
process pool (their wall time is not used as the cost). CGS units; errors are relative unless stated.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import math
import os
import pstats
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from .markdown import md_table

RESULTS = Path(__file__).resolve().parent / "results"

IMPACT_KEYS = ("e_disk", "e_wall", "tc_disk", "tc_wall", "spin_wall", "wall_kick")
OBS_NS = (10, 20, 32, 37)
PLOT_OBS_NS = (10, 32, 37)


def _md_table(df: pd.DataFrame) -> str:
    return md_table(df, digits=3)


def _machine_note() -> str:
    try:
        load = os.getloadavg()
        return f"{os.cpu_count()} cores, load average {load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f} (1/5/15 min)"
    except OSError:  # pragma: no cover
        return f"{os.cpu_count()} cores"


def _command(argv_tail: str) -> str:
    return "swirl bench " + argv_tail


NOTES_MARK = "<!-- notes: text below this line is kept when the benchmark rewrites the file -->"


def _write_keeping_notes(path: Path, text: str) -> None:
    """Write ``text``, keeping a hand-written tail after NOTES_MARK from the previous version."""
    tail = ""
    if path.exists():
        old = path.read_text()
        if NOTES_MARK in old:
            tail = old.split(NOTES_MARK, 1)[1]
    path.write_text(text.rstrip("\n") + "\n\n" + NOTES_MARK + tail.rstrip("\n") + "\n")


# ================================================================== accuracy ==============================
def obs_plan(quick: bool):
    """(settings labels to run, seeds, settle, periods) for the observable level, and the references."""
    from reference_dem import DemConfig

    from .workprecision import TC

    if quick:
        return {"seeds": 1, "settle": 0.5, "periods": 1.0, "ref_seeds": 1, "ref_periods": 1.5, "ns": (10,),
                "dem_ref": DemConfig(dt=TC / 35), "pm_ref": None}
    from swirl_pymunk import PymunkConfig

    return {"seeds": 4, "settle": 5.0, "periods": 25.0, "ref_seeds": 6, "ref_periods": 40.0, "ns": OBS_NS,
            "dem_ref": DemConfig(dt=TC / 50), "pm_ref": PymunkConfig(dt=1.25e-4, iterations=20)}


def _obs_worker(task: dict, report) -> list[dict]:
    from .workprecision import observable_job

    rows = observable_job((task["engine"], task["label"], task["config"], tuple(task["ns"]), tuple(task["seeds"]),
                           task["settle"], task["periods"]))
    report(1.0)
    return rows


def run_observables(settings, plan: dict, jobs: int, dem_obs_labels: set[str] | None) -> pd.DataFrame:
    from swirl_pymunk import PymunkConfig

    from .executor import run_tasks

    ref_seeds = list(range(plan["ref_seeds"]))
    tasks, weights = [], []
    for s in settings:
        if s.engine == "dem" and dem_obs_labels is not None and s.label not in dem_obs_labels:
            continue
        extra = 0 if s.engine == "dem" or not (s.default or s.label == "straightforward") else 2
        sd = list(range(plan["seeds"] + extra))
        per_step = (40e-6 if s.engine == "dem" else 60e-6) * (1.4 if "gear" in s.label else 1.0)
        cost = per_step / s.config.dt * len(sd)
        if s.engine == "dem":
            tasks.append({"engine": "dem", "label": s.label, "config": s.config.to_dict(), "ns": list(plan["ns"]),
                          "seeds": sd, "settle": plan["settle"], "periods": plan["periods"]})
            weights.append(cost * len(plan["ns"]) / 3)
        else:
            for n in plan["ns"]:
                tasks.append({"engine": "pymunk", "label": s.label, "config": s.config.to_dict(), "ns": [n],
                              "seeds": sd, "settle": plan["settle"], "periods": plan["periods"]})
                weights.append(cost * n / 40)
    refs = [("dem", plan["dem_ref"]), ("pymunk", plan["pm_ref"] or PymunkConfig(dt=5e-4))]
    for engine, cfg in refs:
        if engine not in {s.engine for s in settings}:
            continue
        for n in plan["ns"]:
            tasks.append({"engine": engine, "label": "reference", "config": cfg.to_dict(), "ns": [n],
                          "seeds": ref_seeds, "settle": plan["settle"], "periods": plan["ref_periods"]})
            weights.append(1.5 * (40e-6 if engine == "dem" else 60e-6) / cfg.dt * len(ref_seeds) * max(n, 20) / 40)
    order = np.argsort(weights)[::-1]  # longest first, for load balance
    tasks = [tasks[i] for i in order]
    weights = [weights[i] for i in order]
    rows: list[dict] = []
    run_tasks(tasks, _obs_worker, lambda task, r: rows.extend(r), jobs=jobs, weights=weights,
              label="observables")
    return pd.DataFrame(rows)


def cost_ratio(ns=(10, 20, 32, 37, 42), repeats: int = 3, periods: float = 1.0) -> pd.DataFrame:
    """Wall seconds per simulated second, pymunk default vs straightforward, alternating, same process."""
    from reference_dem import Scene, initial_state
    from swirl_pymunk import PymunkConfig
    from swirl_pymunk import engine as pm

    from .workprecision import STRAIGHTFORWARD

    rows = []
    for n in ns:
        sc = Scene(n=n)
        walls = {"default": [], "straightforward": []}  # CPU s per simulated s
        clock = {"default": [], "straightforward": []}  # wall s per simulated s
        pos, vel = initial_state(sc, 0)
        pm.simulate(sc, PymunkConfig(), periods=0.5, initial={"pos": pos, "vel": vel})  # warm-up, not timed
        for rep in range(repeats):
            pos, vel = initial_state(sc, rep)  # placement outside the timed run
            init = {"pos": pos, "vel": vel}
            for label, cfg in (("default", PymunkConfig()), ("straightforward", STRAIGHTFORWARD)):
                t0, c0 = time.perf_counter(), time.process_time()
                pm.simulate(sc, cfg, periods=periods, settle=0.0, seed=rep, initial=init,
                            fields=("vel", "angle", "spin"))
                walls[label].append((time.process_time() - c0) / (periods * sc.period))
                clock[label].append((time.perf_counter() - t0) / (periods * sc.period))
        d, s = statistics.median(walls["default"]), statistics.median(walls["straightforward"])
        rows.append({"n": n, "default_cpu_per_sim_s": d, "straightforward_cpu_per_sim_s": s, "ratio": d / s,
                     "default_min": min(walls["default"]), "default_max": max(walls["default"]),
                     "straightforward_min": min(walls["straightforward"]),
                     "straightforward_max": max(walls["straightforward"]), "repeats": repeats,
                     "wall_ratio": statistics.median(clock["default"]) / statistics.median(clock["straightforward"])})
    return pd.DataFrame(rows)


def kind_errors(wide: pd.DataFrame, obs_err: pd.DataFrame) -> pd.DataFrame:
    """Per setting: one scalar per error kind (max over its quantities) for the Pareto verdicts."""
    out = wide.copy()
    imp = [c for c in IMPACT_KEYS if c in out]
    out["err_impact"] = out[imp].max(axis=1, skipna=True)
    sh = [c for c in out if c.startswith("short_rms_n")]  # at HORIZON = T/20
    out["err_short"] = out[sh].max(axis=1)
    eff = {}
    if len(obs_err):
        g = obs_err[obs_err.n.isin(PLOT_OBS_NS)]
        for (engine, label), gg in g.groupby(["engine", "label"]):
            eff[(engine, label)] = float(np.nanmax(np.r_[gg.eff_f.to_numpy(), gg.eff_omega_l.to_numpy()]))
    out["err_obs"] = [eff.get((r.engine, r.label), math.nan) for r in out.itertuples()]
    return out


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


def pareto_verdicts(kinds: pd.DataFrame) -> pd.DataFrame:
    from .workprecision import pareto_distance, pareto_mask

    rows = []
    for engine, g in kinds.groupby("engine", sort=False):
        g = g.reset_index(drop=True)
        cost = g.cost_n37.to_numpy()
        for kind in ("err_impact", "err_short", "err_obs"):
            err = g[kind].to_numpy(float)
            mask = pareto_mask(cost, err)
            kinds.loc[(kinds.engine == engine), f"front_{kind}"] = mask
            for i in np.flatnonzero(g.is_default.to_numpy()):
                dist = pareto_distance(cost, err, i)
                rows.append({"engine": engine, "kind": kind.replace("err_", ""), "default": g.label[i],
                             "cost_n37": cost[i], "error": err[i], "on_front": bool(mask[i]),
                             "cost_factor_to_front": dist, "within_10pct": bool(dist <= 1.1),
                             "front": "; ".join(g.label[mask])})
        # joint front: non-dominated in cost and all three errors at once
        e = g[["err_impact", "err_short", "err_obs"]].to_numpy(float)
        have = np.isfinite(e).all(1)
        for i in np.flatnonzero(g.is_default.to_numpy()):
            dom = [j for j in np.flatnonzero(have) if j != i and cost[j] <= cost[i] / 1.1 and (e[j] <= e[i]).all()]
            rows.append({"engine": engine, "kind": "joint (all three)", "default": g.label[i], "cost_n37": cost[i],
                         "error": math.nan, "on_front": not dom, "cost_factor_to_front": math.nan,
                         "within_10pct": not dom, "front": "dominated by: " + ", ".join(g.label[dom]) if dom else ""})
    return pd.DataFrame(rows)


def plot_accuracy(kinds: pd.DataFrame, obs_err: pd.DataFrame, out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .workprecision import pareto_mask

    paths = []
    for engine, g in kinds.groupby("engine", sort=False):
        panels = [("impact", "err_impact", "cost_n37", "impact: max rel. error (e, t_c, spin)"),
                  ("short", "short_rms_n10", "cost_n10", "short horizon T/20, N=10: RMS dpos / r"),
                  ("short", "short_rms_n37", "cost_n37", "short horizon T/20, N=37: RMS dpos / r")]
        for q in ("f", "omega_l"):
            for n in PLOT_OBS_NS:
                panels.append(("obs", (q, n), "cost_n37", f"|d {q}| N={n} [rad/s] (bars: sigma, v: 2 sigma)"))
        fig, axes = plt.subplots(3, 3, figsize=(15, 12.5))
        families = list(dict.fromkeys(g.family))
        colors = {f: plt.cm.tab10(i % 10) for i, f in enumerate(families)}
        for ax, (kind, col, xcol, title) in zip(axes.ravel(), panels, strict=False):
            if kind == "obs":
                q, n = col
                e = obs_err[(obs_err.engine == engine) & (obs_err.n == n)].set_index("label")
                gg = g[g.label.isin(e.index)].copy()
                gg["y"] = [e.loc[lab, f"d_{q}"] for lab in gg.label]
                gg["s"] = [e.loc[lab, f"sigma_{q}"] for lab in gg.label]
                gg["eff"] = [e.loc[lab, f"eff_{q}"] for lab in gg.label]
            else:
                gg = g.copy()
                gg["y"] = gg[col]
                gg["s"] = np.nan
                gg["eff"] = gg[col]
            if gg.empty:
                ax.set_visible(False)
                continue
            x = gg[xcol].to_numpy(float)
            floor = 1e-17
            for fam in families:
                h = gg[gg.family == fam]
                if engine == "pymunk" and fam != "straightforward" and not h.is_default.any():
                    h = pd.concat([h, gg[gg.is_default]])  # each one-knob family is anchored at the default
                h = h.sort_values(xcol)
                if h.empty:
                    continue
                ax.plot(h[xcol], np.maximum(h.y, floor), "o-", color=colors[fam], label=fam, ms=5)
                if kind == "obs":
                    ax.errorbar(h[xcol], np.maximum(h.y, floor), yerr=h.s, fmt="none", ecolor=colors[fam],
                                alpha=0.6, capsize=2)
                    ax.plot(h[xcol], 2 * h.s, "v", color=colors[fam], alpha=0.5, ms=4)
            mask = pareto_mask(x, gg.eff.to_numpy(float))
            ax.plot(x[mask], np.maximum(gg.eff.to_numpy(float)[mask], floor), "o", mfc="none", mec="k", ms=12,
                    mew=1.5, label="Pareto front" + (" (of max(|d|, 2 sigma))" if kind == "obs" else ""))
            d = gg[gg.is_default]
            ax.plot(d[xcol], np.maximum(d.y, floor), "*", color="gold", mec="k", ms=16, label="default", zorder=5)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel(f"CPU s per simulated s (N={xcol[-2:]}, one system, median)")
            ax.set_title(title, fontsize=9)
            ax.grid(True, which="both", alpha=0.3)
        axes.ravel()[0].legend(fontsize=7)
        fig.suptitle(f"{engine}: error against run time (swirl bench accuracy)")
        fig.tight_layout()
        p = out / f"bench_accuracy_{engine}.png"
        fig.savefig(p, dpi=90)
        plt.close(fig)
        paths.append(p)
    return paths


def cmd_accuracy(args: argparse.Namespace) -> int:
    from . import workprecision as wp

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    prefix = "bench_accuracy" + ("_quick" if args.quick else "")
    t_start = time.perf_counter()
    engines = args.engines.split(",")
    settings = []
    if "dem" in engines:
        settings += wp.dem_settings(args.quick)
    if "pymunk" in engines:
        settings += wp.pymunk_settings(args.quick)
    settings = wp._unique(settings)
    load0 = _machine_note()
    print(f"{len(settings)} settings; {load0}", file=sys.stderr)
    wide = []
    ns_short = (10,) if args.quick else (10, 37)
    horizons = {}
    for engine in engines:
        sh = wp.ShortHorizon(engine, ns=ns_short, periods=0.25 if args.quick else 1.0)
        sh.prepare(settle=1.0 if args.quick else 3.0)
        horizons[engine] = sh
    for s in settings:
        t0 = time.perf_counter()
        row = s.row()
        try:
            row.update(horizons[s.engine].measure(s, args.repeats))
            row.update(wp.impact_errors(s))
            row["status"] = "ok"
        except Exception as exc:  # a refused or failed setting is a result, not a crash
            row["status"] = f"{type(exc).__name__}: {exc}"[:200]
            print(f"  {s.engine} {s.label}: {row['status']}", file=sys.stderr)
        if "cost_n37" not in row:
            row["cost_n37"] = row.get("cost_n10", math.nan)
        wide.append(row)
        print(f"  {s.engine} {s.label}: {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    wide = pd.DataFrame(wide)

    plan = obs_plan(args.quick)
    dem_obs = None
    if not args.quick:
        lim = [s for s in settings if s.engine == "dem"]
        # the observable level for a subset: reference-engine runs are the expensive ones
        dem_obs = {s.label for s in lim if s.default or s.config.dt >= 7.4e-5
                   or (s.config.integrator == "gear5" and s.config.dt > 1.7e-5)}
    if args.reuse_observables:
        raw = pd.read_csv(args.reuse_observables)
        print(f"observable runs reused from {args.reuse_observables} ({len(raw)} runs)", file=sys.stderr)
    else:
        raw = run_observables(settings, plan, args.jobs, dem_obs)
    raw.to_csv(out / f"{prefix}_obs_runs.csv", index=False)
    comb = wp.combine_seeds(raw)
    obs_err = wp.observable_errors(comb, "reference")
    obs_err.to_csv(out / f"{prefix}_obs.csv", index=False)

    ratio = cost_ratio(ns=(10,) if args.quick else (10, 20, 32, 37, 42), repeats=args.repeats,
                       periods=0.25 if args.quick else 4.0) if "pymunk" in engines else pd.DataFrame()
    if len(ratio):
        ratio.to_csv(out / f"{prefix}_cost.csv", index=False)

    kinds = kind_errors(wide, obs_err)
    verdicts = pareto_verdicts(kinds)
    kinds.to_csv(out / f"{prefix}_settings.csv", index=False)
    verdicts.to_csv(out / f"{prefix}_pareto.csv", index=False)
    # tidy long table
    long = []
    meta = ["engine", "family", "label", "is_default", "dt", "integrator", "tc_over_dt", "iterations",
            "wall_segments", "spatial_index", "cost_n10", "cost_n37"]
    for r in kinds.to_dict("records"):
        base = {k: r.get(k) for k in meta}
        for q in IMPACT_KEYS:
            if q in r and r[q] == r[q]:
                long.append({**base, "kind": "impact", "quantity": q, "n": math.nan, "error": r[q], "sigma": math.nan})
        for n in ns_short:
            if f"short_rms_n{n}" not in r:
                continue
            long.append({**base, "kind": "short", "quantity": "rms_dpos_over_r", "n": n,
                         "error": r[f"short_rms_n{n}"], "sigma": math.nan})
            long.append({**base, "kind": "one_period", "quantity": "rms_dpos_over_r", "n": n,
                         "error": r[f"period_rms_n{n}"], "sigma": math.nan})
    for r in obs_err.to_dict("records"):
        base = kinds[(kinds.engine == r["engine"]) & (kinds.label == r["label"])][meta].iloc[0].to_dict()
        for q in ("f", "omega_l"):
            long.append({**base, "kind": "observable", "quantity": q, "n": r["n"], "error": r[f"d_{q}"],
                         "sigma": r[f"sigma_{q}"]})
    pd.DataFrame(long).to_csv(out / f"{prefix}.csv", index=False)
    plots = plot_accuracy(kinds, obs_err, out) if not args.quick else []
    elapsed = time.perf_counter() - t_start
    write_accuracy_md(out / f"{prefix}.md", args, kinds, verdicts, obs_err, comb, ratio, plan, plots, elapsed,
                      load0, _machine_note())
    print(f"wrote {out / prefix}.* in {elapsed:.0f} s", file=sys.stderr)
    return 0


def write_accuracy_md(path, args, kinds, verdicts, obs_err, comb, ratio, plan, plots, elapsed, load0, load1):
    cmd = _command("accuracy" + (" --quick" if args.quick else "") + f" --jobs {args.jobs} --repeats {args.repeats}"
                   + (f" --engines {args.engines}" if args.engines != "dem,pymunk" else "")
                   + (f" --reuse-observables {args.reuse_observables}" if args.reuse_observables else ""))
    L = [f"# Work-precision of both engines (`{cmd}`)\n",
         f"Produced by `{cmd}` (every bench_accuracy*.csv and .png here), {elapsed:.0f} s wall. Machine: "
         f"{load0} at start, {load1} at the end; the machine is shared, so only ratios measured in this run "
         "are quoted, and every cost is the median of "
         f"{args.repeats} runs made one after the other in one process (min/max in bench_accuracy_settings.csv "
         "show the noise).\n",
         "Cost = seconds per simulated second of one system alone (N = 37 unless stated), timed on one drive "
         "period from a settled start, as process CPU time: the runs are single-threaded, so this is the wall "
         "time on an idle core, and far less disturbed by the other users than the wall time (also recorded: "
         "wall_n10/wall_n37 in bench_accuracy_settings.csv). Errors: *impact* = max over restitution "
         "(disk-disk, disk-wall), contact "
         "time (reference only), outgoing spin of an oblique wall strike and (pymunk) the sideways kick of a radial "
         "wall strike between vertex and mid-segment, relative to the closed forms; *short* = RMS position "
         "difference after 1/20 of a drive period (20 ms) from the same settled start, in disk radii, against the "
         "same engine at a much smaller dt (dt rounded so that 20 ms is a whole number of steps; after a full "
         "period every setting is saturated by chaos at ~1 radius: period_rms_* columns); reference: "
         "Gear-5 at t_c/200; pymunk: dt = 3.125e-5 s, 40 iterations; *observable* = "
         f"|f - f_conv| and |Omega_L - Omega_L,conv| [rad/s], seed means ({plan['seeds']} seeds, settle "
         f"{plan['settle']:g} + {plan['periods']:g} periods; default and straightforward pymunk +2 seeds) against "
         f"a converged longer run ({plan['ref_seeds']} seeds x {plan['ref_periods']:g} periods; reference: "
         f"verlet dt = {plan['dem_ref'].dt:.3g} s; pymunk: dt = "
         f"{plan['pm_ref'].dt if plan['pm_ref'] is not None else 5e-4:g} s, "
         f"{plan['pm_ref'].iterations if plan['pm_ref'] is not None else 10} iterations). For the Pareto verdict "
         "the observable error is max(|d|, 2 sigma): a setting cannot be more accurate than its noise.\n"]
    L += ["## Pareto verdicts (default settings)\n",
          "cost_factor_to_front = default cost / cost of the cheapest setting at most as wrong (1 = on the "
          "front); within_10pct = factor <= 1.1. *joint*: no setting is >= 10% cheaper and at most as wrong "
          "in all three kinds at once.\n",
          _md_table(verdicts), ""]
    if args.reuse_observables:
        L += [f"**Observable runs reused** from `{args.reuse_observables}` (`--reuse-observables`): they were made "
              "by the same command without that option, at the nominal dt of each label (the short-horizon dt "
              "rounding changes dt by at most 1.2 %).\n"]
    if len(obs_err):
        L += ["## Observable level: comparisons outside 2 sigma (N = 10, 20, 32, 37; f and Omega_L)\n",
              "One outside 2 sigma in ~8 comparisons happens by chance about a third of the time; two or more, "
              "or max |d|/sigma > 3, is a resolved bias (bench_accuracy_obs.csv has every number).\n",
              _md_table(obs_pass_table(obs_err)), ""]
    cols = ["engine", "label", "dt", "cost_n10", "cost_n37", "err_impact", "err_short", "period_rms_n10",
            "period_rms_n37", "err_obs"]
    L += ["## All settings (cost [CPU s / sim s], errors)\n", _md_table(kinds[[c for c in cols if c in kinds]]), ""]
    # pymunk default vs reference engine
    if len(comb) and {"dem", "pymunk"} <= set(comb.engine):
        dem_ref = comb[(comb.engine == "dem") & (comb.label == "reference")].set_index("n")
        pm_def = comb[(comb.engine == "pymunk") & comb.label.isin(kinds[kinds.is_default & (kinds.engine == "pymunk")]
                                                                    .label)].set_index("n")
        rows = []
        for n in pm_def.index:
            if n not in dem_ref.index:
                continue
            d = pm_def.loc[n, "f"] - dem_ref.loc[n, "f"]
            s = math.hypot(pm_def.loc[n, "f_err"], dem_ref.loc[n, "f_err"])
            rows.append({"n": n, "f_pymunk_default": pm_def.loc[n, "f"], "err": pm_def.loc[n, "f_err"],
                         "f_reference_conv": dem_ref.loc[n, "f"], "err_ref": dem_ref.loc[n, "f_err"],
                         "diff": d, "sigma": s, "diff_over_sigma": d / s, "within_2sigma": abs(d) <= 2 * s})
        L += ["## Target: pymunk default reproduces the reference engine's f (N = 10, 20, 32, 37)\n",
              _md_table(pd.DataFrame(rows)), ""]
    if len(ratio):
        pm = obs_err[(obs_err.engine == "pymunk")]
        pm_default = list(kinds[kinds.is_default & (kinds.engine == "pymunk")].label)
        within = pm[pm.label.isin(pm_default + ["straightforward"])][["label", "n", "f", "f_err", "f_ref", "d_f",
                                                                        "sigma_f", "within_f"]]
        L += ["## Target: pymunk default costs <= 1/2 of the straightforward set-up per simulated second\n",
              "Alternating runs of 4 periods from the same placement (placement not timed), same process "
              "(bench_accuracy_cost.csv); ratio = default / straightforward in CPU time (wall_ratio: in wall time).\n",
              _md_table(ratio[["n", "default_cpu_per_sim_s", "straightforward_cpu_per_sim_s", "ratio", "wall_ratio"]]),
              f"\nMedian ratio over N: {ratio.ratio.median():.3g}; max {ratio.ratio.max():.3g}.\n",
              "f of both against the converged pymunk run (within = |d| <= 2 sigma):\n", _md_table(within), ""]
    if plots:
        L += ["## Plots\n"] + [f"![{p.stem}]({p.name})" for p in plots] + [""]
    _write_keeping_notes(path, "\n".join(L))


# ================================================================== scaling ===============================
def cmd_scaling(args: argparse.Namespace) -> int:
    from . import scaling as sc
    from .bench_dem import speed

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    prefix = "bench_scaling" + ("_quick" if args.quick else "")
    t0 = time.perf_counter()
    load0 = _machine_note()
    q = args.quick
    paper = sc.paper_dish(args.repeats, ns=(1, 10) if q else sc.PAPER_NS, sim_seconds=0.02 if q else 0.2)
    big = sc.big_dishes(args.repeats, ns=(42, 100) if q else sc.BIG_NS, sim_seconds=0.002 if q else 0.02)
    sizes = pd.concat([paper, big], ignore_index=True)
    sizes.to_csv(out / f"{prefix}_n.csv", index=False)
    bat = sc.batched(batch_sizes=(1, 4) if q else (1, 2, 4, 8, 16, 42, 84, 168), repeats=args.repeats,
                     steps=100 if q else 1000)
    bat.to_csv(out / f"{prefix}_batch.csv", index=False)
    sp = speed(periods=0.02 if q else 0.25, repeats=args.repeats, n_max=5 if q else 42)
    sp.to_csv(out / f"{prefix}_ensemble.csv", index=False)
    if not q:
        plot_scaling(sizes, bat, out / f"{prefix}.png")
    elapsed = time.perf_counter() - t0
    write_scaling_md(out / f"{prefix}.md", args, sizes, bat, sp, elapsed, load0, _machine_note())
    print(f"wrote {out / prefix}.* in {elapsed:.0f} s", file=sys.stderr)
    return 0


def plot_scaling(sizes: pd.DataFrame, bat: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.8))
    for (dish, engine, cfg), g in sizes.groupby(["dish", "engine", "config"], sort=False):
        g = g.sort_values("n")
        a.errorbar(g.n, g.us_per_step, yerr=[g.us_per_step - g.us_min, g.us_max - g.us_per_step], fmt="o-" if
                   dish == "paper" else "s--", capsize=2, label=f"{engine} {cfg}, {dish} dish")
    nn = np.array([40, 2000])
    a.plot(nn, 2.0 * nn, "k:", label="~ N (2 us per disk)")
    a.set_xscale("log")
    a.set_yscale("log")
    a.set_xlabel("N disks")
    a.set_ylabel("CPU us per step (one system, median)")
    a.legend(fontsize=7)
    a.grid(True, which="both", alpha=0.3)
    b.plot(bat.batch, bat.system_steps_per_s, "o-", label="system-steps / s")
    b.set_xscale("log")
    b.set_yscale("log")
    b.set_xlabel("batch size B (systems with N cycling over 1..42)")
    b.set_ylabel("system-steps per second (reference engine, one core)")
    b2 = b.twinx()
    b2.plot(bat.batch, bat.us_per_system_step, "s--", color="C1", label="us per system-step")
    b2.set_ylabel("us per system-step", color="C1")
    b.grid(True, which="both", alpha=0.3)
    fig.suptitle("swirl bench scaling")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def write_scaling_md(path, args, sizes, bat, sp, elapsed, load0, load1) -> None:
    from . import scaling as sc

    cmd = _command("scaling" + (" --quick" if args.quick else "") + f" --repeats {args.repeats}")
    L = [f"# Cost against size (`{cmd}`)\n",
         f"Produced by `{cmd}` (bench_scaling_n.csv, bench_scaling_batch.csv, bench_scaling_ensemble.csv, "
         f"bench_scaling.png), {elapsed:.0f} s wall. Machine: {load0} at start, {load1} at the end (shared; "
         f"medians of {args.repeats} repeats, min/max in the CSVs). One process, so one core: numpy's "
         "element-wise kernels are single-threaded, and studies/bench_dem (imported here) pins the BLAS thread "
         "counts to 1 when it is imported first.\n",
         "## One system: cost per step against N\n",
         f"Paper dish (R = 4.5 cm) N = 1..42 from rest-in-dish placements; larger dishes at the packing fraction "
         f"of N = 32 in the paper dish (phi = {sc.PHI:.3f}), placed on a lattice.\n",
         _md_table(sizes[["dish", "engine", "config", "n", "dish_radius", "dt", "us_per_step", "us_min", "us_max",
                          "s_per_sim_s", "wall_us_per_step"]]), "",
         "(us_per_step, min, max: process CPU time; wall_us_per_step: wall time, inflated by the other users.)\n"]
    if (sizes.n >= 100).sum() >= 2:
        big = sizes[sizes.dish != "paper"]
        for engine in ("dem", "pymunk"):
            L.append(f"- {engine}: cost ~ N^{sc.exponent(big, engine):.2f} for N >= 100 (least squares on log-log).")
        L.append("")
    b42 = bat[bat.batch == 42].iloc[0] if (bat.batch == 42).any() else sp[sp.case.str.contains("batched")].iloc[0]
    L += ["## Reference engine: batched ensembles (CPU time)\n",
          _md_table(bat[["batch", "mean_n", "disks", "us_per_step", "us_per_system_step", "system_steps_per_s",
                         "us_min", "us_max"]]), "",
          "B = 42 is exactly the N = 1..42 ensemble. The same ensemble timed by studies/bench_dem.speed (reused; "
          "bench_scaling_ensemble.csv; wall time, so inflated by the other users) against one system at a time:\n",
          _md_table(sp[["case", "systems", "us_per_step", "us_per_system_step", "steps_per_s"]]), "",
          f"**Target (<= 10 us per system-step, batched N = 1..42, one core; CPU time, B = 42 above): "
          f"{b42.us_per_system_step:.2f} us -> "
          f"{'met' if b42.us_per_system_step <= 10 else 'NOT met'}**; batched is "
          f"{sp.attrs.get('speedup', math.nan):.1f}x "
          "cheaper per system than one at a time.\n"]
    _write_keeping_notes(path, "\n".join(L))


# ================================================================== profile ===============================
def cmd_profile(args: argparse.Namespace) -> int:
    from reference_dem import DemConfig, Scene
    from reference_dem.dem import engine as dem
    from swirl_pymunk import PymunkConfig
    from swirl_pymunk import engine as pm

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    from reference_dem import initial_state

    # Placement (FIRE relaxation, ~1 s at N = 37) and the cached stability limits are one-off costs, not the
    # hot loop: place first, warm the caches with a tiny run, then profile the stepping alone.
    def init(n: int, seed: int = 0) -> dict:
        pos, vel = initial_state(Scene(n=n), seed)
        return {"pos": pos, "vel": vel}

    i37 = init(37)
    batch = [Scene(n=n) for n in range(1, 43)]
    ib = [init(n, n) for n in range(1, 43)]
    dem.simulate(Scene(n=37), DemConfig(), periods=0.01, initial=i37)
    pm.simulate(Scene(n=37), PymunkConfig(), periods=0.1, initial=i37)
    from .scaling import big_scene

    big = big_scene(1000)
    i1000 = dict(zip(("pos", "vel"), initial_state(big, 0), strict=True))
    cases = {
        "profile_dem_n37": lambda: dem.simulate(Scene(n=37), DemConfig(), periods=0.5, initial=i37),
        "profile_dem_batch42": lambda: dem.simulate(batch, DemConfig(), periods=0.25, initial=ib),
        "profile_pymunk_n37": lambda: pm.simulate(Scene(n=37), PymunkConfig(), periods=10.0, initial=i37),
        # big dish (phi = 0.59, N = 1000): 200 steps each
        "profile_dem_n1000": lambda: dem.simulate(big, DemConfig(), periods=200 * 5e-5 / big.period, initial=i1000),
        "profile_pymunk_n1000": lambda: pm.simulate(big, PymunkConfig(), periods=200 * PymunkConfig().dt / big.period,
                                                    initial=i1000, sample_every=50),
    }
    for name, fn in cases.items():
        prof = cProfile.Profile()
        t0 = time.perf_counter()
        prof.enable()
        fn()
        prof.disable()
        wall = time.perf_counter() - t0
        buf = io.StringIO()
        st = pstats.Stats(prof, stream=buf).strip_dirs().sort_stats("tottime")
        st.print_stats(25)
        text = (f"# {name}: `swirl bench profile` (cProfile, sorted by own time; wall {wall:.2f} s with the "
                f"profiler on; machine {_machine_note()})\n\n" + buf.getvalue())
        (out / f"{name}.txt").write_text(text)
        print(f"wrote {out / name}.txt ({wall:.1f} s)", file=sys.stderr)
    return 0


# ================================================================== CLI ===================================
def register(sub: argparse._SubParsersAction, groups: dict[str, argparse._SubParsersAction]) -> None:
    p = groups["bench"].add_parser(
        "accuracy", help="work-precision: wall time against impact, short-horizon and observable error",
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="tiny smoke run (seconds), writes *_quick files")
    p.add_argument("--jobs", type=int, default=2, help="processes for the observable runs (default 2)")
    p.add_argument("--repeats", type=int, default=3, help="timing repeats, median quoted (default 3)")
    p.add_argument("--engines", default="dem,pymunk", help="comma list (default dem,pymunk)")
    p.add_argument("--out", default=str(RESULTS), help="output folder (default studies/results)")
    p.add_argument("--reuse-observables", default=None, metavar="CSV",
                   help="take the observable runs from this bench_accuracy_obs_runs.csv instead of rerunning them "
                   "(the slow part, ~15 min on 2 cores); cost, impact and short-horizon are always measured")
    p.set_defaults(func=cmd_accuracy)
    s = groups["bench"].add_parser(
        "scaling", help="cost per step against N (paper dish and big dishes), batched throughput",
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    s.add_argument("--quick", action="store_true", help="tiny smoke run, writes *_quick files")
    s.add_argument("--repeats", type=int, default=3)
    s.add_argument("--out", default=str(RESULTS))
    s.set_defaults(func=cmd_scaling)
    pr = groups["bench"].add_parser("profile", help="cProfile of the hot loops -> studies/results/profile_*.txt")
    pr.add_argument("--out", default=str(RESULTS))
    pr.set_defaults(func=cmd_profile)

"""``swirl bench accuracy``: work-precision of every engine, the observable runs and the Pareto verdicts.

Writes bench_accuracy.csv (tidy: one row per setting x error quantity, with the cost),
bench_accuracy_settings.csv (one row per setting: cost and every error), bench_accuracy_obs_runs.csv (f and
Omega_L of every run), bench_accuracy_obs.csv (seed means against the converged runs),
bench_accuracy_cost.csv (an engine's default vs its cost baseline per simulated second, N = 10..42: pymunk
against the straightforward set-up), bench_accuracy_<engine>.png (log-log error vs wall time, one line per
family, Pareto front circled) and bench_accuracy.md (the verdicts). Timings are medians of repeats made one
after the other in the same process; the observable runs go to a process pool (their wall time is not used
as the cost). CGS units; errors are relative unless stated.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time

import numpy as np
import pandas as pd

from reference_dem import Scene
from reference_dem.atomic import save_csv
from studies import engines
from studies.options import engine_list

from . import workprecision as wp
from .common import machine_note, output
from .workprecision import IMPACT_KEYS, family

OBS_NS = (10, 20, 32, 37)


PLAN_KEYS = ("ns", "seeds", "settle", "periods", "ref_seeds", "ref_periods")


def obs_plan(quick: bool) -> dict:
    """Seeds, settle and recorded periods of the observable level, its N, per engine the converged reference
    config (``refs``) and per engine the plan it runs (``engines``: the common one, or in the full benchmark
    with its family's ``obs_plan`` overrides, a dict of PLAN_KEYS, for an engine too dear for the common plan)."""
    refs = {name: family(name).obs_reference(quick) for name in engines.names()}
    if quick:
        plan = {"seeds": 1, "settle": 0.5, "periods": 1.0, "ref_seeds": 1, "ref_periods": 1.5, "ns": (10,)}
    else:
        plan = {"seeds": 4, "settle": 5.0, "periods": 25.0, "ref_seeds": 6, "ref_periods": 40.0, "ns": OBS_NS}
    # A family's own plan: an ``obs_plan`` attribute (a Family subclass's field; not a Family field, which would
    # change the code fingerprint of every engine whose adapter imports studies.bench.families).
    own = {name: {} if quick else dict(getattr(family(name), "obs_plan", {})) for name in engines.names()}
    for name, extra in own.items():
        if set(extra) - set(PLAN_KEYS):  # a family's typo would otherwise be ignored silently
            raise ValueError(f"{name}: bench family obs_plan keys {sorted(set(extra) - set(PLAN_KEYS))}; "
                             f"choose from {', '.join(PLAN_KEYS)}")
    return {**plan, "refs": refs, "engines": {name: {**plan, **extra} for name, extra in own.items()}}


#: Columns of bench_accuracy_obs_runs.csv (a contract), taken from the sweep runner's rows.
OBS_RUN_COLUMNS = ["engine", "label", "n", "seed", "settle", "periods", "task_wall_s", "status", "f", "f_err",
                   "omega_l", "omega_l_err"]  # fmt: skip


def _obs_worker(task, report) -> list[dict]:  # noqa: ANN001
    """The sweep runner's worker (studies.sweep.run_task), its rows cut to OBS_RUN_COLUMNS."""
    from studies.sweep import run_task

    rows = []
    for row in run_task(task, report):
        status = row["status"] if row["status"] == "ok" else row["status"].removeprefix("error: ")
        rows.append({**{c: row.get(c) for c in OBS_RUN_COLUMNS}, "task_wall_s": row["wall_s"], "status": status})
    return rows


def _obs_tasks(engine: str, label: str, cfg, plan: dict, seeds: list[int], periods: float,
               factor: float = 1.0) -> tuple[list, list[float]]:
    """studies.sweep Tasks of every (N, seed) of one setting (the sweep's chunking: one batch on a batched
    engine, one point a task otherwise) and their weights from Engine.cost [CPU s]."""
    from studies.sweep import Task, chunk

    e = engines.get(engine)
    points = [(n, sd) for n in plan["ns"] for sd in seeds]
    cost = {n: factor * e.cost(Scene(n=n), cfg, periods, plan["settle"]) for n in plan["ns"]}
    tasks, weights = [], []
    for group in chunk(e, points, [cost[n] for n, _ in points], batch_disks=10**6):
        tasks.append(Task(engine, cfg.to_dict(), tuple(group), periods, plan["settle"], tags={"label": label}))
        weights.append(sum(cost[n] for n, _ in group))
    return tasks, weights


def observable_runs(engine: str, label: str, cfg, ns, seeds, settle: float, periods: float) -> list[dict]:
    """f and Omega_L of every (N, seed) of one setting, in this process: rows of OBS_RUN_COLUMNS."""
    plan = {"ns": tuple(ns), "settle": settle}
    tasks, _ = _obs_tasks(engine, label, cfg, plan, list(seeds), periods)
    return [row for t in tasks for row in _obs_worker(t, lambda x: None)]


def run_observables(settings, plan: dict, jobs: int, obs_labels: dict[str, set[str] | None]) -> pd.DataFrame:
    """f and Omega_L of every setting (``obs_labels[engine]``: the labels to run, None = all) and of each
    engine's converged reference, on ``jobs`` processes; one row per run."""
    from studies.executor import run_tasks

    tasks, weights = [], []
    for s in settings:
        fam = family(s.engine)
        subset = obs_labels.get(s.engine)
        if subset is not None and s.label not in subset:
            continue
        own = plan["engines"][s.engine]
        extra = fam.extra_seeds if (s.default or s.label in fam.extra_seed_labels) else 0
        t, w = _obs_tasks(s.engine, s.label, s.config, own, list(range(own["seeds"] + extra)), own["periods"],
                          fam.cost_factor(s.label))
        tasks += t
        weights += w
    for engine in dict.fromkeys(s.engine for s in settings):
        own = plan["engines"][engine]
        for n in own["ns"]:  # references: one N a task (they are the longest runs)
            t, w = _obs_tasks(engine, "reference", plan["refs"][engine], {**own, "ns": [n]},
                              list(range(own["ref_seeds"])), own["ref_periods"])
            tasks += t
            weights += w
    order = np.argsort(weights)[::-1]  # longest first, for load balance
    tasks = [tasks[i] for i in order]
    weights = [weights[i] for i in order]
    rows: list[dict] = []
    run_tasks(tasks, _obs_worker, lambda task, r: rows.extend(r), jobs=jobs, weights=weights,
              label="observables")
    return pd.DataFrame(rows)


def cost_ratio(engine: str, ns=(10, 20, 32, 37, 42), repeats: int = 3, periods: float = 1.0) -> pd.DataFrame:
    """CPU (and wall) seconds per simulated second, ``engine``'s default vs its family's cost baseline
    (pymunk: the straightforward set-up), alternating, same process, placement not timed."""
    from reference_dem import initial_state

    e = engines.get(engine)
    default, baseline = e.default_config(), family(engine).cost_baseline
    rows = []
    for n in ns:
        sc = Scene(n=n)
        walls = {"default": [], "straightforward": []}  # CPU s per simulated s
        clock = {"default": [], "straightforward": []}  # wall s per simulated s
        pos, vel = initial_state(sc, 0)
        e.simulate_one(sc, default, periods=0.5, initial={"pos": pos, "vel": vel})  # warm-up, not timed
        for rep in range(repeats):
            pos, vel = initial_state(sc, rep)  # placement outside the timed run
            init = {"pos": pos, "vel": vel}
            for label, cfg in (("default", default), ("straightforward", baseline)):
                t0, c0 = time.perf_counter(), time.process_time()
                e.simulate_one(sc, cfg, periods=periods, settle=0.0, seed=rep, initial=init,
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
        g = obs_err[obs_err.n.isin(wp.PLOT_OBS_NS)]
        for (engine, label), gg in g.groupby(["engine", "label"]):
            eff[(engine, label)] = float(np.nanmax(np.r_[gg.eff_f.to_numpy(), gg.eff_omega_l.to_numpy()]))
    out["err_obs"] = [eff.get((r.engine, r.label), math.nan) for r in out.itertuples()]
    return out


def pareto_verdicts(kinds: pd.DataFrame) -> pd.DataFrame:
    from .workprecision import pareto_distance, pareto_mask

    rows = []
    for engine, g in kinds.groupby("engine", sort=False):
        g = g.reset_index(drop=True)
        cost = g.cost_n37.to_numpy()
        measured = {k: bool(np.isfinite(g[k].to_numpy(float)).any()) for k in ("err_impact", "err_short", "err_obs")}
        for kind in ("err_impact", "err_short", "err_obs"):
            if not measured[kind]:  # not measured for this engine (--no-observables): no verdict
                continue
            err = g[kind].to_numpy(float)
            mask = pareto_mask(cost, err)
            kinds.loc[(kinds.engine == engine), f"front_{kind}"] = mask
            for i in np.flatnonzero(g.is_default.to_numpy()):
                dist = pareto_distance(cost, err, i)
                rows.append({"engine": engine, "kind": kind.replace("err_", ""), "default": g.label[i],
                             "cost_n37": cost[i], "error": err[i], "on_front": bool(mask[i]),
                             "cost_factor_to_front": dist, "within_10pct": bool(dist <= 1.1),
                             "front": "; ".join(g.label[mask])})
        # joint front: non-dominated in cost and every measured kind at once (a kind no setting has, as the
        # observables under --no-observables, would leave no setting to compare and the verdict vacuous)
        e = g[[k for k in ("err_impact", "err_short", "err_obs") if measured[k]]].to_numpy(float)
        have = np.isfinite(e).all(1)
        for i in np.flatnonzero(g.is_default.to_numpy()):
            dom = [j for j in np.flatnonzero(have) if j != i and cost[j] <= cost[i] / 1.1 and (e[j] <= e[i]).all()]
            rows.append({"engine": engine, "kind": "joint (all three)", "default": g.label[i], "cost_n37": cost[i],
                         "error": math.nan, "on_front": not dom, "cost_factor_to_front": math.nan,
                         "within_10pct": not dom, "front": "dominated by: " + ", ".join(g.label[dom]) if dom else ""})
    return pd.DataFrame(rows)


def read_reused(path: str) -> pd.DataFrame:
    """``--reuse-observables CSV``: a table with the columns OBS_RUN_COLUMNS; a ValueError naming the option."""
    try:
        raw = pd.read_csv(path)
    except FileNotFoundError:
        raise ValueError(f"--reuse-observables {path}: no such file") from None
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        raise ValueError(f"--reuse-observables {path}: not a readable CSV table ({exc})") from None
    missing = [c for c in OBS_RUN_COLUMNS if c not in raw.columns]
    if missing or raw.empty:
        raise ValueError(f"--reuse-observables {path}: not a bench_accuracy_obs_runs.csv table ("
                         + (f"missing columns {', '.join(missing)}" if missing else "no rows") + ")")
    return raw


def cmd_accuracy(args: argparse.Namespace) -> int:
    from .accuracy_notes import plot_accuracy, write_accuracy_md

    out, prefix = output(args.out, "bench_accuracy", args.quick)
    t_start = time.perf_counter()
    try:
        names = engine_list(args.engines)  # an unknown name fails here, naming the choices
    except argparse.ArgumentTypeError as exc:
        raise ValueError(f"--engines: {exc}") from None
    skip_obs = getattr(args, "no_observables", False)
    if skip_obs and args.reuse_observables:
        raise ValueError("--no-observables: not with --reuse-observables (choose one: skip the observable runs, "
                         "or take them from a table)")
    reused = read_reused(args.reuse_observables) if args.reuse_observables else None  # checked before any work
    settings = wp.unique([s for name in names for s in family(name).settings(args.quick)])
    load0 = machine_note()
    print(f"{len(settings)} settings; {load0}", file=sys.stderr)
    wide = []
    ns_short = (10,) if args.quick else (10, 37)
    horizons = {}
    for engine in names:
        sh = wp.ShortHorizon(engine, ns=ns_short, periods=0.25 if args.quick else 1.0)
        sh.prepare(settle=1.0 if args.quick else 3.0)
        horizons[engine] = sh
    for s in settings:
        t0 = time.perf_counter()
        row = s.row(family(s.engine))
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
    obs_labels = {} if args.quick else {
        name: family(name).obs_subset([s for s in settings if s.engine == name]) for name in names}
    if skip_obs:  # --no-observables: no observable runs, no obs tables; err_obs stays NaN
        comb, obs_err = pd.DataFrame(), pd.DataFrame()
        print("observable runs skipped (--no-observables)", file=sys.stderr)
    else:
        if reused is not None:
            raw = reused
            print(f"observable runs reused from {args.reuse_observables} ({len(raw)} runs)", file=sys.stderr)
        else:
            raw = run_observables(settings, plan, args.jobs, obs_labels)
        save_csv(raw, out / f"{prefix}_obs_runs.csv", index=False)
        comb = wp.combine_seeds(raw)
        obs_err = wp.observable_errors(comb, "reference")
        save_csv(obs_err, out / f"{prefix}_obs.csv", index=False)

    # bench_accuracy_cost.csv: the (one) engine whose family names a cost baseline (pymunk: straightforward)
    with_baseline = [name for name in names if family(name).cost_baseline is not None]
    ratio = pd.DataFrame()
    if with_baseline:
        ratio = cost_ratio(with_baseline[0], ns=(10,) if args.quick else (10, 20, 32, 37, 42),
                           repeats=args.repeats, periods=0.25 if args.quick else 4.0)
        ratio.attrs["engine"] = with_baseline[0]
    if len(ratio):
        save_csv(ratio, out / f"{prefix}_cost.csv", index=False)

    kinds = kind_errors(wide, obs_err)
    verdicts = pareto_verdicts(kinds)
    save_csv(kinds, out / f"{prefix}_settings.csv", index=False)
    save_csv(verdicts, out / f"{prefix}_pareto.csv", index=False)
    # tidy long table
    long = []
    # Each engine's own setting columns (its family's ``columns``), in the order the engines ran: an engine
    # brings its columns, none is named here.
    own = [k for k in dict.fromkeys(k for s in settings for k in family(s.engine).columns(s.config))
           if k in kinds.columns]
    meta = ["engine", "family", "label", "is_default", "dt", *own, "cost_n10", "cost_n37"]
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
    save_csv(pd.DataFrame(long), out / f"{prefix}.csv", index=False)
    plots = plot_accuracy(kinds, obs_err, out) if not args.quick else []
    elapsed = time.perf_counter() - t_start
    write_accuracy_md(out / f"{prefix}.md", args, kinds, verdicts, obs_err, comb, ratio, plan, plots, elapsed,
                      load0, machine_note())
    print(f"wrote {out / prefix}.* in {elapsed:.0f} s", file=sys.stderr)
    return 0


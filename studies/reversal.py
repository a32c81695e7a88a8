"""``swirl study reversal``: f(N), D(N) for both engines and the critical number N_c with a bootstrap CI.

Output folder layout (the plot scripts read only these files):

    settings.json          the study's settings (a rerun must match them to resume)
    provenance.json        command lines, git revisions and wall times of each invocation
    runs.csv               one row per (engine, N, seed), appended as each run finishes
    nc_<engine>.csv        N_c from the sign change of f and of Omega_L, with a 95 % bootstrap interval
    traj/<engine>_N<n>_seed<k>.npz   the last periods of the snapshot runs (N = 26 and 37, seed 0)

Units: angular velocities rad/s (positive counterclockwise), D cm^2/s, phase lag rad, times s.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from reference_dem import Scene, SimulationError, observables
from reference_dem.placement import check_fits

from . import engines
from .executor import balanced_chunks, run_tasks
from .table import ResultTable, check_settings, provenance

PAPER_NC = 32
#: The paper's Figs. 1 and 2 (L and H in its Fig. 3).
SNAPSHOT_N = (26, 37)
#: Drive periods kept in the snapshot trajectories.
SNAPSHOT_PERIODS = 2.0

COLUMNS = [
    "engine", "n", "seed", "status",
    "f", "f_err", "omega_l", "omega_l_err", "omega_wall", "omega_wall_err", "D", "D_err",
    "phase_lag", "phase_lag_err", "com_radius", "max_overlap", "contacts_per_disk", "block_s",
    "periods", "settle", "dt", "wall_s", "steps", "config", "git_rev",
]  # fmt: skip
KEY = ["engine", "n", "seed"]

PRESETS: dict[str, dict[str, Any]] = {
    # A result worth looking at in <= 5 minutes on 2 cores: the transition region densely, the rest sparsely.
    "quick": {
        "n": [2, 6, 10, 14, 18, 22, 24, 26, 28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 40, 42],
        "seeds": 2,
        "periods": 20.0,
        "settle": 10.0,
    },
    # The committed study: every N, 4 seeds, 50 measured periods.
    "full": {"n": list(range(1, 43)), "seeds": 4, "periods": 50.0, "settle": 15.0},
}


def parse_int_list(text: str) -> list[int]:
    """ "1-5,8,10-12" -> [1, 2, 3, 4, 5, 8, 10, 11, 12]."""
    out: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        if "-" in part[1:]:
            a, b = part.split("-", 1)
            lo, hi = int(a), int(b)
            if hi < lo:
                raise ValueError(f"empty range {part!r}")
            out.extend(range(lo, hi + 1))
        else:
            out.append(int(part))
    if not out:
        raise ValueError(f"no integers in {text!r}")
    return sorted(set(out))


# ---- the work ----------------------------------------------------------------------------------------


def _row(engine: str, n: int, seed: int, summary: dict[str, Any], info: dict[str, Any], task: dict) -> dict:
    row = {c: float("nan") for c in COLUMNS}
    row.update({k: summary.get(k, float("nan")) for k in COLUMNS if k in summary})
    row.update(
        engine=engine,
        n=n,
        seed=seed,
        status="ok",
        periods=task["periods"],
        settle=task["settle"],
        dt=info.get("dt", task.get("dt")),
        wall_s=info.get("wall_s", float("nan")),
        steps=info.get("steps", ""),
        config=task["config_json"],
        git_rev=task["git_rev"],
    )
    return row


def run_points(task: dict[str, Any], report) -> list[dict[str, Any]]:  # noqa: ANN001
    """Worker: simulate ``task['points']`` [(n, seed), ...] on one engine; returns one row per point."""
    engine = task["engine"]
    config = engines.config_from_dict(engine, task["config"])
    points = [tuple(p) for p in task["points"]]
    scenes = [Scene(n=n, **task.get("scene", {})) for n, _ in points]
    t0 = time.perf_counter()
    try:
        trajs = engines.simulate(
            engine, scenes, config, periods=task["periods"], settle=task["settle"],
            seeds=[s for _, s in points], progress=report,
        )  # fmt: skip
    except SimulationError as exc:
        if len(points) == 1:
            row = _row(engine, points[0][0], points[0][1], {}, {"wall_s": time.perf_counter() - t0}, task)
            row["status"] = f"error: {exc}"
            return [row]
        # A batch failed: redo its systems one by one so only the failing one is lost.
        rows = []
        for p in points:
            rows += run_points({**task, "points": [p]}, lambda x: None)
        return rows
    batch_wall = time.perf_counter() - t0
    total_disks = sum(n for n, _ in points)
    rows = []
    save = {tuple(p) for p in task.get("save", [])}
    for (n, seed), traj in zip(points, trajs, strict=True):
        info = dict(traj.info)
        if len(points) > 1:  # share the batch's wall time by disk count, so rows compare across engines
            info["wall_s"] = batch_wall * n / total_disks
        rows.append(_row(engine, n, seed, observables.summary(traj), info, task))
        if (n, seed) in save:
            keep = traj.after(traj.t[-1] - SNAPSHOT_PERIODS * traj.scene.period)
            Path(task["traj_dir"]).mkdir(parents=True, exist_ok=True)
            keep.save(Path(task["traj_dir"]) / f"{engine}_N{n}_seed{seed}.npz")
    return rows


def point_chunks(engine: str, todo: list[tuple[int, int]], batch_disks: int, min_chunks: int = 1) -> list[list]:
    """Split (n, seed) points into tasks: the numpy engine batches up to ``batch_disks`` disks per task (at
    least ``min_chunks`` tasks, balanced by disk count); pymunk runs one point per task, largest first."""
    if engine == "dem":
        n_chunks = max(min_chunks, math.ceil(sum(n for n, _ in todo) / batch_disks))
        return balanced_chunks(todo, [n + 5 for n, _ in todo], n_chunks)
    return [[p] for p in sorted(todo, key=lambda p: -p[0])]


# ---- N_c ---------------------------------------------------------------------------------------------


def crossing(ns: np.ndarray, values: np.ndarray) -> tuple[float, int]:
    """Last + to - sign change of ``values`` (sorted by ``ns``), linearly interpolated; and the count of
    sign changes. NaN when the curve never turns negative after being positive."""
    ok = np.isfinite(values)
    ns, values = ns[ok], values[ok]
    sign = values > 0
    idx = np.nonzero(sign[:-1] & ~sign[1:])[0]
    changes = int(np.count_nonzero(sign[:-1] != sign[1:]))
    if idx.size == 0:
        return math.nan, changes
    i = idx[-1]
    v0, v1 = values[i], values[i + 1]
    return float(ns[i] + (ns[i + 1] - ns[i]) * v0 / (v0 - v1)), changes


def critical_n(df: pd.DataFrame, observable: str, n_boot: int = 2000, seed: int = 0) -> dict[str, Any]:
    """N_c from the seed-mean curve of ``observable`` and a 95 % bootstrap interval.

    Each bootstrap replica resamples the seeds at every N with replacement and adds to each run's value
    a normal deviate of its block-average standard error, so both the seed-to-seed spread and the
    within-run noise enter the interval.
    """
    df = df[(df["status"] == "ok") & np.isfinite(df[observable])]
    groups = [(n, g[observable].to_numpy(float), g[observable + "_err"].to_numpy(float)) for n, g in df.groupby("n")]
    if len(groups) < 2:
        return {"observable": observable, "N_c": math.nan, "ci_low": math.nan, "ci_high": math.nan,
                "sign_changes": 0, "boot_no_crossing": math.nan, "n_values": len(groups), "runs": len(df)}
    ns = np.array([g[0] for g in groups], float)
    point, changes = crossing(ns, np.array([g[1].mean() for g in groups]))
    rng = np.random.default_rng(seed)
    boots = np.empty(n_boot)
    for b in range(n_boot):
        curve = []
        for _, vals, errs in groups:
            pick = rng.integers(0, vals.size, vals.size)
            noise = rng.normal(size=vals.size) * np.nan_to_num(errs[pick], nan=0.0)
            curve.append((vals[pick] + noise).mean())
        boots[b] = crossing(ns, np.array(curve))[0]
    finite = boots[np.isfinite(boots)]
    lo, hi = (np.percentile(finite, [2.5, 97.5]) if finite.size else (math.nan, math.nan))
    return {
        "observable": observable, "N_c": point, "ci_low": float(lo), "ci_high": float(hi),
        "sign_changes": changes, "boot_no_crossing": float(1 - finite.size / n_boot),
        "n_values": len(groups), "runs": len(df),
    }  # fmt: skip


def summarise(out: Path, n_boot: int = 2000) -> pd.DataFrame:
    """Write ``nc_<engine>.csv`` for every engine in ``runs.csv`` and return the combined table."""
    df = pd.read_csv(out / "runs.csv")
    tables = []
    for engine, g in df.groupby("engine", sort=True):
        rows = [critical_n(g, obs, n_boot) for obs in ("f", "omega_l")]
        t = pd.DataFrame(rows)
        t.insert(0, "engine", engine)
        t["paper_N_c"] = PAPER_NC
        t.to_csv(out / f"nc_{engine}.csv", index=False)
        tables.append(t)
    return pd.concat(tables, ignore_index=True) if tables else pd.DataFrame()


def format_nc_table(table: pd.DataFrame) -> str:
    lines = [f"{'engine':8s} {'from':8s} {'N_c':>7s}   95% interval      sign changes   (paper: N_c = {PAPER_NC})"]
    for _, r in table.iterrows():
        nc = "none" if not np.isfinite(r["N_c"]) else f"{r['N_c']:.1f}"
        ci = "" if not np.isfinite(r["ci_low"]) else f"[{r['ci_low']:.1f}, {r['ci_high']:.1f}]"
        lines.append(f"{r['engine']:8s} {r['observable']:8s} {nc:>7s}   {ci:16s}  {int(r['sign_changes']):3d}")
    return "\n".join(lines)


# ---- command -----------------------------------------------------------------------------------------


def _settings_from_args(args: argparse.Namespace) -> dict[str, Any]:
    preset = PRESETS["full" if args.full else "quick"]
    ns = parse_int_list(args.n) if args.n else preset["n"]
    seeds = parse_int_list(args.seed_list) if args.seed_list else list(range(args.seeds or preset["seeds"]))
    periods = args.periods if args.periods is not None else preset["periods"]
    settle = args.settle if args.settle is not None else preset["settle"]
    for name, value in (("periods", periods), ("settle", settle)):
        if not math.isfinite(value) or value < (1 if name == "periods" else 0):
            raise ValueError(f"--{name} must be finite and >= {1 if name == 'periods' else 0}, got {value}")
    for n in ns:
        check_fits(Scene(n=n))  # fail before any work on an N that does not fit
    from .cli import parse_settings

    per_engine = {
        "dem": {"dt": args.dt_dem, "settings": parse_settings(args.set_dem)},
        "pymunk": {"dt": args.dt_pymunk, "settings": parse_settings(args.set_pymunk)},
    }
    chosen = {}
    for engine in args.engines:
        cfg = engines.make_config(engine, per_engine[engine]["settings"], dt=per_engine[engine]["dt"])
        chosen[engine] = cfg.to_dict()
    return {"study": "reversal", "n": ns, "seeds": seeds, "periods": periods, "settle": settle, "engines": chosen}


def cmd_reversal(args: argparse.Namespace) -> int:
    settings = _settings_from_args(args)
    out = Path(args.out)
    check_settings(out, settings)
    with provenance(out) as entry:
        table = ResultTable(out / "runs.csv", COLUMNS, KEY)
        done = table.done()
        tasks, weights = [], []
        for engine, cfg in settings["engines"].items():
            todo = [(n, s) for s in settings["seeds"] for n in settings["n"] if (engine, str(n), str(s)) not in done]
            if not todo:
                continue
            base = {
                "engine": engine, "periods": settings["periods"], "settle": settings["settle"],
                "config": cfg, "dt": cfg.get("dt"), "config_json": json.dumps(cfg, sort_keys=True),
                "git_rev": entry["git_rev"], "traj_dir": str(out / "traj"),
                "save": [(n, settings["seeds"][0]) for n in SNAPSHOT_N],
            }  # fmt: skip
            # Relative cost per step and disk, so the progress bar's ETA weighs the engines fairly.
            per_step = 1e-5 if engine == "dem" else 1.2e-4
            unit = (settings["periods"] + settings["settle"]) / cfg.get("dt", 1e-3) * per_step
            for chunk in point_chunks(engine, todo, args.batch_disks, min_chunks=args.jobs):
                tasks.append({**base, "points": chunk})
                weights.append(unit * sum(n + 5 for n, _ in chunk))
        n_runs = sum(len(t["points"]) for t in tasks)
        print(f"reversal study in {out}: {n_runs} runs to do, {len(done)} already done; jobs = {args.jobs}",
              file=sys.stderr)

        def on_done(task: dict, rows: list[dict]) -> None:
            for row in rows:
                table.append(row)

        run_tasks(tasks, run_points, on_done, jobs=args.jobs, weights=weights, label="reversal",
                  scheduler=getattr(args, "scheduler", None))
    summary = summarise(out, n_boot=args.n_boot)
    sys.stderr.flush()
    print(format_nc_table(summary), flush=True)
    print(f"tables in {out}; draw the figures with: swirl plot reversal {out}", file=sys.stderr)
    return 0


def add_sweep_options(p: argparse.ArgumentParser) -> None:
    """Options shared by the sweeps: engines, seeds, run length, engine settings, jobs, output."""
    p.add_argument("--engines", nargs="+", choices=("dem", "pymunk"), default=["dem", "pymunk"])
    p.add_argument("--seeds", type=int, default=None, help="number of seeds 0..K-1 (preset: quick 2, full 4)")
    p.add_argument("--seed-list", default=None, help="explicit seeds, e.g. 0,3,7 (overrides --seeds)")
    p.add_argument("--periods", type=float, default=None, help="measured drive periods per run")
    p.add_argument("--settle", type=float, default=None, help="unrecorded periods before measuring")
    p.add_argument("--dt-dem", type=float, default=None, help="time step of the numpy engine [s]")
    p.add_argument("--dt-pymunk", type=float, default=None, help="time step of the pymunk engine [s]")
    p.add_argument("--set-dem", action="append", default=[], metavar="KEY=VALUE", help="numpy engine setting")
    p.add_argument("--set-pymunk", action="append", default=[], metavar="KEY=VALUE", help="pymunk engine setting")
    p.add_argument("--jobs", type=int, default=2, help="worker processes (default 2, both cores)")
    p.add_argument("--batch-disks", type=int, default=1000,
                   help="numpy engine: at most this many disks per batched task (default 1000); smaller "
                   "batches lose less on interruption, larger ones run faster")
    p.add_argument("--n-boot", type=int, default=2000, help="bootstrap replicas for N_c intervals")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address tcp://host:port (optional extra)")


def register(sub: argparse._SubParsersAction, groups: dict[str, argparse._SubParsersAction]) -> None:
    p = groups["study"].add_parser(
        "reversal",
        help="f(N) and D(N) for both engines, N_c with a bootstrap interval (the main study)",
        description=__doc__ + "\nPresets: --quick (default; <= 5 min on 2 cores) and --full (every N, 4 seeds, "
        "50 periods). Explicit options override the preset. Rerunning the same command resumes.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--quick", action="store_true", help="quick preset (default)")
    mode.add_argument("--full", action="store_true", help="full preset: N = 1..42, 4 seeds, 50 periods")
    p.add_argument("--n", default=None, help="N values, e.g. 1-42 or 10,20,30-34 (default: the preset's)")
    p.add_argument("--out", default="studies/results/quick", help="output folder (default studies/results/quick)")
    add_sweep_options(p)
    p.set_defaults(func=cmd_reversal)

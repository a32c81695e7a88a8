"""``swirl study ablation``: which ingredient of the contact model does the reversal need?

Each *variant* changes one thing at the paper's set-up (Scene defaults) and is run on both engines for N
across the transition:

    baseline            the paper's parameters
    no_wall_friction    mu_wall = 0, mu_disk = 0.5
    no_disk_friction    mu_disk = 0, mu_wall = 0.5
    no_friction         mu_disk = mu_wall = 0
    mu=<x>              both frictions = x (x in [0, 1])
    e=<x>               disk-disk normal restitution x (0.1 ... 0.95), set through gamma_N (Scene.gamma_n,
                        e = exp(-gamma_N t_c / 2)); pymunk takes its elasticities from the same Scene, so
                        both engines see the same e (the disk-wall e follows from the same gamma_N)
    sphere_inertia      I = 2/5 m r^2 instead of the disk's 1/2 m r^2
    clipped_force       reference engine only: the normal force clipped at 0 (DemConfig.clip_attraction)

Output folder (default studies/results/ablation):

    settings.json, provenance.json   as for every study (a rerun with the same settings resumes)
    runs.csv          one row per (variant, engine, N, seed): the reversal study's columns + variant, param,
                      value (the varied quantity and its value)
    summary.csv       per (variant, engine): N_c from f with a 95 % bootstrap interval; the most negative
                      seed-mean f (f_min +- f_min_err, at n_at_f_min); ``reverses`` = f_min is below zero by
                      more than 2 error bars; f at the smallest and largest N; and the mean change of f
                      against the baseline over the same (N, seed) points with its standard error

Units: angular velocities rad/s (positive counterclockwise), times s.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from reference_dem import Scene
from reference_dem.placement import check_fits

from . import engines
from .executor import run_tasks
from .reversal import COLUMNS, KEY, critical_n, parse_int_list, point_chunks, run_points
from .table import ResultTable, check_settings, provenance

# ---- the generic grid machinery (shared with studies.phase) -------------------------------------------


def gamma_for_restitution(e: float, kind: str = "disk", scene: Scene | None = None) -> float:
    """gamma_N [1/s] that gives the linear spring-dashpot restitution ``e`` for a ``kind`` contact.

    From e = exp(-gamma t_c / 2), t_c = pi / sqrt(w0^2 - gamma^2/4): gamma = 2 b w0 / sqrt(1 + b^2) with
    b = -ln(e) / pi and w0^2 = Y / m_eff.
    """
    if not 0.0 < e <= 1.0:
        raise ValueError(f"restitution must be in (0, 1], got {e!r}")
    scene = scene or Scene()
    w0 = math.sqrt(scene.stiffness / scene.m_eff(kind))
    b = -math.log(e) / math.pi
    return 2.0 * b * w0 / math.sqrt(1.0 + b * b)


def cell(tags: dict[str, Any], scene: dict[str, Any] | None = None, dem: dict[str, Any] | None = None,
         engines_: Sequence[str] = ("dem", "pymunk")) -> dict[str, Any]:
    """One point of a study's parameter grid: its tags (table columns), Scene overrides, engine limits."""
    return {"tags": dict(tags), "scene": dict(scene or {}), "dem": dict(dem or {}), "engines": list(engines_)}


def run_tagged(task: dict[str, Any], report) -> list[dict[str, Any]]:  # noqa: ANN001
    """Worker: :func:`studies.reversal.run_points` plus the cell's tag columns on every row."""
    rows = run_points(task, report)
    for row in rows:
        row.update(task["tags"])
    return rows


def base_configs(args: argparse.Namespace) -> dict[str, dict[str, Any]]:
    from .cli import parse_settings

    return {
        "dem": engines.make_config("dem", parse_settings(args.set_dem), dt=args.dt_dem).to_dict(),
        "pymunk": engines.make_config("pymunk", parse_settings(args.set_pymunk), dt=args.dt_pymunk).to_dict(),
    }


#: Settings that only add rows to a table (not checked against settings.json; recorded in provenance.json).
GROWABLE = ("n", "seeds")


def run_grid(
    out: Path,
    settings: dict[str, Any],
    cells: Sequence[dict[str, Any]],
    tag_columns: Sequence[str],
    key_tags: Sequence[str],
    *,
    engine_names: Sequence[str],
    jobs: int,
    scheduler: str | None,
    batch_disks: int,
    label: str,
) -> ResultTable:
    """Run every (cell, engine, N, seed) not yet in ``out/runs.csv``; rows are appended as tasks finish.

    ``settings`` must hold ``n``, ``seeds``, ``periods``, ``settle`` and ``configs`` (engine -> config
    dict); all but the N values and seeds (which only add rows) are checked against ``out/settings.json``,
    so a folder never mixes runs of different length or engine settings. Engine, cell, N and seed selection
    are not part of the check: a subset first and more rows later fill the same table (each invocation's N
    values and seeds are recorded in provenance.json).
    """
    check_settings(out, {k: v for k, v in settings.items() if k not in GROWABLE})
    with provenance(out, n=settings["n"], seeds=settings["seeds"]) as entry:
        table = ResultTable(out / "runs.csv", list(tag_columns) + COLUMNS, list(key_tags) + KEY)
        done = table.done()
        tasks, weights = [], []
        for c in cells:
            for engine in engine_names:
                if engine not in c["engines"]:
                    continue
                cfg = dict(settings["configs"][engine])
                if engine == "dem":
                    cfg.update(c["dem"])
                seeds = settings["seeds"][engine] if isinstance(settings["seeds"], dict) else settings["seeds"]
                todo = []
                for s in seeds:
                    for n in settings["n"]:
                        row = {**c["tags"], "engine": engine, "n": n, "seed": s}
                        if table.key_of(row) not in done:
                            todo.append((n, s))
                if not todo:
                    continue
                check_fits(Scene(n=max(n for n, _ in todo), **c["scene"]))  # fail early on a bad cell
                base = {
                    "engine": engine, "periods": settings["periods"], "settle": settings["settle"],
                    "config": cfg, "dt": cfg.get("dt"), "config_json": json.dumps(cfg, sort_keys=True),
                    "git_rev": entry["git_rev"], "traj_dir": str(out / "traj"), "save": [], "scene": c["scene"],
                    "tags": c["tags"],
                }  # fmt: skip
                freq = c["scene"].get("frequency", Scene().frequency)
                sim_s = (settings["periods"] + settings["settle"]) / freq
                unit = sim_s / cfg.get("dt", 1e-3) * (1e-5 if engine == "dem" else 1.2e-4)
                for chunk in point_chunks(engine, todo, batch_disks):
                    tasks.append({**base, "points": chunk})
                    weights.append(unit * sum(n + 5 for n, _ in chunk))
        # Largest first, so the pool's last tasks are short ones.
        order = sorted(range(len(tasks)), key=lambda k: -weights[k])
        tasks, weights = [tasks[k] for k in order], [weights[k] for k in order]
        n_runs = sum(len(t["points"]) for t in tasks)
        print(f"{label} study in {out}: {n_runs} runs to do in {len(tasks)} tasks, {len(done)} already done; "
              f"jobs = {jobs}" + (f", scheduler {scheduler}" if scheduler else ""), file=sys.stderr)

        def on_done(task: dict, rows: list[dict]) -> None:
            for row in rows:
                table.append(row)

        entry["runs"] = n_runs
        run_tasks(tasks, run_tagged, on_done, jobs=jobs, weights=weights, label=label, scheduler=scheduler)
    return table


def paired_change(df: pd.DataFrame, ref: pd.DataFrame, column: str = "f") -> tuple[float, float, int]:
    """Mean of ``column`` minus its value in ``ref`` at the same (N, seed), its standard error, the count."""
    a = df.set_index(["n", "seed"])[column]
    b = ref.set_index(["n", "seed"])[column]
    common = a.index.intersection(b.index)
    if len(common) == 0:
        return math.nan, math.nan, 0
    d = (a.loc[common] - b.loc[common]).to_numpy(float)
    d = d[np.isfinite(d)]
    if d.size == 0:
        return math.nan, math.nan, 0
    err = d.std(ddof=1) / math.sqrt(d.size) if d.size > 1 else math.nan
    return float(d.mean()), float(err), int(d.size)


def add_grid_options(p: argparse.ArgumentParser, default_out: str) -> None:
    p.add_argument("--n", default=None, help="N values, e.g. 20,26,30-34 (default: the preset's)")
    p.add_argument("--seeds", type=int, default=None, help="numpy engine: seeds 0..K-1 (default: the preset's)")
    p.add_argument("--seeds-pymunk", type=int, default=None,
                   help="pymunk engine (about 5x cheaper per run here): seeds 0..K-1 (default: the preset's)")
    p.add_argument("--periods", type=float, default=None, help="measured drive periods per run")
    p.add_argument("--settle", type=float, default=None, help="unrecorded periods before measuring")
    p.add_argument("--engines", nargs="+", choices=("dem", "pymunk"), default=["dem", "pymunk"],
                   help="engines to run now (not part of the settings: run one, then the other, same folder)")
    p.add_argument("--only", default=None,
                   help="comma-separated cell names to run now (default all; not part of the settings)")
    p.add_argument("--dt-dem", type=float, default=None, help="time step of the numpy engine [s]")
    p.add_argument("--dt-pymunk", type=float, default=None, help="time step of the pymunk engine [s]")
    p.add_argument("--set-dem", action="append", default=[], metavar="KEY=VALUE", help="numpy engine setting")
    p.add_argument("--set-pymunk", action="append", default=[], metavar="KEY=VALUE", help="pymunk engine setting")
    p.add_argument("--jobs", type=int, default=2, help="worker processes (default 2, both cores)")
    p.add_argument("--batch-disks", type=int, default=400,
                   help="numpy engine: at most about this many disks per batched task (default 400)")
    p.add_argument("--n-boot", type=int, default=1000, help="bootstrap replicas for N_c intervals")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address tcp://host:port (optional extra)")
    p.add_argument("--summary-only", action="store_true", help="only recompute the summary from runs.csv")
    p.add_argument("--out", default=default_out, help=f"output folder (default {default_out})")


def grid_settings(args: argparse.Namespace, preset: dict[str, Any], study: str, extra: dict[str, Any]) -> dict:
    ns = parse_int_list(args.n) if args.n else preset["n"]
    seeds = {
        "dem": list(range(args.seeds if args.seeds is not None else preset["seeds"])),
        "pymunk": list(range(args.seeds_pymunk if args.seeds_pymunk is not None else preset["seeds_pymunk"])),
    }
    periods = args.periods if args.periods is not None else preset["periods"]
    settle = args.settle if args.settle is not None else preset["settle"]
    if not seeds["dem"] or not seeds["pymunk"]:
        raise ValueError("--seeds must be >= 1")
    for name, value in (("periods", periods), ("settle", settle)):
        if not math.isfinite(value) or value < (1 if name == "periods" else 0):
            raise ValueError(f"--{name} must be finite and >= {1 if name == 'periods' else 0}, got {value}")
    return {"study": study, "n": ns, "seeds": seeds, "periods": periods, "settle": settle,
            "configs": base_configs(args), **extra}


def select_cells(cells: Sequence[dict[str, Any]], only: str | None, name_tag: str) -> list[dict[str, Any]]:
    if not only:
        return list(cells)
    wanted = [w.strip() for w in only.split(",") if w.strip()]
    names = [str(c["tags"][name_tag]) for c in cells]
    unknown = sorted(set(wanted) - set(names))
    if unknown:
        raise ValueError(f"unknown cell(s) {unknown}; choose from {names}")
    return [c for c, nm in zip(cells, names, strict=True) if nm in wanted]


# ---- the ablation ------------------------------------------------------------------------------------

MU_SCAN = (0.0, 0.1, 0.25, 0.5, 1.0)
RESTITUTION_SCAN = (0.1, 0.4, 0.664, 0.95)

PRESETS: dict[str, dict[str, Any]] = {
    # The committed run (reduced for a shared 2-core machine; see studies/results/ablation/README.md).
    "reduced": {"n": [20, 26, 30, 32, 34, 37, 40], "seeds": 1, "seeds_pymunk": 3, "periods": 8.0,
                "settle": 4.0},
    # What a full ablation would be.
    "full": {"n": sorted(list(range(16, 43, 2)) + [31, 33]), "seeds": 4, "seeds_pymunk": 8,
             "periods": 40.0, "settle": 10.0},
}


def ablation_cells() -> list[dict[str, Any]]:
    paper = Scene()
    cells = [
        cell({"variant": "baseline", "param": "paper", "value": 0.0}),
        cell({"variant": "no_wall_friction", "param": "mu_wall", "value": 0.0}, {"mu_wall": 0.0}),
        cell({"variant": "no_disk_friction", "param": "mu_disk", "value": 0.0}, {"mu_disk": 0.0}),
    ]
    for mu in MU_SCAN:
        if mu == paper.mu_disk == paper.mu_wall:
            continue  # the baseline
        name = "no_friction" if mu == 0.0 else f"mu={mu:g}"
        cells.append(cell({"variant": name, "param": "mu", "value": mu}, {"mu_disk": mu, "mu_wall": mu}))
    for e in RESTITUTION_SCAN:
        if abs(e - paper.restitution_disk) < 0.005:
            continue
        cells.append(cell({"variant": f"e={e:g}", "param": "restitution", "value": e},
                          {"gamma_n": round(gamma_for_restitution(e), 3)}))
    cells.append(cell({"variant": "sphere_inertia", "param": "inertia_factor", "value": 0.4}, {"inertia_factor": 0.4}))
    cells.append(cell({"variant": "clipped_force", "param": "clip_attraction", "value": 1.0}, None,
                      {"clip_attraction": True}, ("dem",)))
    return cells


ABLATION_TAGS = ["variant", "param", "value"]


def ablation_summary(out: Path, n_boot: int = 1000) -> pd.DataFrame:
    """Write and return ``summary.csv`` (see the module docstring)."""
    from .plots import seed_means

    df = pd.read_csv(out / "runs.csv")
    df = df[df["status"] == "ok"]
    rows = []
    for (variant, engine), g in df.groupby(["variant", "engine"], sort=False):
        nc = critical_n(g, "f", n_boot=n_boot)
        ref = df[(df["variant"] == "baseline") & (df["engine"] == engine)]
        d, d_err, d_count = paired_change(g, ref)
        by_n = g.groupby("n")["f"].mean()
        m = seed_means(g, "f").set_index("n")
        n_low = int(m["mean"].idxmin())
        scene = Scene(**_scene_of(variant))
        rows.append({
            "variant": variant, "engine": engine, "param": g["param"].iloc[0], "value": g["value"].iloc[0],
            "e_disk": scene.restitution_disk, "e_wall": scene.restitution_wall,
            "N_c": nc["N_c"], "ci_low": nc["ci_low"], "ci_high": nc["ci_high"],
            "sign_changes": nc["sign_changes"], "boot_no_crossing": nc["boot_no_crossing"],
            "f_min": m.loc[n_low, "mean"], "f_min_err": m.loc[n_low, "err"], "n_at_f_min": n_low,
            "reverses": bool(m.loc[n_low, "mean"] + 2 * m.loc[n_low, "err"] < 0),
            "n_min": int(by_n.index.min()), "f_at_n_min": by_n.iloc[0],
            "n_max": int(by_n.index.max()), "f_at_n_max": by_n.iloc[-1],
            "df_vs_baseline": d, "df_err": d_err, "paired_points": d_count, "runs": len(g),
        })  # fmt: skip
    table = pd.DataFrame(rows)
    order = {c["tags"]["variant"]: k for k, c in enumerate(ablation_cells())}
    if not table.empty:
        table = table.sort_values(["variant", "engine"], key=lambda col: col.map(order) if col.name == "variant"
                                  else col, kind="stable").reset_index(drop=True)
    table.to_csv(out / "summary.csv", index=False)
    return table


def _scene_of(variant: str) -> dict[str, Any]:
    for c in ablation_cells():
        if c["tags"]["variant"] == variant:
            return c["scene"]
    return {}


def format_summary(t: pd.DataFrame) -> str:
    lines = [f"{'variant':18s} {'engine':7s} {'N_c':>6s}  95% interval    f(N_min)  min f (at N)        "
             "df vs baseline"]
    for _, r in t.iterrows():
        nc = "none" if not np.isfinite(r["N_c"]) else f"{r['N_c']:.1f}"
        ci = "" if not np.isfinite(r["ci_low"]) else f"[{r['ci_low']:.1f}, {r['ci_high']:.1f}]"
        dd = "" if not np.isfinite(r["df_vs_baseline"]) else f"{r['df_vs_baseline']:+.2f} +- {r['df_err']:.2f}"
        fmin = f"{r['f_min']:+.2f} +- {r['f_min_err']:.2f} ({int(r['n_at_f_min'])})"
        lines.append(f"{r['variant']:18s} {r['engine']:7s} {nc:>6s}  {ci:14s} {r['f_at_n_min']:+8.2f}  "
                     f"{fmin:19s} {dd}")
    return "\n".join(lines)


def cmd_ablation(args: argparse.Namespace) -> int:
    out = Path(args.out)
    if not args.summary_only:
        preset = PRESETS["full" if args.full else "reduced"]
        cells = ablation_cells()
        settings = grid_settings(args, preset, "ablation", {"cells": cells})
        run_grid(out, settings, select_cells(cells, args.only, "variant"), ABLATION_TAGS, ["variant"],
                 engine_names=args.engines, jobs=args.jobs, scheduler=args.scheduler,
                 batch_disks=args.batch_disks, label="ablation")
    table = ablation_summary(out, n_boot=args.n_boot)
    print(format_summary(table), flush=True)
    print(f"tables in {out}; draw the figures with: swirl plot ablation {out}", file=sys.stderr)
    return 0


def register_ablation(groups: dict[str, argparse._SubParsersAction]) -> None:
    p = groups["study"].add_parser(
        "ablation",
        help="switch contact-model ingredients off one at a time: does N_c move, does the reversal vanish?",
        description=__doc__ + "\nPresets: --reduced (default; the committed run) and --full. Explicit options "
        "override the preset. Rerunning the same command resumes.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--reduced", action="store_true", help="reduced preset (default): 7 N, 1 seed, 8 periods")
    mode.add_argument("--full", action="store_true", help="full preset: 16 N, 4 seeds, 40 periods")
    add_grid_options(p, "studies/results/ablation")
    p.set_defaults(func=cmd_ablation)

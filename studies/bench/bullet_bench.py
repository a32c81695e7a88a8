"""``swirl bench bullet``: the Bullet engine's time step and solver iterations, measured. CGS units.

Sections (``--only stability,dt,iterations,solver``; all by default), each on the paper's dish at N = 37:

* stability: the largest stable dt: seeds 0, 1 for 5 + 10 periods at dt up to the config's travel guard
  (``BulletConfig.dt_limit``); each run ``ok`` or the engine's guard message (deep overlap, escape);
* dt: work-precision, f against dt (4 seeds, 10 + 20 periods), with the seed-to-seed error, against the finest
  dt as the reference (``z`` = difference / combined standard error), and the CPU cost per step (process time);
* iterations: f against ``BulletConfig.iterations`` (sequential-impulse sweeps a step) at the default dt,
  against the most iterations as the reference;
* solver: is f's dependence on dt the solver's? f at a coarse and at the default dt with more iterations and with
  Bullet's positional correction (``BulletConfig.erp`` = 0.2), and the overlaps the pack carries (mean overlap
  of the touching pairs and the deepest one over the recorded frames [cm]; also in the iterations section):
  with erp = 0 an overlap made in a step is never pushed out.

``--seeds K`` runs seeds 0..K-1 in the dt, iterations and solver sections (default 4). Writes
studies/results/bench/bullet/bench_bullet_<section>.csv and bench_bullet_<section>_runs.csv (stability: its
runs), and bench_bullet.md (all sections) or bench_bullet_<sections>.md (command, git revision, machine load).
"""

from __future__ import annotations

import argparse
import math
import time
import warnings
from pathlib import Path

import pandas as pd

from reference_dem import Scene
from reference_dem import observables as obs
from reference_dem.atomic import save_csv
from reference_dem.errors import SimulationError
from studies import engines
from studies.bench.common import bench_folder, machine_note, out_help, table, write_keeping_notes
from studies.executor import run_tasks
from studies.options import JOBS, out_folder
from studies.options import SEEDS as SEEDS_OPTION
from studies.table import git_revision

COMMAND = "bullet"
HELP = "Bullet engine: largest stable dt, f against dt and against solver iterations (N = 37)"

N = 37
STABILITY_DTS = (1e-3, 2e-3, 3e-3, 4e-3, 5e-3)
STABILITY_SEEDS, STABILITY_SETTLE, STABILITY_PERIODS = (0, 1), 5.0, 10.0
DTS = (2e-4, 5e-4, 1e-3, 2e-3)
ITERATIONS = (5, 10, 25, 50, 100)
#: The solver section's (dt, iterations, erp): the coarse dt 1e-3 s (f 0.2 rad/s above the default dt's) with 50
#: and 200 iterations, each with erp 0 and 0.2, and the default dt with 0.2.
SOLVER = ((1e-3, 50, 0.0), (1e-3, 200, 0.0), (1e-3, 50, 0.2), (1e-3, 200, 0.2), (2e-4, 50, 0.2))
SEEDS = 4
SETTLE, PERIODS = 10.0, 20.0
SECTIONS = ("stability", "dt", "iterations", "solver")


def overlaps(pos, radius: float) -> tuple[float, float]:
    """Mean overlap of the touching disk pairs over all frames and the deepest one [cm]; ``pos`` (frames, N, 2)
    [cm], disks of ``radius`` [cm]."""
    import numpy as np

    d = np.linalg.norm(pos[:, :, None, :2] - pos[:, None, :, :2], axis=-1)
    i, j = np.triu_indices(pos.shape[1], 1)
    depth = 2.0 * radius - d[:, i, j]
    touching = depth[depth > 0]
    return (float(touching.mean()) if touching.size else 0.0), float(max(depth.max(), 0.0))


def _worker(task, progress):
    section, dt, iterations, erp, seed = task
    e = engines.get("bullet")
    settle, periods = (STABILITY_SETTLE, STABILITY_PERIODS) if section == "stability" else (SETTLE, PERIODS)
    cfg = e.make_config(dt=dt, iterations=iterations, erp=erp)
    guard = "allowed" if cfg.dt <= cfg.dt_limit(Scene(n=N)) else "refused"
    cfg = cfg.replace(force=guard == "refused")  # past the guard on purpose: where it stands and why
    row = {"section": section, "n": N, "dt": cfg.dt, "iterations": cfg.iterations, "seed": seed, "guard": guard}
    if section == "solver":
        row["erp"] = cfg.erp
    c0 = time.process_time()
    warnings.simplefilter("ignore", RuntimeWarning)  # force=True warns by design
    try:
        tr = e.simulate_one(Scene(n=N), cfg, periods=periods, settle=settle, seed=seed, fields=("vel",))
    except SimulationError as exc:  # a result here: where the engine stops
        row.update(status="guard", reason=str(exc).splitlines()[0], f=math.nan, cpu_s=time.process_time() - c0)
    else:
        cpu = time.process_time() - c0
        row.update(status="ok", reason="", f=obs.f(tr).value, omega_l=obs.omega_l(tr).value,
                   cpu_s=cpu,
                   steps=tr.info["steps"], cpu_us_per_step=1e6 * cpu / tr.info["steps"])
        if section in ("iterations", "solver"):
            row["overlap_mean_cm"], row["overlap_max_cm"] = overlaps(tr.pos, Scene().disk_radius)
    progress(1.0)
    return [row]


def _summary(runs: pd.DataFrame, key, ref_value) -> pd.DataFrame:
    """Seed means of f per ``key`` value (a column, or a list of columns with ``ref_value`` a tuple) against the
    ``ref_value`` row (finest dt / most iterations / the default config); means of the other numbers."""
    keys = [key] if isinstance(key, str) else list(key)
    ok = runs[runs.status == "ok"]
    ref = ok[(ok[keys] == pd.Series(ref_value if keys != [key] else [ref_value], index=keys)).all(axis=1)]
    out = []
    for value, g in ok.groupby(keys):
        value = value if len(keys) > 1 else value[0]
        sig = math.hypot(g.f.std(ddof=1) / math.sqrt(len(g)), ref.f.std(ddof=1) / math.sqrt(len(ref)))
        row = dict(zip(keys, value, strict=True)) if len(keys) > 1 else {key: value}
        row.update({"n": N, "seeds": len(g), "f": g.f.mean(), "f_err": g.f.std(ddof=1) / math.sqrt(len(g)),
                    "f_minus_ref": g.f.mean() - ref.f.mean(),
                    "z": (g.f.mean() - ref.f.mean()) / sig if sig > 0 and value != ref_value else 0.0,
                    "cpu_us_per_step": g.cpu_us_per_step.median(),
                    "cpu_s_per_sim_s": g.cpu_s.median() / ((SETTLE + PERIODS) * Scene().period)})
        for c in ("overlap_mean_cm", "overlap_max_cm"):
            if c in g and g[c].notna().any():
                row[c] = g[c].mean()
        out.append(row)
    return pd.DataFrame(out)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--only", default=None, help=f"comma list of {', '.join(SECTIONS)} (default all)")
    p.add_argument("--jobs", type=JOBS, default=1, help=f"processes, {JOBS.describe()} (default 1)")
    p.add_argument("--seeds", type=SEEDS_OPTION, default=SEEDS,
                   help=f"seeds 0..K-1 of the dt, iterations and solver sections, {SEEDS_OPTION.describe()} "
                   f"(default {SEEDS})")
    p.add_argument("--out", type=out_folder, default=str(bench_folder("bullet")), help=out_help("bullet"))


def run(args: argparse.Namespace) -> int:
    from swirl_bullet.config import BulletConfig
    from swirl_bullet.engine import pybullet

    only = {x.strip() for x in args.only.split(",") if x.strip()} if args.only is not None else set(SECTIONS)
    if not only or only - set(SECTIONS):
        raise ValueError(f"--only: {args.only!r}; choose a comma list from {','.join(SECTIONS)}")
    pybullet()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    d = BulletConfig()
    seeds = range(args.seeds)
    tasks = []
    if "stability" in only:
        tasks += [("stability", dt, d.iterations, d.erp, s) for dt in STABILITY_DTS for s in STABILITY_SEEDS]
    if "dt" in only:
        tasks += [("dt", dt, d.iterations, d.erp, s) for dt in DTS for s in seeds]
    if "iterations" in only:
        tasks += [("iterations", d.dt, it, d.erp, s) for it in ITERATIONS for s in seeds]
    if "solver" in only:
        tasks += [("solver", dt, it, erp, s) for dt, it, erp in SOLVER for s in seeds]
    rows: list[dict] = []
    weights = [(STABILITY_PERIODS if t[0] == "stability" else PERIODS) * (t[2] / 50 + 0.5) / t[1] for t in tasks]
    run_tasks(tasks, _worker, lambda _t, r: rows.extend(r), jobs=args.jobs, weights=weights, label="bench bullet")
    runs = pd.DataFrame(rows).sort_values(["section", "dt", "iterations", "seed"])
    cmd = (f"swirl bench bullet --only {','.join(s for s in SECTIONS if s in only)} --jobs {args.jobs}"
           + (f" --seeds {args.seeds}" if args.seeds != SEEDS else ""))
    parts = [f"# swirl bench bullet\n\nCommand: `{cmd}`; git revision {git_revision()}; {machine_note()}.\n"]
    if "stability" in only:
        df = runs[runs.section == "stability"][["dt", "seed", "guard", "status", "reason", "f"]]
        save_csv(df, out / "bench_bullet_stability.csv", index=False)
        parts.append(f"## Stability: N = {N}, {STABILITY_SETTLE:g} + {STABILITY_PERIODS:g} periods, "
                     f"{d.iterations} iterations\n\n" + table(df, 4))
    for section, key, ref in (("dt", "dt", min(DTS)), ("iterations", "iterations", max(ITERATIONS))):
        if section in only:
            sub = runs[runs.section == section]
            df = _summary(sub, key, ref)
            save_csv(df, out / f"bench_bullet_{section}.csv", index=False)
            save_csv(sub, out / f"bench_bullet_{section}_runs.csv", index=False)
            fixed = f"{d.iterations} iterations" if key == "dt" else f"dt = {d.dt:g} s"
            parts.append(f"## f against {key} (N = {N}, {args.seeds} seeds, {SETTLE:g} + {PERIODS:g} periods, "
                         f"{fixed}; reference {key} = {ref:g}; CPU time of the worker process)\n\n" + table(df, 4))
    if "solver" in only:
        sub = runs[runs.section == "solver"]
        df = _summary(sub, ["dt", "iterations", "erp"], SOLVER[0])
        save_csv(df, out / "bench_bullet_solver.csv", index=False)
        save_csv(sub, out / "bench_bullet_solver_runs.csv", index=False)
        parts.append(f"## f against the solver's iterations and ERP at two dt (N = {N}, {args.seeds} seeds, "
                     f"{SETTLE:g} + {PERIODS:g} periods; reference dt = {SOLVER[0][0]:g} s, {SOLVER[0][1]} "
                     f"iterations, erp {SOLVER[0][2]:g}; overlaps [cm]: mean of "
                     "the touching pairs and the deepest, over the recorded frames)\n\n" + table(df, 4))
    text = "\n\n".join(parts)
    print(text)
    name = "bench_bullet.md" if only == set(SECTIONS) else f"bench_bullet_{'_'.join(sorted(only))}.md"
    write_keeping_notes(out / name, text)
    return 0

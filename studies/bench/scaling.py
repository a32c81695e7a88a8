"""Cost in the paper's dish for the study engines, and the soft-disk engine's batched throughput. CGS units.

* paper dish (R = 4.5 cm), N = 1...42: time per step and per simulated second of one system alone, each
  default study engine at its default config and its cost baseline (pymunk's "straightforward" set-up);
* reference batched ensembles: system-steps per second against batch size B (systems cycling through
  N = 1..42), and the N = 1..42 ensemble's microseconds per system-step (``swirl bench dem speed``).

Cost against N beyond the paper's dish (N = 42 ... 10^4, every engine, with set-up, teardown and the plain
loops) is ``studies/bench/scaling_engines.py`` (``--only engines``); the larger dishes once timed here (to
N = 2000, numpy era) are left to it.

Medians of repeats in one process; the timings are process CPU time (single-threaded: the wall time on
an idle core), with the wall time alongside (``wall_us_per_step``), since the machine is shared.
``swirl bench scaling --only paper`` runs it (writes bench_scaling_n.csv, bench_scaling_batch.csv,
bench_scaling_ensemble.csv, bench_scaling.png, bench_scaling.md), ``--only engines`` the table against N, no
``--only`` both; every run goes through studies.engines, the configs per engine are data (``paper_cases``).
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from reference_dem import Scene, initial_state
from reference_dem.atomic import save_csv, save_figure
from studies import engines

from .common import command, machine_note, output, table, write_keeping_notes
from .workprecision import family

PAPER_NS = (1, 2, 5, 10, 15, 20, 26, 32, 37, 42)


#: The engine whose batched throughput is measured (the reference engine; its target: <= 10 us/system-step).
BATCHED_ENGINE = next(n for n in engines.DEFAULT_STUDY_ENGINES if engines.get(n).batched)


def paper_cases() -> list[tuple[str, str, object]]:
    """(engine, label, config) timed in the paper dish: each study engine's default, and its cost baseline."""
    out = []
    for name in engines.DEFAULT_STUDY_ENGINES:
        e = engines.get(name)
        out.append((name, "default", e.default_config()))
        if family(name).cost_baseline is not None:
            out.append((name, "straightforward", family(name).cost_baseline))
    return out


def _time_run(engine: str, scenes, cfg, steps: int, settle_steps: int, repeats: int, seed=0) -> list[float]:  # noqa: ANN001
    """Wall seconds per step of ``steps`` steps after ``settle_steps`` (the settling is timed apart and
    subtracted: two runs per repeat would double the cost, so settle + measure is timed as one run and
    the settle part measured once)."""
    dt = cfg.dt
    period = (scenes[0] if isinstance(scenes, list) else scenes).period
    out, walls = [], []
    e = engines.get(engine)
    # place once, outside the timing (FIRE relaxation / lattice placement is a one-off cost)
    scenes = list(scenes) if isinstance(scenes, list) else [scenes]
    seeds = seed if isinstance(seed, list) else [seed] * len(scenes)
    init = [dict(zip(("pos", "vel"), initial_state(s, k), strict=True)) for s, k in zip(scenes, seeds, strict=True)]
    if family(engine).short_runs:  # warm-up
        e.simulate(scenes, cfg, periods=min(10, steps) * dt / period, seeds=seeds, initial=init, fields=())
    for _rep in range(repeats):
        c0, t0 = time.process_time(), time.perf_counter()
        e.simulate(scenes, cfg, periods=steps * dt / period, settle=settle_steps * dt / period, seeds=seeds,
                   initial=init, fields=())
        out.append((time.process_time() - c0) / (steps + settle_steps))
        walls.append((time.perf_counter() - t0) / (steps + settle_steps))
    _time_run.last_wall = walls
    return out


def per_step(engine: str, scene: Scene, cfg, sim_seconds: float, repeats: int) -> dict:
    steps = max(50, int(round(sim_seconds / cfg.dt)))
    ts = _time_run(engine, scene, cfg, steps, 0, repeats)
    med = statistics.median(ts)
    walls = _time_run.last_wall
    return {"us_per_step": med * 1e6, "us_min": min(ts) * 1e6, "us_max": max(ts) * 1e6,
            "s_per_sim_s": med / cfg.dt, "wall_us_per_step": statistics.median(walls) * 1e6,
            "steps": steps, "repeats": repeats}


def paper_dish(repeats: int = 3, ns=PAPER_NS, sim_seconds: float = 0.2) -> pd.DataFrame:
    rows = []
    for n in ns:
        for engine, label, cfg in paper_cases():
            r = per_step(engine, Scene(n=n), cfg, sim_seconds, repeats)
            rows.append({"dish": "paper", "engine": engine, "config": label, "n": n, "dish_radius": 4.5,
                         "dt": cfg.dt, **r})
    return pd.DataFrame(rows)


def batched(batch_sizes=(1, 2, 4, 8, 16, 42, 84, 168), repeats: int = 3, steps: int = 1000) -> pd.DataFrame:
    """System-steps/s of the reference engine for B systems whose N cycle through a fixed shuffle of 1..42."""
    order = np.random.default_rng(0).permutation(np.arange(1, 43))
    cfg = engines.get(BATCHED_ENGINE).default_config()
    rows = []
    for b in batch_sizes:
        ns = [int(order[k % 42]) for k in range(b)] if b != 42 else list(range(1, 43))
        scenes = [Scene(n=n) for n in ns]
        ts = _time_run(BATCHED_ENGINE, scenes, cfg, steps, 0, repeats, seed=list(range(b)))
        med = statistics.median(ts)
        wall = statistics.median(_time_run.last_wall)
        rows.append({"batch": b, "mean_n": float(np.mean(ns)), "disks": int(sum(ns)),
                     "us_per_step": med * 1e6, "us_per_system_step": med / b * 1e6,
                     "us_per_disk_step": med / sum(ns) * 1e6, "system_steps_per_s": b / med,
                     "us_min": min(ts) * 1e6, "us_max": max(ts) * 1e6, "wall_us_per_step": wall * 1e6,
                     "steps": steps, "repeats": repeats})
    return pd.DataFrame(rows)


def cmd_engines(args: argparse.Namespace) -> int:
    """bench_scaling_engines.{csv,md,png}: every registered engine to N = 10^4 (studies/bench/scaling_engines.py)."""
    from studies.table import git_revision

    from . import scaling_engines as se

    out, prefix = output(args.out, "bench_scaling_engines", args.quick)
    t0 = time.perf_counter()
    load0 = machine_note()
    names = se.engine_names()
    missing = [n for n in engines.names() if n not in names]
    only = getattr(args, "engines", None)
    kept = pd.DataFrame()
    if only:  # re-measure these, keep the other engines' rows (with the revision each was made at)
        chosen = list(only)
        bad = [n for n in chosen if n not in names]
        if bad:
            raise ValueError(f"--engines {','.join(only)}: {', '.join(bad)} not available here; choose from "
                             f"{', '.join(names)}")
        if (out / f"{prefix}.csv").exists():
            old = pd.read_csv(out / f"{prefix}.csv")
            kept = old[~old.engine.isin(chosen)]
        names = chosen
    rev = git_revision()
    partial = out / f"{prefix}.partial.csv"
    ns = se.QUICK_NS if args.quick else (getattr(args, "ns", None) or se.NS)
    df = se.run(ns=ns, repeats=args.repeats, names=names,
                progress=lambda line: print(line, file=sys.stderr, flush=True), partial=partial)
    df["git_rev"] = rev
    df = pd.concat([kept, df], ignore_index=True) if not kept.empty else df
    order = {n: i for i, n in enumerate(engines.names())}
    df = df.sort_values(["engine", "n"], key=lambda c: c.map(order) if c.name == "engine" else c, kind="stable")
    save_csv(df, out / f"{prefix}.csv", index=False)
    partial.unlink(missing_ok=True)
    se.plot(df, out / f"{prefix}.png")
    elapsed = time.perf_counter() - t0
    cmd = command("scaling --only engines" + (f" --engines {','.join(only)}" if only else "")
                  + (f" --ns {','.join(map(str, ns))}" if getattr(args, "ns", None) else "")
                  + (" --quick" if args.quick else "") + f" --repeats {args.repeats}")
    cols = [c for c in ("engine", "backend", "frame", "n", "dt", "steps", "cpu_ns_per_disk_step", "cpu_ns_min",
                        "cpu_ns_max", "cpu_s_per_sim_s", "ns_per_disk_step", "setup_cpu_s", "setup_s",
                        "setup_share_cpu", "plain_cpu_ns_per_disk_step", "vs_plain_cpu", "vs_plain", "git_rev")
            if c in df]  # what the page shows (older tables lack some); every column is in the CSV
    lines = [f"# Cost against N for every registered engine (`{cmd}`)\n",
             f"Produced by `{cmd}` ({prefix}.csv, {prefix}.png), {elapsed:.0f} s wall. Machine: {load0} at start, "
             f"{machine_note()} at the end: 2 shared cores, so the costs are process CPU time (`cpu_*`; wall time "
             f"kept as `ns_per_disk_step` and `setup_s`, inflated by the load); runs are short on "
             f"purpose ({se.MIN_STEPS}-{se.MAX_STEPS} steps, about {se.RUN_BUDGET_S} s each, after "
             f"{se.SETTLE_PERIODS} untimed periods from the placement), medians of {args.repeats} repeats; "
             "ratios to the bare library loop (`vs_plain_cpu`, CPU; `vs_plain`, wall) are medians of per-repeat "
             "ratios of interleaved runs in the same process. See the module docstring of "
             "studies/bench/scaling_engines.py for the columns. "
             + (f"Rows of {', '.join(names)} made now at git revision {rev}; the others kept from the earlier run "
                "(column git_rev; that run's machine state was not recorded per row).\n" if only else
                f"Git revision {rev}.\n"),
             table(df[cols]), ""]
    lines += ran_lines(df)
    cpu = "cpu_ns_per_disk_step" in df and df.cpu_ns_per_disk_step.notna().all()
    for name in dict.fromkeys(df.engine):
        b = se.exponent(df, name, column="cpu_ns_per_disk_step" if cpu else "ns_per_disk_step")
        if math.isfinite(b):
            lines.append(f"- {name}: {'CPU' if cpu else 'wall'} cost per disk-step ~ N^{b:.2f} for N >= 1000 "
                         "(least squares on log-log).")
    share = "setup_share_cpu" if cpu else "setup_share"
    worst = df.loc[df[share].idxmax()]
    lines.append(f"- set-up (placement + build) at most {100 * worst[share]:.2g} % of a {se.RUN_PERIODS}-period "
                 f"run ({worst.engine}, N = {int(worst.n)}; {'CPU' if cpu else 'wall'} time).")
    if missing:
        lines.append(f"- not measured here (library not installed): {', '.join(missing)}.")
    for name in dict.fromkeys(kept.engine) if not kept.empty else ():
        absent = sorted(set(se.NS) - set(kept[kept.engine == name].n))
        if absent:
            lines.append(f"- {name} has no row at N = {', '.join(map(str, absent))}: not run in the run its rows "
                         "come from.")
    left = sorted(set(se.NS) - set(ns)) if getattr(args, "ns", None) else []
    if left:
        lines.append(f"- {', '.join(names)}: N = {', '.join(map(str, left))} not run in this run (left out by --ns).")
    for name, n, est in se.skipped:
        lines.append(f"- {name} at N = {n} not run: its settling alone is estimated at {est:.0f} s "
                     f"(more than {se.SKIP_ABOVE_S:.0f} s, from the registry's cost per disk-step).")
    write_keeping_notes(out / f"{prefix}.md", "\n".join(lines) + "\n")
    print(f"wrote {out / prefix}.* in {elapsed:.0f} s", file=sys.stderr)
    return 0


def ran_lines(df: pd.DataFrame) -> list[str]:
    """One line per engine naming what its rows ran: contact model, backend (the soft disks' numba = the compiled
    kernel, numpy = the reference path), frame, dt."""
    words = {"numba": "numba, the compiled kernel", "numpy": "numpy, the reference path"}
    out = []
    for name, g in df.groupby("engine", sort=False):
        what = [f"backend {', '.join(words.get(str(b), str(b)) for b in dict.fromkeys(g.backend))}"
                if "backend" in g else "backend not recorded",
                f"{'/'.join(dict.fromkeys(map(str, g.frame)))} frame" if "frame" in g else "frame not recorded",
                f"dt = {'/'.join(f'{x:g}' for x in dict.fromkeys(g.dt))} s"]
        if "contact_model" in g and g.contact_model.notna().all():
            what.insert(0, "; ".join(dict.fromkeys(map(str, g.contact_model))))
        out.append(f"- {name} ran: {'; '.join(what)}.")
    return out


def cmd_scaling(args: argparse.Namespace) -> int:
    from studies.bench.dem_bench import speed

    if getattr(args, "only", "all") == "engines":
        return cmd_engines(args)
    out, prefix = output(args.out, "bench_scaling", args.quick)
    t0 = time.perf_counter()
    load0 = machine_note()
    q = args.quick
    sizes = paper_dish(args.repeats, ns=(1, 10) if q else PAPER_NS, sim_seconds=0.02 if q else 0.2)
    save_csv(sizes, out / f"{prefix}_n.csv", index=False)
    bat = batched(batch_sizes=(1, 4) if q else (1, 2, 4, 8, 16, 42, 84, 168), repeats=args.repeats,
                     steps=100 if q else 1000)
    save_csv(bat, out / f"{prefix}_batch.csv", index=False)
    sp = speed(periods=0.02 if q else 0.25, repeats=args.repeats, n_max=5 if q else 42)
    save_csv(sp, out / f"{prefix}_ensemble.csv", index=False)
    if not q:
        plot_scaling(sizes, bat, out / f"{prefix}.png")
    elapsed = time.perf_counter() - t0
    write_scaling_md(out / f"{prefix}.md", args, sizes, bat, sp, elapsed, load0, machine_note())
    if getattr(args, "only", "all") == "all":
        cmd_engines(args)
    print(f"wrote {out / prefix}.* in {elapsed:.0f} s", file=sys.stderr)
    return 0


def plot_scaling(sizes: pd.DataFrame, bat: pd.DataFrame, path: Path) -> None:
    from studies.figures import use_agg

    plt = use_agg()

    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.8))
    for (engine, cfg), g in sizes.groupby(["engine", "config"], sort=False):
        g = g.sort_values("n")
        a.errorbar(g.n, g.us_per_step, yerr=[g.us_per_step - g.us_min, g.us_max - g.us_per_step], fmt="o-" if
                   cfg == "default" else "s--", capsize=2, label=f"{engine} {cfg}")
    a.set_xscale("log")
    a.set_yscale("log")
    a.set_xlabel("N disks (paper dish, R = 4.5 cm; N = 42 ... 10^4: bench_scaling_engines.png)")
    a.set_ylabel("CPU us per step (one system, median; bars: min-max)")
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
    fig.suptitle("swirl bench scaling --only paper: one system in the paper's dish, batched soft-disk ensembles")
    fig.tight_layout()
    save_figure(fig, path, dpi=90)
    plt.close(fig)


def write_scaling_md(path, args, sizes, bat, sp, elapsed, load0, load1) -> None:
    cmd = command("scaling" + (" --only paper" if getattr(args, "only", "all") == "paper" else "")
                  + (" --quick" if args.quick else "") + f" --repeats {args.repeats}")
    from studies.table import git_revision

    L = [f"# Cost against size (`{cmd}`)\n",
         f"Produced by `{cmd}` (bench_scaling_n.csv, bench_scaling_batch.csv, bench_scaling_ensemble.csv, "
         f"bench_scaling.png) at git revision {git_revision()}, {elapsed:.0f} s wall. Machine: {load0} at start, "
         f"{load1} at the end (shared; "
         f"medians of {args.repeats} repeats, min/max in the CSVs). One process, so one core: numpy's "
         "element-wise kernels are single-threaded (OMP_NUM_THREADS=1 pins BLAS too).\n",
         "## One system in the paper's dish: cost per step against N\n",
         "Paper dish (R = 4.5 cm) N = 1..42 from the placement (seed 0), each study engine at its default config "
         "(the soft disks on their default backend: compiled when numba imports) and its cost baseline. Cost "
         "against N in larger dishes, to 10^4 and for every engine: bench_scaling_engines.md.\n",
         table(sizes[["dish", "engine", "config", "n", "dish_radius", "dt", "us_per_step", "us_min", "us_max",
                          "s_per_sim_s", "wall_us_per_step"]]), "",
         "(us_per_step, min, max: process CPU time; wall_us_per_step: wall time, inflated by the other users.)\n"]
    b42 = bat[bat.batch == 42].iloc[0] if (bat.batch == 42).any() else sp[sp.case.str.contains("batched")].iloc[0]
    L += ["## Reference engine: batched ensembles (CPU time)\n",
          table(bat[["batch", "mean_n", "disks", "us_per_step", "us_per_system_step", "system_steps_per_s",
                         "us_min", "us_max"]]), "",
          "B = 42 is exactly the N = 1..42 ensemble. The same ensemble timed by `swirl bench dem speed` (reused; "
          "bench_scaling_ensemble.csv; wall time, so inflated by the other users) against one system at a time:\n",
          table(sp[["case", "systems", "us_per_step", "us_per_system_step", "steps_per_s"]]), "",
          f"**Target (<= 10 us per system-step, batched N = 1..42, one core; CPU time, B = 42 above): "
          f"{b42.us_per_system_step:.2f} us -> "
          f"{'met' if b42.us_per_system_step <= 10 else 'NOT met'}**; batched is "
          f"{sp.attrs.get('speedup', math.nan):.1f}x "
          "cheaper per system than one at a time.\n"]
    write_keeping_notes(path, "\n".join(L))


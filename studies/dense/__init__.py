"""``swirl study dense``: dense packs (N = 30..42) prepared four ways, to tell physics from preparation.

Every (start protocol, engine, N, seed) is one run of ``settle`` + ``periods`` drive periods (the main study's
15 + 50), measured like the main study (f, Omega_L, wall-layer angular velocity, D, contact number, overlap).
The protocols (``reference_dem/starts.py``): ``crystal`` (today's start: the stored best packing for N >= 39),
``compress`` (random, radii grown), ``pour`` (an up-sweep: each N continues the N - 1 run's final state with
one disk dropped in at a free place, then settles for the ``settle`` periods), ``remove`` (a down-sweep from
the crystal at N = 42: each N continues the N + 1 run with one random disk taken out). Seeds are independent
for compress and pour (tests/core/test_starts.py). Long runs (one per protocol and engine, N = 40, seed 0,
``--long-periods`` periods) give f in windows of ``--window`` periods: does a jammed start unjam, and when?

Output folder layout:

    settings.json, provenance.json   the study's settings (a rerun must match them to resume) and invocations
    runs.csv                         one row per (start, engine, N, seed): the sweep columns, start included
    long.csv                         the long runs, one row per window
    states/<start>/<engine>_N<n>_seed<k>.npz (+ .row.json)   each chain step's last 2 periods (and its row);
                                     not committed (51 MB for the full study): a complete chain resumes without
    summary.csv, figures/            written by ``swirl plot dense FOLDER``

Resuming: rerun the same command. An interrupted chain resumes after its last finished N; a foreign or
broken state file is a one-line error naming --out. Engines can be added to a folder later (their configs
join settings.json); the other settings must match.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path
from typing import Any

from reference_dem import Scene, starts
from reference_dem.placement import check_fits

from .. import engines
from ..executor import run_tasks
from ..folder_lock import locked
from ..options import SEEDS, out_folder, real
from ..physics import add_physics_option, check_physics, fingerprint
from ..rows import RUN_KINDS
from ..study_options import (
    PRESET_RULE,
    add_engine_options,
    add_run_options,
    chosen_preset,
    engine_configs,
    int_list_option,
    run_length,
)
from ..sweep import BASE_COLUMNS, fill_engine_code
from ..table import ResultTable, check_settings, git_revision, provenance
from .chains import chain_cost, plan_chains, plan_independent, state_path
from .long import LONG_COLUMNS, LONG_KEY, LongRun
from .worker import work

#: The table key: the start protocol, then the sweep's.
KEY = ["start", "engine", "n", "seed"]

PRESETS: dict[str, dict[str, Any]] = {
    # Building and testing: two N values, one seed, a few periods.
    "tiny": {"n": [39, 40], "seeds": 1, "periods": 2.0, "settle": 1.0, "long_periods": 4.0, "window": 2.0},
    # The committed study: the main study's run lengths, 4 independent seeds per protocol.
    "full": {"n": list(range(30, 43)), "seeds": 4, "periods": 50.0, "settle": 15.0, "long_periods": 500.0,
             "window": 10.0},
}  # fmt: skip
#: Engines of the study when ``--engines`` is not given: the default study engines, and the entries that
#: join this study by default (their ``studies`` name it: the Cundall-Strack entry).
DEFAULT_ENGINES = engines.for_study("dense")
LONG_N = 40


def _settings(args: argparse.Namespace) -> dict[str, Any]:
    preset = chosen_preset(args, PRESETS)
    ns = int_list_option("--n", args.n, low=2) if args.n else preset["n"]
    seeds = list(range(args.seeds or preset["seeds"]))
    periods, settle = run_length(args, preset)
    protocols = [starts.check_start(s, "--starts") for s in args.starts]
    for n in ns:
        check_fits(Scene(n=n))  # fail before any work on an N no protocol reaches
    if "pour" in protocols and min(ns) < 2:
        raise ValueError("--n: pour needs N >= 2 (its chain starts from N - 1 disks)")
    long_periods = args.long_periods if args.long_periods is not None else preset["long_periods"]
    window = args.window if args.window is not None else preset["window"]
    if window > long_periods:
        raise ValueError(f"--window {window:g} must be <= --long-periods {long_periods:g}")
    return {"study": "dense", "n": ns, "seeds": seeds, "periods": periods, "settle": settle, "starts": protocols,
            "long": {"n": LONG_N if LONG_N in ns else max(ns), "seed": 0, "periods": long_periods, "window": window},
            "engines": engine_configs(args, args.engines)}  # fmt: skip


def cmd_dense(args: argparse.Namespace) -> int:
    st = _settings(args)
    out = Path(args.out)
    chosen = list(st["engines"])
    # Engines may be added to a folder later: only the chosen ones' configs are compared.
    # --estimate only reads: no lock (it would make the folder), and the plan and estimate are all it prints.
    with contextlib.nullcontext() if args.estimate else locked(out):
        write_settings = check_settings(out, st, tables=("runs.csv", "long.csv"), defer=True)
        _run(args, out, st, chosen, write_settings)
    if args.estimate:
        return 0
    if (out / "runs.csv").exists():  # the N_c table (and the long runs) every study prints at its end
        from .plots import study_text

        sys.stderr.flush()
        print(study_text(out, n_boot=args.n_boot), flush=True)
    print(f"tables in {out}; draw the figures with: swirl plot dense {out}", file=sys.stderr)
    return 0


def _run(args: argparse.Namespace, out: Path, st: dict[str, Any], chosen: list[str], write_settings: Any) -> None:
    """Plan and run the missing rows (the folder locked by the caller); nothing is written if none is missing."""
    rev = git_revision()
    table = ResultTable(out / "runs.csv", BASE_COLUMNS, KEY, kinds=RUN_KINDS)
    fill_engine_code(table.rows)
    longs = ResultTable(out / "long.csv", LONG_COLUMNS, LONG_KEY)
    phase1: list[Any] = []
    weights: list[float] = []
    for name in chosen:  # registry order; chains first in each engine (they are the long poles)
        cfg = st["engines"][name]
        for proto in st["starts"]:
            if proto in starts.ENGINE_FREE:
                t, w = plan_independent(table, proto, name, cfg, st["n"], st["seeds"], st["periods"], st["settle"],
                                        {}, rev, args.jobs, args.batch_disks)
                phase1 += t
                weights += w
            else:
                c = plan_chains(out, table, proto, name, cfg, st["n"], st["seeds"], st["periods"], st["settle"],
                                {}, rev)
                if c is not None:
                    phase1.insert(0, c)
                    weights.insert(0, chain_cost(c))
    n_runs = sum(len(getattr(t, "points", ())) for t in phase1) + sum(
        sum(len(t.steps) - b for b in t.begin.values()) for t in phase1 if hasattr(t, "steps"))
    print(f"dense study in {out}: {n_runs} runs to do (chain roots included), {len(table.done())} done; "
          f"jobs = {args.jobs}", file=sys.stderr)
    long_todo = _long_runs(out, longs, st, chosen, rev)
    if not n_runs and not long_todo:
        return
    # Rows of the same (start, engine) made by other physics than the ones to be added: refused (studies.physics).
    physics = check_physics(table, {((proto,), name): fingerprint(name, st["engines"][name], {}, proto, st["periods"],
                                                                  st["settle"])
                                    for name in chosen for proto in st["starts"]}, ("start",),
                            args.allow_mixed_physics) if n_runs else {}
    from ..budget import PROCESS_BYTES, check_budget, run_bytes, wall_estimate

    costs = weights + [_long_cost(r) for r in long_todo]
    # Memory: each worker's process and one task's frames (a batch of points, or a chain or long run of the
    # largest N holding one run's frames at a time).
    dt_max = {name: float(st["engines"][name]["dt"]) for name in chosen}
    frames = max(run_bytes(max(st["n"]), Scene().period, min(dt_max.values()), st["periods"], st["settle"])
                 * max((len(getattr(t, "points", (0,))) for t in phase1), default=1), 0)
    check_budget("dense study", sum(costs), wall_estimate(costs, args.jobs),
                 args.jobs * (PROCESS_BYTES + frames), args.jobs, args.yes,
                 "fewer --n, --seeds, --starts or --engines, shorter --periods or --long-periods", args.estimate)
    if args.estimate:
        return
    write_settings()
    with provenance(out, git_rev=rev, runs=n_runs, physics=physics,
                    **({"allow_mixed_physics": True} if args.allow_mixed_physics else {})) as entry:
        entry["finished_runs"] = 0

        def on_done(task: Any, rows: list[dict[str, Any]]) -> None:
            for row in rows:
                (longs if "window" in row else table).append({c: row.get(c, "") for c in
                                                             (LONG_COLUMNS if "window" in row else BASE_COLUMNS)})
            entry["finished_runs"] += sum("window" not in row for row in rows)

        ready = [r for r in long_todo if r.start in starts.ENGINE_FREE]
        run_tasks(phase1 + ready, work, on_done, jobs=args.jobs, label="dense",
                  weights=weights + [_long_cost(r) for r in ready], scheduler=args.scheduler)
        later = [r for r in long_todo if r.start not in starts.ENGINE_FREE and _source_ready(out, r)]
        run_tasks(later, work, on_done, jobs=args.jobs, label="dense long", weights=[_long_cost(r) for r in later],
                  scheduler=args.scheduler)


def _long_runs(out: Path, longs: ResultTable, st: dict[str, Any], chosen: list[str], rev: str) -> list[LongRun]:
    lg = st["long"]
    done = {(r["start"], r["engine"]) for r in longs.rows}
    return [LongRun(name, st["engines"][name], proto, lg["n"], lg["seed"], lg["periods"], lg["window"], str(out),
                    {}, rev)
            for name in chosen for proto in st["starts"] if (proto, name) not in done]  # fmt: skip


def _source_ready(out: Path, run: LongRun) -> bool:
    prev = run.n - 1 if run.start == "pour" else run.n + 1
    return state_path(out, run.start, run.engine, prev, run.seed).exists()


def _long_cost(run: LongRun) -> float:
    eng = engines.get(run.engine)
    return eng.cost(Scene(n=run.n), eng.config_from_dict(run.config), run.periods)


def register(sub: argparse._SubParsersAction, groups: dict[str, argparse._SubParsersAction]) -> None:
    from ..options import add_command, add_plot_command
    from .plots import draw

    p = add_command(groups["study"], "dense", __doc__, "dense packs N = 30..42 from four start protocols "
                    "(crystal, compress, pour, remove): preparation against physics, hysteresis", cmd_dense,
                    "\nPresets: --tiny (default; for trying it: 2 N values, 1 seed, a few periods) and --full (the "
                    "committed run: N = 30..42, 4 seeds, 15 + 50 periods, long runs of 500). " + PRESET_RULE)
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--tiny", action="store_true", help="tiny preset (default): N = 39, 40, 1 seed, 1 + 2 periods")
    mode.add_argument("--full", action="store_true", help="full preset (the committed run): N = 30..42, 4 seeds, "
                      "15 + 50 periods, long runs of 500")
    p.add_argument("--n", default=None, help="N values, e.g. 30-42 (default: the preset's)")
    p.add_argument("--seeds", type=SEEDS, default=None, help=f"seeds 0..K-1 per protocol, {SEEDS.describe()}")
    p.add_argument("--starts", nargs="+", default=list(starts.PACK_STARTS), metavar="START",
                   help=f"start protocols, any of {', '.join(starts.STARTS)} (default: {' '.join(starts.PACK_STARTS)})")
    p.add_argument("--long-periods", type=real(1, 1e6), default=None,
                   help="periods of the long run per protocol and engine at N = 40 (preset: full 500)")
    p.add_argument("--window", type=real(1, 1e6), default=None, help="periods per window of the long runs")
    p.add_argument("--out", type=out_folder, default="studies/results/dense",
                   help="output folder (default studies/results/dense)")
    add_physics_option(p)
    add_engine_options(p, "engines to run")
    p.set_defaults(engines=DEFAULT_ENGINES)
    add_run_options(p, batch_disks=1000, n_boot=2000)
    add_plot_command(groups["plot"], "dense", draw.__doc__, "f and Omega_L against N per start protocol, the "
                     "long runs' f in windows, and summary.csv", draw, "a swirl study dense output folder")


__all__ = ["KEY", "PRESETS", "cmd_dense", "register"]

"""The compiled floor against the compiled planar engine, per disk-step (issue 31's cost target). CGS, times s.

    python -m studies.bench.floor_cost [--ns 10,37,100] [--repeats 5] [--periods 1] [--out studies/results/bench/floor]

For each N and tangential law (``dem``'s viscous law, ``dem-spring``'s Cundall-Strack spring) the same Scene
(solid spheres, ``inertia_factor = 0.4``; the paper's dish, widened past N = 42 to N = 37's packing fraction),
the same dt (DemConfig's default) and the same placement (seed 0) run on the compiled backend three ways: planar
(``floor=False``), on the floor (``floor=True, mu_floor = 0.5``, the floor study's roughest floor) and on the
floor with the sds rolling resistance (``mu_roll = 0.01``). A step's cost is the process CPU time
(``time.process_time``) of a run of ``--periods`` drive periods less that of a 0.05-period run (the placement,
the set-up and the start's transient), per step; the median over ``--repeats``, every repeat running all cases
one after the other (so a ratio compares numbers taken seconds apart: the machine is shared). One untimed run
of each case first loads or compiles the kernels. Table: ``bench_floor_cost.csv`` (every row names the command
and git revision) and ``bench_floor_cost.md`` (the ratios floor / planar, the machine's load).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import pandas as pd

from reference_dem import Scene
from reference_dem.dem import DemConfig, simulate

COMMAND = "python -m studies.bench.floor_cost"
#: The cases: name -> DemConfig overrides (on top of backend="numba" and the law).
CASES = {"planar": {}, "floor": {"floor": True, "mu_floor": 0.5},
         "floor-sds": {"floor": True, "mu_floor": 0.5, "floor_rolling": "sds", "mu_roll": 0.01}}


def laws() -> dict[str, str]:
    """The soft engine's models (the registry's entries integrated by ``reference_dem``) -> their tangential law."""
    from studies import engines

    return {n: engines.get(n).default_config().tangential for n in engines.names()
            if engines.get(n).code == "reference_dem"}

SHORT = 0.05
#: The target of issue 31: the compiled floor at most this many times the planar engine per disk-step at N = 37.
TARGET = 3.0


def scene(n: int) -> Scene:
    """The paper's dish for N <= 42 (solid spheres), past it a dish at N = 37's packing fraction."""
    return Scene(n=n, inertia_factor=0.4, dish_radius=4.5 * max(1.0, (n / 37) ** 0.5))


def _cpu(sc: Scene, cfg: DemConfig, periods: float) -> tuple[float, int]:
    t0 = time.process_time()
    tr = simulate(sc, cfg, periods=periods, seed=0, sample_every=40)
    return time.process_time() - t0, int(tr.info["neighbour_builds"])


def measure(ns: list[int], repeats: int, periods: float) -> list[dict]:
    configs = {(model, case): DemConfig(backend="numba", tangential=law, **over)
               for model, law in laws().items() for case, over in CASES.items()}
    for cfg in configs.values():  # untimed: compile or load the kernels
        _cpu(scene(3), cfg, SHORT)
    times: dict[tuple, list[float]] = {(n, *key): [] for n in ns for key in configs}
    builds: dict[tuple, int] = {}
    for r in range(repeats):
        for n in ns:
            sc = scene(n)
            for key, cfg in configs.items():
                short, _ = _cpu(sc, cfg, SHORT)
                full, builds[(n, *key)] = _cpu(sc, cfg, periods)
                times[(n, *key)].append((full - short) / ((periods - SHORT) * sc.period / cfg.dt))
        print(f"  floor_cost: repeat {r + 1} of {repeats} done", file=sys.stderr, flush=True)
    rows = []
    for (n, model, case), ts in times.items():
        step = statistics.median(ts)
        planar = statistics.median(times[(n, model, "planar")])
        cfg = configs[(model, case)]
        rows.append({"model": model, "case": case, "n": n, "phi": scene(n).packing_fraction, "dt": cfg.dt,
                     "step_us": step * 1e6, "disk_step_ns": step / n * 1e9, "over_planar": step / planar,
                     "builds_per_1000_steps": 1000 * builds[(n, model, case)] / (periods * scene(n).period / cfg.dt),
                     "spread_us": (max(ts) - min(ts)) * 1e6, "repeats": repeats, "periods": periods})
    return rows


def main(argv: list[str] | None = None) -> int:
    from studies.bench.common import bench_folder, machine_note, out_help, publish_page, table
    from studies.table import git_revision

    ap = argparse.ArgumentParser(prog=COMMAND, description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ns", default="10,37,100", help="comma list of N >= 2 (default 10,37,100)")
    ap.add_argument("--repeats", type=int, default=5, help="timing repeats, median kept (default 5)")
    ap.add_argument("--periods", type=float, default=1.0, help="drive periods of the timed run, > 0.05 (default 1)")
    ap.add_argument("--out", type=Path, default=bench_folder("floor"), help=out_help("floor"))
    args = ap.parse_args(argv)
    try:
        ns = [int(x) for x in args.ns.split(",") if x]
    except ValueError:
        ap.error(f"--ns: a comma list of integers >= 2, got {args.ns!r}")
    if not ns or min(ns) < 2:
        ap.error(f"--ns: a comma list of integers >= 2, got {args.ns!r}")
    if args.repeats < 1:
        ap.error(f"--repeats: an integer >= 1, got {args.repeats}")
    if not args.periods > SHORT:
        ap.error(f"--periods: a number > {SHORT}, got {args.periods}")
    rev, start = git_revision(), machine_note()
    command = " ".join([COMMAND, *(argv if argv is not None else sys.argv[1:])])
    rows = measure(ns, args.repeats, args.periods)
    end = machine_note()
    df = pd.DataFrame(rows).assign(git_rev=rev, command=command)
    args.out.mkdir(parents=True, exist_ok=True)
    df.to_csv(args.out / "bench_floor_cost.csv", index=False, float_format="%.6g")
    wide = df.pivot_table(index=["model", "n"], columns="case", values="step_us").reset_index()
    for case in ("floor", "floor-sds"):
        wide[f"{case} / planar"] = wide[case] / wide["planar"]
    at37 = [r["over_planar"] <= TARGET for r in rows if r["n"] == 37 and r["case"] == "floor"]
    verdict = ("met" if all(at37) else "NOT met") if at37 else "not measured (N = 37 not in --ns)"
    body = (f"us per step (medians of {args.repeats}; per disk-step: divide by N), process CPU time, same Scene "
            f"(inertia_factor 0.4), dt and placement; floor: mu_floor = 0.5, floor-sds: with the sds rolling "
            f"resistance mu_roll = 0.01. Target (issue 31): floor / planar <= {TARGET:g} at N = 37: "
            f"{verdict}.\n\n" + table(wide))
    return publish_page(args.out / "bench_floor_cost.md",
                        "The compiled floor against the compiled planar engine, per disk-step", command, rev, start,
                        end, "absolute times scatter, each ratio compares runs made seconds apart in this process",
                        body)


if __name__ == "__main__":
    raise SystemExit(main())

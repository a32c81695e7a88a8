"""``python -m studies.bench.floor_study_cost``: what one run of the floor study costs on each floor engine, against
its estimate (``Engine.cost``, the figure behind every "estimated ~..." line). CGS units, times s.

Per floor engine and (N, mu_floor, mu_roll) of :data:`CELLS` (:func:`runs`): the floor study's config of that
cell (``floor_settings``, the compiled backend for the soft engine), solid spheres (``Scene(inertia_factor=0.4)``),
the crystal placement (seed 0), the study's 10 + 20 drive periods (shortened for a dear engine, :data:`BUDGET_S`),
one run in a warm process (the libraries imported and the kernels loaded by an untimed short run first).
Recorded: the process CPU time ``cpu_s`` (``time.process_time``), the wall time ``wall_s`` and the machine's
1-minute load average at the start (the machine is shared: its wall time is not the estimate's,
``studies.budget.busy_machine``), the estimate ``estimate_cpu_s`` and ``ratio`` = cpu_s / estimate_cpu_s
(target: within 1.5x either way), the command and git revision. Output:
``studies/results/bench/cost/floor_study_cost.csv`` (``--out``). ``--only-missing`` measures only the runs of
:func:`runs` the table lacks and keeps its other rows (each row names the command that made it).

``--condim-ratio``: what MuJoCo's rolling friction (condim 6) costs per step against the same floor at condim 3
(``MujocoEngine.rolling_cost_factor``, the price of its ``mujoco-floor-rolling`` variant), measured here and in
nothing else: at N in :data:`CONDIM_NS` the floor study's configs of the cells (mu_floor 0.5, mu_roll 0.01) and
(0.5, 0), solid spheres from the crystal placement (seed 0), in one warm process; per config a tiny run
(:data:`TINY` periods: its set-up) and a short one (:data:`CONDIM_RUN`: settling, measured periods), CPU seconds
per step = their difference over the steps between them; the four runs of one N interleaved
(``common.interleaved``: a slow phase of the shared machine falls on both condims), ``--repeats`` times; the
medians per step and their ratio, with the per-repeat ratios' range. Output:
``studies/results/bench/cost/mujoco_floor_condim.csv``.
"""

from __future__ import annotations

import argparse
import csv
import os
import statistics
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from reference_dem import Scene

from .common import RESULTS

COMMAND = "python -m studies.bench.floor_study_cost"
#: The command of the rows added by ``--only-missing`` (the other rows keep theirs).
MISSING_COMMAND = f"{COMMAND} --only-missing"
#: The command of the condim-6 / condim-3 table.
CONDIM_COMMAND = f"{COMMAND} --condim-ratio"
#: N of the condim ratio: the rolling cell's N and the densest N of the study's dear cells.
CONDIM_NS = (26, 37)
#: The condim ratio's runs: a tiny one (its set-up, periods) and a short one (settling, measured periods).
TINY, CONDIM_RUN = 0.05, (0.5, 1.0)
#: (N, mu_floor, mu_roll) measured on every floor engine that has the cell: the study's dear cells at its N.
CELLS = ((10, 0.5, 0.0), (26, 0.2, 0.0), (26, 0.5, 0.01), (37, 0.5, 0.0))
#: The study's run length (10 settling + 20 measured periods), cut for a dear engine to about this many
#: estimated CPU seconds (at least 1 + 2 periods): Bullet's and MuJoCo's steps cost 0.2-0.6 ms on the floor.
STUDY_LENGTH, BUDGET_S = (10.0, 20.0), 2.5


def runs() -> list[tuple[str, int, float, float]]:
    """(engine, N, mu_floor, mu_roll) of every floor engine and every cell of :data:`CELLS` it has."""
    from studies import engines

    return [(name, n, mu, roll) for name in engines.with_floor() for n, mu, roll in CELLS
            if engines.get(name).floor_settings(mu, roll) is not None]


CONDIM_COLUMNS = ("n", "mu_floor", "mu_roll", "mu_r", "dt", "settle", "periods", "repeats", "step_s_condim3",
                  "step_s_condim6", "ratio", "ratio_min", "ratio_max", "load", "git_rev", "command")
COLUMNS = ("engine", "variant", "n", "mu_floor", "mu_roll", "settle", "periods", "dt", "cpu_s", "wall_s",
           "estimate_cpu_s", "ratio", "load", "git_rev", "command")


def floor_config(name: str, mu: float, roll: float):  # noqa: ANN201
    """The floor study's config of engine ``name`` in the cell (mu_floor, mu_roll); the soft engine compiled."""
    from studies import engines

    entry = engines.get(name)
    return entry.make_config(**({"backend": "numba"} if entry.code == "reference_dem" else {}),
                             **entry.floor_settings(mu, roll))


def measure(name: str, n: int, mu: float, roll: float) -> dict:
    """One row (module docstring)."""
    from studies import engines
    from studies.floor import SPHERE

    entry, config = engines.get(name), floor_config(name, mu, roll)
    scene = Scene(n=n, **SPHERE)
    settle, periods = STUDY_LENGTH
    scale = min(1.0, max(BUDGET_S / entry.cost(scene, config, periods, settle), 0.1))
    settle, periods = round(settle * scale, 2), round(periods * scale, 2)
    entry.simulate([Scene(n=2, **SPHERE)], config, periods=0.05, seeds=[0])  # imports, kernels: untimed
    load = os.getloadavg()[0]
    c0, w0 = time.process_time(), time.perf_counter()
    entry.simulate([scene], config, periods=periods, settle=settle, seeds=[0], keep_frames=1)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    estimate = entry.cost(scene, config, periods, settle)
    return {"engine": name, "variant": entry.cost_variant(config), "n": n, "mu_floor": mu, "mu_roll": roll,
            "settle": settle, "periods": periods, "dt": config.dt, "cpu_s": f"{cpu:.4g}", "wall_s": f"{wall:.4g}",
            "estimate_cpu_s": f"{estimate:.4g}", "ratio": f"{cpu / estimate:.3g}", "load": f"{load:.2f}"}


def condim_ratio(n: int, repeats: int) -> dict:
    """One row of the condim table (module docstring, ``--condim-ratio``): MuJoCo's CPU seconds per step on the
    floor at condim 6 (mu_floor 0.5, mu_roll 0.01) and condim 3 (mu_floor 0.5) at ``n`` spheres."""
    from studies import engines
    from studies.floor import SPHERE

    from .common import interleaved

    entry, scene = engines.get("mujoco"), Scene(n=n, **SPHERE)
    configs = {3: floor_config("mujoco", 0.5, 0.0), 6: floor_config("mujoco", 0.5, 0.01)}
    assert {c: cfg.floor_condim() for c, cfg in configs.items()} == {3: 3, 6: 6}
    settle, periods = CONDIM_RUN
    steps = (settle + periods - TINY) * scene.period / configs[3].dt  # the steps between the tiny and short run

    def timed(config, settle: float, periods: float):  # noqa: ANN001, ANN202
        def run() -> float:
            c0 = time.process_time()
            entry.simulate([scene], config, periods=periods, settle=settle, seeds=[0], keep_frames=1)
            return time.process_time() - c0
        return run

    entry.simulate([Scene(n=2, **SPHERE)], configs[6], periods=0.05, seeds=[0])  # imports, model compile: untimed
    load = os.getloadavg()[0]
    times = interleaved({(c, kind): timed(cfg, *((0.0, TINY) if kind == "tiny" else CONDIM_RUN))
                         for c, cfg in configs.items() for kind in ("tiny", "run")}, repeats)
    per_step = {c: [(r - t) / steps for r, t in zip(times[(c, "run")], times[(c, "tiny")], strict=True)]
                for c in configs}
    ratios = [six / three for six, three in zip(per_step[6], per_step[3], strict=True)]
    s3, s6 = statistics.median(per_step[3]), statistics.median(per_step[6])
    return {"n": n, "mu_floor": 0.5, "mu_roll": 0.01, "mu_r": f"{configs[6].floor_rolling_friction:.6g}",
            "dt": configs[3].dt, "settle": settle, "periods": periods, "repeats": repeats,
            "step_s_condim3": f"{s3:.4g}", "step_s_condim6": f"{s6:.4g}", "ratio": f"{s6 / s3:.3g}",
            "ratio_min": f"{min(ratios):.3g}", "ratio_max": f"{max(ratios):.3g}", "load": f"{load:.2f}"}


def _write(path: Path, columns: Sequence[str], rows: list[dict]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, columns, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    print(f"wrote {path}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    from studies.table import git_revision

    p = argparse.ArgumentParser(prog=COMMAND, description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, default=None,
                   help="the table written (default studies/results/bench/cost/floor_study_cost.csv, with "
                        "--condim-ratio mujoco_floor_condim.csv there)")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--rescore", action="store_true",
                      help="recompute the table's estimate_cpu_s and ratio from today's cost models, running nothing")
    mode.add_argument("--only-missing", action="store_true",
                      help="measure only the runs the table lacks, keeping its other rows (and their command)")
    mode.add_argument("--condim-ratio", action="store_true",
                      help="measure MuJoCo's floor CPU per step at condim 6 / condim 3 (N = 26, 37), nothing else")
    p.add_argument("--repeats", type=int, default=5, help="repeats of the condim ratio's runs (median; default 5)")
    args = p.parse_args(argv)
    if args.repeats < 1:
        p.error("--repeats: must be >= 1")
    folder = RESULTS / "bench" / "cost"
    if args.condim_ratio:
        rev, out = git_revision(), args.out or folder / "mujoco_floor_condim.csv"
        rows = []
        for n in CONDIM_NS:
            rows.append({**condim_ratio(n, args.repeats), "git_rev": rev, "command": CONDIM_COMMAND})
            print(rows[-1], file=sys.stderr, flush=True)
        _write(out, CONDIM_COLUMNS, rows)
        return 0
    args.out = args.out or folder / "floor_study_cost.csv"
    if args.rescore:
        return rescore(args.out)
    rev, rows, todo, command = git_revision(), [], runs(), COMMAND
    if args.only_missing:
        if not args.out.exists():
            p.error(f"--only-missing: no table at {args.out}")
        with args.out.open(newline="") as f:
            rows = list(csv.DictReader(f))
        have = {(r["engine"], int(r["n"]), float(r["mu_floor"]), float(r["mu_roll"])) for r in rows}
        todo, command = [run for run in todo if run not in have], MISSING_COMMAND
    for run in todo:
        rows.append({**measure(*run), "git_rev": rev, "command": command})
        print(rows[-1], file=sys.stderr, flush=True)
    if args.only_missing:  # the table in the order of runs(), as a full run writes it
        order = {run: k for k, run in enumerate(runs())}
        rows.sort(key=lambda r: order.get((r["engine"], int(r["n"]), float(r["mu_floor"]), float(r["mu_roll"])),
                                          len(order)))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with args.out.open("w", newline="") as f:
        writer = csv.DictWriter(f, COLUMNS, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


def rescore(path: Path) -> int:
    """``estimate_cpu_s`` and ``ratio`` of the table at ``path`` from today's cost models (the measurements kept)."""
    from studies import engines
    from studies.floor import SPHERE

    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        entry = engines.get(r["engine"])
        config = floor_config(r["engine"], float(r["mu_floor"]), float(r["mu_roll"]))
        estimate = entry.cost(Scene(n=int(r["n"]), **SPHERE), config, float(r["periods"]), float(r["settle"]))
        r["estimate_cpu_s"], r["ratio"] = f"{estimate:.4g}", f"{float(r['cpu_s']) / estimate:.3g}"
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, COLUMNS, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    print(f"rescored {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

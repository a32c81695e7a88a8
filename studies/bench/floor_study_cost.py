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
``studies/results/bench/cost/floor_study_cost.csv`` (``--out``).
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from reference_dem import Scene

from .common import RESULTS

COMMAND = "python -m studies.bench.floor_study_cost"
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


def main(argv: Sequence[str] | None = None) -> int:
    from studies.table import git_revision

    p = argparse.ArgumentParser(prog=COMMAND, description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, default=RESULTS / "bench" / "cost" / "floor_study_cost.csv")
    p.add_argument("--rescore", action="store_true",
                   help="recompute the table's estimate_cpu_s and ratio from today's cost models, running nothing")
    args = p.parse_args(argv)
    if args.rescore:
        return rescore(args.out)
    rev, rows = git_revision(), []
    for run in runs():
        rows.append({**measure(*run), "git_rev": rev, "command": COMMAND})
        print(rows[-1], file=sys.stderr, flush=True)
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

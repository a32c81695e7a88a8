"""The compiled floor's first run in a new process, cold and warm: what a user waits before the first floor step.

    python -m studies.bench.floor_compile [--root DIR] [--repeats 1] [--out studies/results/bench/floor]

Per law set of the compiled floor (each soft model, without and with the sds rolling resistance mu_roll = 0.01)
a fresh Python process runs one floor run of 10 steps at N = 3 (``backend="numba"``, mu_floor = 0.3) and reports
its own process CPU time (``time.process_time``, imports included): **cold** in empty numba and kernel folders
(``NUMBA_CACHE_DIR``, ``SWIRL_KERNEL_CACHE``: a fresh install, every kernel compiled, the planar engine's shared
ones too), then **warm**, a second process with the same folders (what every later process pays), then
**floor-cold**, a third with numba's folder kept and a new kernel folder (the shared kernels cached, the floor's
compiled: a machine that ran the planar engine, or a floor kernel changed since the last run). ``--root`` is
the source tree the processes import (default: this one), so the same command measures another revision (a
worktree of it) in the same session. Table: ``bench_floor_compile.csv`` (command, git revision of the root) and
``bench_floor_compile.md`` (medians, the machine's load at start and end).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

COMMAND = "python -m studies.bench.floor_compile"
ROOT = Path(__file__).resolve().parents[2]
#: mu_floor and the sds rolling resistance of the runs (0: off).
MU_FLOOR, MU_ROLL = 0.3, 0.01


def law_sets() -> dict[str, dict]:
    """Each soft model (the registry's reference_dem entries) without and with the sds rolling resistance: name ->
    DemConfig fields (its tangential law and its floor fields, ``Engine.floor_settings``)."""
    from studies import engines
    from studies.bench.floor_cost import laws

    return {model + suffix: {"tangential": tangential, **engines.get(model).floor_settings(MU_FLOOR, roll)}
            for model, tangential in laws().items() for suffix, roll in (("", 0.0), ("-sds", MU_ROLL))}


#: The child: one 10-step floor run at N = 3, its process CPU (imports included) and the backend that ran.
CHILD = r"""
import json, sys, time
from reference_dem import Scene
from reference_dem.dem import DemConfig, simulate
scene = Scene(n=3, inertia_factor=0.4)
config = DemConfig(backend="numba", **json.loads(sys.argv[1]))
tr = simulate(scene, config, periods=10 * config.dt * scene.frequency, sample_every=1, seed=1)
print(json.dumps({"cpu_s": time.process_time(), "backend": tr.info["backend"], "steps": tr.pos.shape[0] - 1}))
"""


def first_run(root: Path, law: dict, numba_dir: Path, kernels: Path) -> dict:
    """One fresh process with numba's cache in ``numba_dir`` and the generated kernels in ``kernels``: its CPU
    seconds and backend."""
    env = dict(os.environ, PYTHONPATH=str(root), NUMBA_CACHE_DIR=str(numba_dir), SWIRL_KERNEL_CACHE=str(kernels))
    out = subprocess.run([sys.executable, "-c", CHILD, json.dumps(law)], cwd=root, env=env, capture_output=True,
                         text=True, timeout=1800)
    if out.returncode:
        raise RuntimeError(f"the floor run failed: {out.stderr.strip().splitlines()[-1:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def measure(root: Path, repeats: int, names: list[str], save) -> None:
    """Every process of ``names`` (law sets) ``repeats`` times; ``save(row)`` after each (a stopped run keeps its
    rows)."""
    sets = law_sets()
    for r in range(repeats):
        for name in names:
            with tempfile.TemporaryDirectory(prefix="swirl-floor-compile-") as tmp:
                for phase, kernels in (("cold", "kernels"), ("warm", "kernels"), ("floor-cold", "kernels-2")):
                    got = first_run(root, sets[name], Path(tmp) / "numba", Path(tmp) / kernels)
                    save({"law_set": name, "phase": phase, "repeat": r, **got})
                    print(f"  floor_compile: {name} {phase} {got['cpu_s']:.2f} CPU s", file=sys.stderr, flush=True)


def main(argv: list[str] | None = None) -> int:
    import pandas as pd

    from studies.bench.common import bench_folder, machine_note, out_help, publish_page, table

    ap = argparse.ArgumentParser(prog=COMMAND, description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--root", type=Path, default=ROOT, help="source tree the processes import (default: this one)")
    ap.add_argument("--repeats", type=int, default=1, help="repeats of every process, median kept (default 1)")
    ap.add_argument("--law-sets", default=None, help="comma list of law sets to run (default: all, "
                    "{})".format(", ".join(law_sets())))
    ap.add_argument("--page-only", action="store_true", help="only rewrite the page from the folder's csv")
    ap.add_argument("--out", type=Path, default=bench_folder("floor"), help=out_help("floor"))
    args = ap.parse_args(argv)
    if args.repeats < 1:
        ap.error(f"--repeats: an integer >= 1, got {args.repeats}")
    if not (args.root / "reference_dem" / "dem" / "floor.py").is_file():
        ap.error(f"--root: a swirl source tree (with reference_dem/dem/floor.py), got {args.root}")
    names = [x for x in (args.law_sets or ",".join(law_sets())).split(",") if x]
    if not names or set(names) - set(law_sets()):
        ap.error(f"--law-sets: a comma list of {', '.join(law_sets())}, got {args.law_sets!r}")
    csv = args.out / "bench_floor_compile.csv"
    if args.page_only and not csv.is_file():
        ap.error(f"--page-only: no {csv} to read")
    command = " ".join([COMMAND, *(argv if argv is not None else sys.argv[1:])])
    if not args.page_only:
        root = args.root.resolve()
        rev = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], cwd=root, capture_output=True, text=True,
                             timeout=10).stdout.strip() or "unknown"
        start, rows = machine_note(), []
        args.out.mkdir(parents=True, exist_ok=True)

        def save(row: dict) -> None:  # the file holds every revision measured: this revision's rows replaced
            rows.append(row)
            df = pd.DataFrame(rows).assign(git_rev=rev, command=command, machine_start=start,
                                           machine_end=machine_note())
            if csv.exists():  # read again at each row: another revision's run may write meanwhile
                old = pd.read_csv(csv)
                df = pd.concat([old[old["git_rev"] != rev], df], ignore_index=True)
            df.to_csv(csv, index=False, float_format="%.4g")

        measure(root, args.repeats, names, save)
    df = pd.read_csv(csv)
    wide = df.pivot_table(index=["git_rev", "law_set"], columns="phase", values="cpu_s",
                          aggfunc=statistics.median).reset_index()
    wide = wide[["git_rev", "law_set", *(p for p in ("cold", "warm", "floor-cold") if p in wide)]]
    runs = df.drop_duplicates("git_rev", keep="last")
    made = "\n".join(f"* {r.git_rev}: `{r.command}`; machine {r.machine_start} at the start, {r.machine_end} at "
                      "the end." for r in runs.itertuples())
    last = runs.iloc[-1]
    body = (f"Process CPU seconds (imports included) of a fresh process running one 10-step floor run at N = 3 "
            f"(backend numba, mu_floor = {MU_FLOOR:g}, -sds: mu_roll = {MU_ROLL:g}); cold: empty numba and "
            f"kernel folders, warm: a second process with the same folders, floor-cold: a third with numba's "
            f"folder and a new kernel folder. Medians per git revision (of the tree the processes imported), "
            f"each measured by:\n\n{made}\n\n" + table(wide))
    return publish_page(args.out / "bench_floor_compile.md",
                        "The compiled floor's first run in a new process, cold and warm", last.command, last.git_rev,
                        last.machine_start, last.machine_end,
                        "CPU seconds scatter less than wall time, not by nothing; every revision measured is kept",
                        body)


if __name__ == "__main__":
    raise SystemExit(main())

"""``swirl bench ...``: the parsers of the benchmark commands (the package docstring, :mod:`studies.bench`,
lists them). CGS units."""

from __future__ import annotations

import argparse
import importlib

from studies import engines
from studies.options import JOBS, REPEATS, engine_list, out_folder

from .common import bench_folder, out_help, size_list

__all__ = ["register"]


def _cmd_oblique(args: argparse.Namespace) -> int:
    from .oblique import cmd

    return cmd(args)


def register(sub: argparse._SubParsersAction, groups: dict[str, argparse._SubParsersAction]) -> None:
    from . import accuracy, oblique, profile, scaling, scaling_engines

    bench = groups["bench"]
    raw = argparse.RawDescriptionHelpFormatter
    p = bench.add_parser("accuracy", help="work-precision: wall time against impact, short-horizon and observable "
                         "error", description=accuracy.__doc__, formatter_class=raw)  # fmt: skip
    p.add_argument("--quick", action="store_true", help="tiny smoke run (seconds), writes *_quick files")
    p.add_argument("--jobs", type=JOBS, default=2, help=f"processes for the observable runs, {JOBS.describe()} "
                   "(default 2)")
    p.add_argument("--repeats", type=REPEATS, default=3, help="timing repeats, median quoted (default 3)")
    default = ",".join(engines.DEFAULT_STUDY_ENGINES)
    p.add_argument("--engines", default=default, help=f"comma list of {', '.join(engines.names())} (default {default})")
    p.add_argument("--out", type=out_folder, default=str(bench_folder("accuracy")), help=out_help("accuracy"))
    p.add_argument("--reuse-observables", default=None, metavar="CSV",
                   help="take the observable runs from this bench_accuracy_obs_runs.csv instead of rerunning them "
                   "(the slow part, ~15 min on 2 cores); cost, impact and short-horizon are always measured")
    p.add_argument("--no-observables", action="store_true",
                   help="skip the observable runs: cost, impact and short-horizon only (the observable columns "
                   "stay empty and the verdicts name the kinds measured); not with --reuse-observables")
    p.set_defaults(func=accuracy.cmd_accuracy)
    s = bench.add_parser("scaling", help="cost per step against N (paper dish and big dishes), batched throughput",
                         description=scaling.__doc__, formatter_class=raw)
    s.add_argument("--quick", action="store_true", help="tiny smoke run, writes *_quick files")
    s.add_argument("--repeats", type=REPEATS, default=3, help="timing repeats, median quoted (default 3)")
    s.add_argument("--out", type=out_folder, default=str(bench_folder("scaling")), help=out_help("scaling"))
    s.add_argument("--only", choices=("all", "engines", "paper"), default="all",
                   help="engines: only the every-engine table to N = 10^4 (bench_scaling_engines.*: ns per "
                   "disk-step, set-up, teardown, the plain-loop reference); paper: only the paper dish's "
                   "N = 1..42 and the batched ensembles (bench_scaling.*); all (default): both")
    s.add_argument("--engines", type=engine_list, default=None, metavar="LIST",
                   help="with --only engines: re-measure only these engines (comma list) and keep the other "
                   "engines' rows of the existing table (each row names its git revision)")
    s.add_argument("--ns", type=size_list(scaling_engines.NS), default=None, metavar="LIST",
                   help="with --only engines: only these sizes (comma list out of the table's N; default all): a "
                   "size left out is named in the table's page")
    s.set_defaults(func=scaling.cmd_scaling)
    pr = bench.add_parser("profile", help="cProfile of the hot loops -> studies/results/bench/profile/profile_*.txt",
                          description=profile.__doc__, formatter_class=raw)
    pr.add_argument("--engines", type=engine_list, default=default, help=f"comma list of {', '.join(engines.names())} "
                    f"(default {default})")
    pr.add_argument("--out", type=out_folder, default=str(bench_folder("profile")), help=out_help("profile"))
    pr.set_defaults(func=profile.cmd_profile)
    pc = bench.add_parser("profile-check", help="pymunk overlap check before/after (Gram matrix vs cell list) -> "
                          "profile_pymunk_check.{csv,md}", description=profile.__doc__, formatter_class=raw)
    pc.add_argument("--out", type=out_folder, default=str(bench_folder("profile")), help=out_help("profile"))
    pc.set_defaults(func=profile.cmd_profile_check)
    ob = bench.add_parser("oblique", help="oblique-impact table: disk-wall and disk-disk, every engine beside the "
                          "rigid-body Coulomb limits", description=oblique.__doc__, formatter_class=raw)
    ob.add_argument("--out", type=out_folder, default=str(bench_folder("oblique")), help=out_help("oblique"))
    oblique.add_arguments(ob)
    ob.set_defaults(func=_cmd_oblique)
    # The engines' own benchmarks (``Engine.benches``: modules with COMMAND, HELP, add_arguments, run).
    for path in dict.fromkeys(m for e in engines.ENGINES.values() for m in e.benches):
        mod = importlib.import_module(path)
        bp = bench.add_parser(mod.COMMAND, help=mod.HELP, description=mod.__doc__, formatter_class=raw)
        mod.add_arguments(bp)
        bp.set_defaults(func=mod.run)

"""The ``swirl`` command: run one system, run studies, draw plots, benchmark, stress-test. CGS units.

Each subcommand's ``--help`` explains its options. ``swirl run`` and ``swirl config`` live in ``studies/run.py``;
studies, plots, benchmarks and stress tests in their own modules in ``studies/``. Each registers itself here
through ``register(subparsers, groups)``, where ``groups`` maps "study", "plot" and "bench" to the sub-parsers
of ``swirl study|plot|bench``. This module holds the parser and :func:`main` (exit statuses, one-line errors
and warnings, Ctrl-C, SIGTERM and SIGHUP).
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings
from collections.abc import Callable, Sequence
from typing import Any

from reference_dem import SimulationError, StabilityError
from reference_dem.atomic import WriteError

from . import first_note, run, signals
from .options import SCENE_RANGES, Parser, cli_spelling, first_line

# ``swirl run`` and ``swirl config`` live in studies/run.py; their names are importable from here too.
from .run import (
    MAX_STEPS,
    OUT_SUFFIXES,
    RUN_JSON_KEYS,
    RUN_LABELS,
    add_engine_options,
    add_scene_options,
    changed_settings,
    check_out_file,
    check_run,
    cmd_config,
    cmd_run,
    keeps_frames,
    scene_from_args,
)
from .signals import HungUp, Terminated

#: Modules that add subcommands, each with ``register(subparsers, groups)``. A missing or mistyped name
#: fails ``swirl`` at once (ModuleNotFoundError naming it): edit this one constant to add or move a study.
SUBCOMMAND_MODULES = ("studies.reversal", "studies.plots", "studies.ablation", "studies.phase", "studies.floor",
                      "studies.bench.commands", "studies.stress", "studies.dense", "studies.stiffness", "studies.show")


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("swirl")
    except Exception:  # not installed (run from a source tree)
        return "unknown"


def build_parser() -> argparse.ArgumentParser:
    from studies import engines

    parser = Parser(
        prog="swirl",
        description="Swirling granular matter (Scherer et al., PRE 54, R4560, 1996) in several engines: "
        + "; ".join(f"'{e.name}', {e.label}" for e in engines.ENGINES.values()) + ". CGS units.",
    )
    parser.add_argument("--version", action="version", version=f"swirl {_version()}",
                        help="print the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    # run and config first (``swirl --help`` lists them first), then the groups the other modules fill.
    run.register(sub, {})

    groups = {
        "study": sub.add_parser("study", help="sweeps over N, seeds and parameters, written as resumable CSV tables",
                                description="Sweeps over N, seeds and parameters, written as resumable CSV tables."),
        "plot": sub.add_parser("plot", help="figures drawn from saved study tables and trajectories",
                               description="Figures drawn from saved study tables and trajectories."),
        "bench": sub.add_parser("bench", help="benchmarks: run time against error, cost against size",
                                description="Benchmarks: run time against error, cost against size."),
    }
    group_subs = {}
    for key, group_parser in groups.items():
        group_subs[key] = group_parser.add_subparsers(dest=f"{key}_command", metavar="WHICH")
        group_subs[key].required = True
    for name in SUBCOMMAND_MODULES:
        importlib.import_module(name).register(sub, group_subs)
    return parser


def _warning_line(set_option: str) -> Callable[..., None]:
    """``warnings.showwarning`` for the command line: ``swirl: warning: <message>`` in one line, options in CLI
    spelling, each message once (not the source file and line of a library warning)."""
    seen: set[str] = set()

    def show(message: Warning | str, category: type, filename: str, lineno: int, file: Any = None,
             line: str | None = None) -> None:
        text = "swirl: warning: " + cli_spelling(first_line(message), set_option)
        if text not in seen:
            seen.add(text)
            print(text, file=sys.stderr)

    return show


def main(argv: Sequence[str] | None = None) -> int:
    """The ``swirl`` command: its exit status (0 ok, 1 a file error, 2 bad input, 130 Ctrl-C, 143 SIGTERM,
    129 SIGHUP). Signals are handled as :mod:`studies.signals` says (the console script installs the handlers
    there, before this module's imports; called directly, here)."""
    with signals.handled():
        try:
            code = _main(argv)
            signals.stopping()
        except (KeyboardInterrupt, SystemError) as caught:  # a signal outside _main's own handling
            exc = signals.interruption(caught)
            if exc is None:
                raise
            signals.stopping()
            signals.say(f"swirl: {signals.describe(exc)}")
            return signals.exit_status(exc)
        late = signals.pending()
        if late is not None and code == 0:  # received but never raised: during --help, or swallowed
            signals.say(f"swirl: {signals.describe(late)} (as the command ended: its results are complete)")
            return signals.exit_status(late)
        return code


def _say_first_use(args: argparse.Namespace) -> None:
    """Say a slow first start (a kernel compiling) of the engines this command runs at once, before any work:
    ``swirl run`` and the studies (``--engines`` with their ``--set-ENGINE`` options). Nothing is said when the
    options are bad: the command then says that, in one line."""
    from studies import engines

    from .options import engine_config
    from .study_options import engine_configs

    try:
        if args.command == "run":
            engine = engines.get(args.engine)
            engines.say_first_use({engine.name: engine_config(engine, args.settings, args.dt)})
        elif args.command == "study" and getattr(args, "engines", None):
            engines.say_first_use(engine_configs(args, args.engines))
    except (ValueError, TypeError, AttributeError):
        return


def _main(argv: Sequence[str] | None) -> int:
    if list(sys.argv[1:] if argv is None else argv) == ["--version"]:
        print(f"swirl {_version()}")  # at once: building the parser imports every study and engine adapter
        return 0
    # A kernel about to compile is said before the parser's heavy imports (issue 32: within 2 s of the start).
    first_note.say_early(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, or a bad option (one line already printed)
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    # What an interruption leaves: a study writes each finished run as it goes; a bench writes each table when
    # it is measured (most write nothing before their end), so "finished results" would promise too much.
    kept = {"run": "nothing written", "config": "nothing written",
            "bench": "tables already written are kept, the one being measured is not written"}.get(
        args.command, "finished results are kept")
    try:
        signals.arm()  # a signal received while importing and parsing is raised here: nothing has been written
        with warnings.catch_warnings():
            warnings.showwarning = _warning_line("--set" if args.command in ("run", "config") else "--set-ENGINE")
            _say_first_use(args)
            code = int(args.func(args) or 0)
        signals.checkpoint()  # a signal swallowed on the way (a library caught its KeyboardInterrupt)
        return code
    except (ValueError, TypeError, StabilityError, SimulationError) as exc:
        signals.stopping()
        print(f"swirl: error: {first_line(exc)}", file=sys.stderr)
        return 2
    except OSError as exc:
        signals.stopping()
        safe = "nothing written" if args.command in ("run", "config") else "finished rows are kept"
        note = f" ({safe})" if isinstance(exc, WriteError) else ""  # the file is as it was: say what is safe
        print(f"swirl: error: {first_line(exc)}{note}", file=sys.stderr)
        return 1
    except (KeyboardInterrupt, SystemError) as caught:  # SystemError: a signal inside numba's dispatcher
        exc = signals.interruption(caught)
        if exc is None:
            raise
        signals.stopping()
        signals.say(f"swirl: {signals.describe(exc)}; {kept}")
        return signals.exit_status(exc)


if __name__ == "__main__":
    sys.exit(main())


__all__ = ["MAX_STEPS", "OUT_SUFFIXES", "RUN_JSON_KEYS", "RUN_LABELS", "SCENE_RANGES", "SUBCOMMAND_MODULES",
           "HungUp", "Terminated", "add_engine_options", "add_scene_options", "build_parser", "changed_settings",
           "check_out_file", "check_run", "cmd_config", "cmd_run", "keeps_frames", "main", "scene_from_args"]

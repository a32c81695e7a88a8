"""The first-use note (a kernel about to be compiled, and how long that takes once) said before the command's
heavy imports: ``swirl study NAME --engines ...`` reads its engines and their ``--set-E``/``--dt-E`` options here,
from the command line as typed, before the full parser (every study, benchmark and plot module, pandas,
matplotlib; ~2-3 s of a loaded 2-core machine) is built. The note then comes about a second after the start
(numpy and the engine registry; neither numba nor pandas is imported yet: tests/studies/test_first_note.py).

Only what is certain is said: a study's engines when ``--engines`` is given (a study's own default engines are
its parser's to say), except ``swirl study floor``, whose default is every engine with a floor mode; there the
configs are the floor's (its default grid runs each soft model with and without the sds rolling resistance, two
law sets of the compiled floor: with ``--only`` the cells are the grid's to say, and nothing is said here).
Anything unclear (a bad engine setting, ``--help``) says nothing here, and the command's
own check after parsing says the note (each note once a process) or the error in one line. ``swirl run`` keeps
its note after parsing (one system: its options are checked first, so a bad one is only the error line).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence


class _Quiet(argparse.ArgumentParser):
    """A parser that raises on bad input instead of printing its usage: the full parser says the error after,
    in one line (argparse's own error() printed a 10-line usage before it)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise ValueError(message)


#: The command lines said here in this process.
_DONE: list[list[str]] = []


def say_early(argv: Sequence[str]) -> None:
    """Say the first-use notes of the engines ``argv`` (the command line after ``swirl``) runs, if certain
    (module docstring); otherwise nothing."""
    words = list(argv)
    if words in _DONE:  # the console script said it before importing the command line (studies/entry.py)
        return
    _DONE.append(words)
    if len(words) < 2 or words[0] != "study" or "-h" in words or "--help" in words:
        return
    floor = words[1] == "floor"
    if (not floor and "--engines" not in words) or (floor and "--only" in words):
        return
    from studies import engines

    from .study_options import add_engine_options, engine_configs

    # The study parsers' own per-engine options (--engines, --dt-E, --set-E), nothing else; abbreviations off
    # (the full parser's abbreviations depend on the study's other options).
    parser = _Quiet(add_help=False, allow_abbrev=False)
    add_engine_options(parser, "")
    try:
        args, _ = parser.parse_known_args(words[2:])
        configs = engine_configs(args, args.engines if "--engines" in words else engines.with_floor())
        engines.say_first_use(_on_the_floor(configs) if floor else configs)
    except (ValueError, TypeError, AttributeError, SystemExit):  # bad input: the full parser says it
        return


def _on_the_floor(configs: dict[str, dict]) -> dict[tuple, dict]:
    """The floor study's configs of ``configs``' engines (their floor fields over each), without and with the
    rolling resistance where an engine has it: ``{(engine, mu_roll): config}``."""
    from studies import engines

    from .floor_grid import MU_FLOORS, MU_ROLLS

    out = {}
    for name, config in configs.items():
        for roll in (0.0, MU_ROLLS[0]):
            fields = engines.get(name).floor_settings(MU_FLOORS[-1], roll)
            if fields is not None:
                out[(name, roll)] = {**config, **fields}
    return out

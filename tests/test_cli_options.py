"""Every option of every ``swirl`` subcommand, fed bad values (issue 14): exit status 2, one line on stderr
naming the option, no traceback, and nothing simulated first.

The walk is over the real parser (``studies.cli.build_parser``), so an option added later is checked too.
The work itself is replaced by a sentinel (both engines' ``simulate``, the DEM integrators' steps, pymunk's
``Space.step`` and the task executor raise :class:`ReachedWork`), so a value that passes validation stops
there instead of running.
"""

from __future__ import annotations

import argparse
import signal
import sys

import pymunk
import pytest

from studies import cli
from studies.options import Number, Parser

BAD = ("0", "-1", "nan", "inf", "1e300", "abc")
#: Options whose value is a list in one string, and bad values for them.
LIST_OPTIONS = {"--n": ("0", "-1", "5-2", "abc", "1,,x"), "--seed-list": ("-1", "x", "1-"),
                "--ladder": ("0", "nan", "abc", "1e300", ""), "--angles": ("nan", "abc")}  # fmt: skip


class ReachedWork(BaseException):
    """Raised where simulation work would start (a BaseException, so no ``except Exception`` swallows it)."""


def _boom(*_args, **_kwargs):  # noqa: ANN002, ANN003, ANN202
    raise ReachedWork


@pytest.fixture
def no_work(monkeypatch):
    """Replace every way into simulation work by :class:`ReachedWork`; a 20 s alarm as the backstop."""
    import reference_dem.dem
    import reference_dem.dem.engine
    import swirl_pymunk
    import swirl_pymunk.engine
    from reference_dem.dem.integrators import Gear5, Gear5Position, VelocityVerlet

    for module in (reference_dem.dem, reference_dem.dem.engine, swirl_pymunk, swirl_pymunk.engine):
        monkeypatch.setattr(module, "simulate", _boom)
    for cls in (VelocityVerlet, Gear5, Gear5Position):
        monkeypatch.setattr(cls, "step", _boom)
    monkeypatch.setattr(pymunk.Space, "step", _boom)
    for name, module in list(sys.modules.items()):
        if name.startswith("studies") and getattr(module, "run_tasks", None) is not None:
            monkeypatch.setattr(module, "run_tasks", _boom)
    old = signal.signal(signal.SIGALRM, _boom)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


def leaves() -> list[tuple[list[str], argparse.ArgumentParser]]:
    """(command words, parser) of every runnable subcommand."""
    out = []

    def walk(parser: argparse.ArgumentParser, words: list[str]) -> None:
        subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        if not subs:
            out.append((words, parser))
            return
        for name, sp in subs[0].choices.items():
            walk(sp, [*words, name])

    walk(cli.build_parser(), [])
    return out


LEAVES = leaves()
#: Extra arguments that keep a subcommand's own work tiny, so only the option under test matters.
TINY = {
    "run": ["--n", "2", "--periods", "0.2", "--settle", "0"],
    "study": ["--engines", "dem", "--n", "2", "--seeds", "1", "--periods", "1", "--settle", "0", "--jobs", "1"],
    "stress": ["--preset", "tiny", "--no-plots", "--jobs", "1"],
    "bench accuracy": ["--quick"], "bench scaling": ["--quick"], "bench pymunk": ["--quick", "--only", "speed"],
}  # fmt: skip


def base_argv(words: list[str], parser: argparse.ArgumentParser, tmp: str) -> list[str]:
    argv = list(words)
    for a in parser._actions:
        if not a.option_strings and not isinstance(a, argparse._SubParsersAction):
            argv.append(a.choices[0] if a.choices else tmp)  # bench dem WHAT, plot FOLDER
    if any("--out" in a.option_strings for a in parser._actions):
        argv += ["--out", f"{tmp}/out" + (".npz" if words == ["run"] else "")]
    return argv + TINY.get(" ".join(words), TINY.get(words[0], []))


def numeric_options(parser: argparse.ArgumentParser) -> list[tuple[str, Number]]:
    out = []
    for a in parser._actions:
        kind = parser._registry_get("type", a.type, a.type)
        if a.option_strings and isinstance(kind, Number):
            out.append((a.option_strings[0], kind))
    return out


def run_main(argv: list[str], capsys) -> tuple[int | str, str]:  # noqa: ANN001
    signal.alarm(20)
    try:
        code = cli.main(argv)
    except ReachedWork:
        code = "work"
    finally:
        signal.alarm(0)
    return code, capsys.readouterr().err


def assert_one_line_naming(code, err: str, option: str, argv: list[str]) -> None:  # noqa: ANN001
    assert code == 2, (argv, code, err)
    assert "Traceback" not in err, (argv, err)
    lines = [ln for ln in err.strip().splitlines() if not ln.startswith("note:")]
    assert len(lines) == 1 and lines[0].startswith("swirl: error:"), (argv, err)
    assert option in lines[0], (argv, err)


CASES = [(words, opt) for words, p in LEAVES for opt, _ in numeric_options(p)]


def test_every_option_has_help_and_numbers_have_ranges():
    missing, unbounded = [], []
    for words, parser in LEAVES:
        for a in parser._actions:
            if a.help in (None, "") and not isinstance(a, argparse._SubParsersAction):
                missing.append(f"{' '.join(words)} {a.option_strings or a.dest}")
        for opt, kind in numeric_options(parser):
            if kind.high is None or kind.low is None:
                unbounded.append(f"{' '.join(words)} {opt}")
    assert not missing, f"options without help: {missing}"
    assert not unbounded, f"numeric options without a declared range: {unbounded}"


@pytest.mark.parametrize(("words", "option"), CASES, ids=[f"{' '.join(w)} {o}" for w, o in CASES])
def test_bad_numbers_give_one_line_naming_the_option(words, option, tmp_path, capsys, no_work):
    parser = dict((tuple(w), p) for w, p in LEAVES)[tuple(words)]
    kind = dict(numeric_options(parser))[option]
    base = base_argv(words, parser, str(tmp_path))
    for value in BAD:
        argv = [*base, f"{option}={value}"]
        code, err = run_main(argv, capsys)
        try:
            kind(value)
        except argparse.ArgumentTypeError:
            assert_one_line_naming(code, err, option, argv)  # out of the declared range
            continue
        # In range: either the command's own checks refuse it (one line naming the option) or work starts.
        if code != "work" and code != 0:
            assert_one_line_naming(code, err, option, argv)
        assert "Traceback" not in err, (argv, err)


LIST_CASES = [(words, opt) for words, p in LEAVES for opt in LIST_OPTIONS
              if any(opt in a.option_strings for a in p._actions)]


@pytest.mark.parametrize(("words", "option"), LIST_CASES, ids=[f"{' '.join(w)} {o}" for w, o in LIST_CASES])
def test_bad_lists_give_one_line_naming_the_option(words, option, tmp_path, capsys, no_work):
    parser = dict((tuple(w), p) for w, p in LEAVES)[tuple(words)]
    base = base_argv(words, parser, str(tmp_path))
    for value in LIST_OPTIONS[option]:
        if words == ["run"] or (option == "--n" and words[0] == "bench"):
            continue  # swirl run's --n is an integer option (walked above)
        argv = [*base, f"{option}={value}"]
        code, err = run_main(argv, capsys)
        assert_one_line_naming(code, err, option, argv)


def test_parser_class_is_used_everywhere():
    assert all(isinstance(p, Parser) for _, p in LEAVES)

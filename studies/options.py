"""Command-line option values with their allowed ranges, and a parser that reports a bad one in one line.

Every numeric option of ``swirl`` is parsed by a :class:`Number` (``integer(1, 256)``, ``real(0, 1e6)``, ...),
so a value outside its range stops the command before any work with one line on stderr that names the
option in command-line spelling and its allowed range, exit status 2::

    swirl: error: --batch-disks must be an integer >= 1, got 0 (see: swirl study reversal --help)

:class:`Parser` is the ``argparse.ArgumentParser`` of ``swirl`` and of every subcommand (sub-parsers inherit
its class); its :meth:`Parser.error` prints that one line instead of the usage block. :func:`cli_spelling`
turns the API spelling of a few engine messages (``force=True``) into the option a user types.
"""

from __future__ import annotations

import argparse
import functools
import math
import re
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

from reference_dem.scene import MIN_DISK_RADIUS

#: Upper bound of run lengths in drive periods (one option): 10^6 periods are ~4.6 days of the paper's drive,
#: far past any study here; a larger value is a typo, and would otherwise overflow the step counters.
MAX_PERIODS = 1e6
#: Most worker processes a command starts.
MAX_JOBS = 512
#: Most seeds per engine a study runs.
MAX_SEEDS = 10_000


#: A parenthesis that points into the source (a module path, a .py file, a former script name): for the
#: developer reading the docstring, not for the user reading ``--help``.
#: The project's packages, whose dotted names in a parenthesis point into the source.
PACKAGES = r"(?:studies|reference_dem|swirl_pymunk|swirl_box2d|swirl_mujoco)"
_INTERNAL = re.compile(r"[ \n]?\((?:[^()]*?)(?:\b" + PACKAGES + r"\.[\w.]+|\b[\w/]+\.py\b|formerly)[^()]*\)")


@functools.lru_cache(maxsize=1024)
def help_text(doc: str) -> str:
    """A docstring as ``--help`` text: reST markup (````x````, ``:func:`x```) shown as plain text, and
    parentheses pointing into the source (``(studies.sweep)``, ``(formerly python -m ...)``) left out. Cached:
    a process that builds the parser again (tests, scripts) does not redo the regular expressions."""
    doc = re.sub(r":(?:func|class|meth|data|mod|attr|obj):`~?([^`]+)`", r"\1", doc)
    doc = re.sub(r"``([^`]+)``", r"\1", doc)
    doc = _INTERNAL.sub("", doc)
    return re.sub(r"\bstudies\.engines(?:\.ENGINES)?\b", "the engine registry (swirl run --help lists them)", doc)


#: The committed results of this checkout: no command writes here unless ``--out`` names the folder.
COMMITTED_RESULTS = Path(__file__).resolve().parent / "results"
#: Where a command's output goes when ``--out`` is not given: a folder named for the command under this one,
#: in the working directory (e.g. ``swirl-results/study-reversal``).
FRESH_RESULTS = "swirl-results"


def fresh_out(prog: str) -> str:
    """The default ``--out`` of the command ``prog`` ("swirl study reversal" -> swirl-results/study-reversal)."""
    return str(Path(FRESH_RESULTS) / "-".join(prog.split()[1:] or ["swirl"]))


def is_committed(folder: str | Path) -> bool:
    """Is ``folder`` the committed results folder or inside it (or spelled like it, relative to a checkout)?"""
    path = Path(folder)
    if path.parts[:2] == ("studies", "results"):
        return True
    resolved = path.resolve()
    return resolved == COMMITTED_RESULTS or COMMITTED_RESULTS in resolved.parents


class Parser(argparse.ArgumentParser):
    """``ArgumentParser`` whose errors are one line: ``swirl: error: <option> <problem> (see: <prog> --help)``.

    Plain ``type=int`` / ``type=float`` options get the checks of :func:`integer` / :func:`real` (a finite
    number, said in one line), and descriptions (often module docstrings) lose their reST markup. An
    ``--out`` whose default lies in the committed results (``studies/results``) defaults instead to a folder
    named for the command in the working directory (:func:`fresh_out`; the same command again resumes it):
    committed results are written only when ``--out`` names them.
    """

    def parse_known_args(self, args=None, namespace=None):  # noqa: ANN001, ANN201 - argparse's own signature
        self._fresh_out_defaults()
        return super().parse_known_args(args, namespace)

    def _fresh_out_defaults(self) -> None:
        for action in self._actions:
            if action.dest != "out" or action.default is None or not is_committed(action.default):
                continue
            new = fresh_out(self.prog)
            action.default = Path(new) if isinstance(action.default, Path) else new
            # Made on first use and reused after (not a new folder each time): a study resumes there.
            if action.help:
                action.help = re.sub(r"default studies/results[^\s);,]*", f"default {new} in the working "
                                     "directory, used again by the same command (a study resumes there, a "
                                     "benchmark rewrites its tables); the committed results are "
                                     "written only when --out names them", action.help)
            if self.description:  # a docstring's own "(default studies/results/...)" says the same default
                self.description = re.sub(r"default studies/results[^\s);,:]*", f"default {new}", self.description)

    def __init__(self, *args, **kwargs) -> None:  # noqa: ANN002, ANN003 - argparse's own signature
        if isinstance(kwargs.get("description"), str):
            kwargs["description"] = help_text(kwargs["description"])
        super().__init__(*args, **kwargs)
        self.register("type", int, integer())
        self.register("type", float, real())

    def format_help(self) -> str:
        self._fresh_out_defaults()
        # Every numeric option's help states its allowed range (once, whatever its help text already says).
        for action in self._actions:
            kind = self._registry_get("type", action.type, action.type)
            if isinstance(kind, Number) and action.help and kind.describe() not in action.help:
                action.help += f" [{kind.describe()}]"
        return super().format_help()

    def error(self, message: str) -> NoReturn:
        m = re.match(r"argument (\S+?)(?:/\S+)?: (.*)", message, re.S)
        if m:
            option, problem = m.groups()
            message = f"{option} {problem}" if problem.startswith("must") else f"{option}: {problem}"
        message = " ".join(message.split())
        self.exit(2, f"swirl: error: {message} (see: {self.prog} --help)\n")


@dataclass(frozen=True)
class Number:
    """An argparse ``type``: a finite int or float in ``[low, high]`` (``low_open``: ``(low, high]``)."""

    kind: type
    low: float | None = None
    high: float | None = None
    low_open: bool = False

    @property
    def __name__(self) -> str:  # argparse names the type in some messages
        return self.kind.__name__

    def describe(self) -> str:
        """The allowed values in words, e.g. ``an integer >= 1``, ``a number > 0 and <= 1e+06``."""
        what = "an integer" if self.kind is int else "a finite number"
        show = str if self.kind is int else (lambda x: f"{x:g}")
        parts = []
        if self.low is not None:
            parts.append(f"{'>' if self.low_open else '>='} {show(self.low)}")
        if self.high is not None:
            parts.append(f"<= {show(self.high)}")
        return what + (" " + " and ".join(parts) if parts else "")

    def __call__(self, text: str) -> int | float:
        try:
            value = self.kind(text)
        except (TypeError, ValueError):
            raise argparse.ArgumentTypeError(f"must be {self.describe()}, got {text!r}") from None
        if self.kind is float and not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be {self.describe()}, got {text!r}")
        low_bad = self.low is not None and (value <= self.low if self.low_open else value < self.low)
        if low_bad or (self.high is not None and value > self.high):
            raise argparse.ArgumentTypeError(f"must be {self.describe()}, got {text}")
        return value


def integer(low: int | None = None, high: int | None = None) -> Number:
    return Number(int, low, high)


def real(low: float | None = None, high: float | None = None, *, low_open: bool = False) -> Number:
    return Number(float, low, high, low_open)


def out_folder(text: str) -> str:
    """``--out`` of a study or benchmark: a folder (made if missing), not an existing file."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must be a folder name")
    if Path(text).exists() and not Path(text).is_dir():
        raise argparse.ArgumentTypeError(f"must be a folder; {text} is a file")
    return text


def out_folder_path(text: str) -> Path:
    """:func:`out_folder` as a Path (for the options whose value was a Path)."""
    return Path(out_folder(text))


#: The common option values.
JOBS = integer(1, MAX_JOBS)
SEEDS = integer(1, MAX_SEEDS)
PERIODS = real(0, MAX_PERIODS, low_open=True)
SETTLE = real(0, MAX_PERIODS)
DT = real(0, 1.0, low_open=True)
REPEATS = integer(1, 1000)


def engine_list(text: str) -> list[str]:
    """A comma list of registered engine names (``--engines`` of the benches), each checked now: an unknown name
    is one line naming the choices."""
    from studies import engines

    names = [name.strip() for name in text.split(",") if name.strip()]
    if not names:
        raise argparse.ArgumentTypeError(f"no engine names in {text!r}; choose from {', '.join(engines.names())}")
    for name in names:
        try:
            engines.get(name)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    return list(dict.fromkeys(names))


def cli_spelling(message: str, set_option: str = "--set") -> str:
    """An engine message with its API spellings replaced by the options a user types (``force=True`` ->
    ``--set force=true``)."""
    return re.sub(r"\bforce=True\b", f"{set_option} force=true", message)


def first_line(exc: BaseException) -> str:
    """``exc`` as one line (the CLI prints errors as one line)."""
    return " ".join(str(exc).split()) or type(exc).__name__


# ---- helpers the studies share with `swirl` (subcommands, --set items, engine configs) ----------------

#: Command-line ranges of the Scene options (CGS). Scene checks signs and the physics (overdamping, the disk
#: fitting the dish); these bounds keep a typo from reaching the engines (a 1e300 cm dish overflows the cell
#: list, a 1e-300 cm disk divides by zero): a few decades around the paper's values on both sides.
SCENE_RANGES = {
    "n": integer(1, 10_000), "dish_radius": real(0, 1e3, low_open=True), "amplitude": real(0, 1e3),
    "frequency": real(0, 1e3, low_open=True), "sense": integer(-1, 1), "disk_radius": real(MIN_DISK_RADIUS, 1e3),
    "density": real(0, 1e3, low_open=True), "inertia_factor": real(0, 1, low_open=True),
    "stiffness": real(0, 1e15, low_open=True), "gamma_n": real(0, 1e9), "gamma_t": real(0, 1e9),
    "mu_disk": real(0, 100), "mu_wall": real(0, 100),
}  # fmt: skip
def add_command(group: argparse._SubParsersAction, name: str, doc: str | None, help_: str,
                func: Callable[[argparse.Namespace], int], epilog: str = "") -> argparse.ArgumentParser:
    """Add subcommand ``name`` to ``group`` (e.g. the sub-parsers of ``swirl study``): one line of ``help_``
    in the group's list, the module docstring ``doc`` (+ ``epilog``) as its ``--help``, run by ``func``."""
    p = group.add_parser(name, help=help_, description=help_text(doc or help_) + epilog,
                         formatter_class=argparse.RawDescriptionHelpFormatter)
    p.set_defaults(func=func)
    return p


def add_plot_command(group: argparse._SubParsersAction, name: str, doc: str | None, help_: str,
                     draw: Callable[..., list], folder_help: str) -> argparse.ArgumentParser:
    """A ``swirl plot NAME FOLDER`` command: ``draw(Path(folder))`` returns the files written, printed."""

    def cmd(args: argparse.Namespace) -> int:
        from pathlib import Path

        for path in draw(Path(args.folder)):
            print(path)
        return 0

    p = add_command(group, name, doc, help_, cmd)
    p.add_argument("folder", help=folder_help)
    return p


def parse_settings(items: Sequence[str]) -> dict[str, str]:
    out = {}
    for item in items:
        if "=" not in item:
            raise ValueError(f"--set expects KEY=VALUE, got {item!r}")
        key, value = item.split("=", 1)
        out[key.strip()] = value.strip()
    return out


def engine_config(engine: Any, items: Sequence[str], dt: float | None, set_option: str = "--set",
                  dt_option: str = "--dt") -> Any:
    """``engine``'s config from ``--set KEY=VALUE`` items and ``--dt``; both setting dt is refused (one line)."""
    settings = parse_settings(items)
    if dt is not None and "dt" in settings:
        raise ValueError(f"{set_option} dt={settings['dt']} and {dt_option} {dt:g} both set the time step; give one")
    return engine.make_config(settings, dt=dt)


def warn_unused(engine: Any, config: Any, fields: Sequence[str], spell: Callable[[str], str]) -> None:
    """One warning per Scene field in ``fields`` (those the user set) that ``engine`` with ``config`` does not
    read; ``spell`` names the field as the user gave it (an option, a cell)."""
    for name in engine.scene_fields_unused(config):
        if name in fields:
            warnings.warn(f"{spell(name)} has no effect on engine {engine.name} with these settings: its contact "
                          f"law does not read Scene.{name}", stacklevel=2)

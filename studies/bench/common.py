"""What every benchmark shares: the results folder, the machine note, the notes-keeping writer, the interleaved
timer."""

from __future__ import annotations

import argparse
import gc
import os
from collections.abc import Callable, Mapping
from pathlib import Path

import pandas as pd

from reference_dem.atomic import atomic_write_text
from studies.markdown import md_table

#: The committed results folder (studies/results).
RESULTS = Path(__file__).resolve().parents[1] / "results"
#: The committed benchmarks, one folder per family (studies/results/bench/<family>/).
BENCH = RESULTS / "bench"


def bench_folder(name: str) -> Path:
    """The committed folder of the benchmark family ``name`` (``studies/results/bench/<name>``): the default
    ``--out`` of the family's commands (the parser turns it into a fresh folder unless --out names it)."""
    return BENCH / name


def out_help(name: str) -> str:
    """The ``--out`` help of a benchmark of the family ``name``."""
    return f"output folder (default studies/results/bench/{name})"


def table(df: pd.DataFrame, digits: int = 3, index: bool = False) -> str:
    """A markdown table of ``df`` with ``digits`` significant digits (studies.markdown.md_table)."""
    return md_table(df, index=index, digits=digits)


def output(out: str | Path, stem: str, quick: bool) -> tuple[Path, str]:
    """The output folder (created) and the file prefix ``stem`` (``stem_quick`` for a quick run)."""
    path = Path(out)
    path.mkdir(parents=True, exist_ok=True)
    return path, stem + ("_quick" if quick else "")


def machine_note() -> str:
    try:
        load = os.getloadavg()
        return f"{os.cpu_count()} cores, load average {load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f} (1/5/15 min)"
    except OSError:  # pragma: no cover
        return f"{os.cpu_count()} cores"


def interleaved(runs: Mapping[str, Callable[[], float]], repeats: int) -> dict[str, list[float]]:
    """Each callable of ``runs`` (one timed run each, returning its seconds) ``repeats`` times: in round r the
    order starts at the r-th callable and wraps round, a ``gc.collect()`` before each call, so a slow phase of a
    shared machine falls on every variant alike. name -> the ``repeats`` times, in the order they were taken."""
    out: dict[str, list[float]] = {k: [] for k in runs}
    keys = list(runs)
    for r in range(repeats):
        for k in keys[r % len(keys):] + keys[: r % len(keys)]:
            gc.collect()
            out[k].append(runs[k]())
    return out


def page(title: str, command: str, rev: str, start: str, end: str, caveat: str, body: str) -> str:
    """A benchmark page's text: its title, the command and git revision, the machine (:func:`machine_note` at the
    start and the end) with why its numbers scatter (``caveat``), then ``body`` (the method and the tables)."""
    return (f"# {title}\n\nCommand: `{command}`; git revision {rev}.\nMachine: {start} at the start, {end} at the "
            f"end (shared with other sessions: {caveat}).\n\n{body}\n")


def size_list(allowed: tuple[int, ...]) -> Callable[[str], tuple[int, ...]]:
    """An argparse type for ``--ns``: a comma list out of ``allowed``, sorted; argparse's one line naming the
    option and the choices otherwise."""
    def parse(text: str) -> tuple[int, ...]:
        try:
            got = tuple(sorted({int(x) for x in text.split(",") if x.strip()}))
        except ValueError:
            got = ()
        if not got or set(got) - set(allowed):
            raise argparse.ArgumentTypeError(f"must be a comma list out of {','.join(map(str, allowed))}, "
                                             f"got {text!r}")
        return got
    return parse


def command(argv_tail: str) -> str:
    return "swirl bench " + argv_tail


NOTES_MARK = "<!-- notes: text below this line is kept when the benchmark rewrites the file -->"


def write_keeping_notes(path: Path, text: str) -> None:
    """Write ``text``, keeping a hand-written tail after NOTES_MARK from the previous version."""
    tail = ""
    if path.exists():
        old = path.read_text()
        if NOTES_MARK in old:
            tail = old.split(NOTES_MARK, 1)[1]
    atomic_write_text(path, text.rstrip("\n") + "\n\n" + NOTES_MARK + tail.rstrip("\n") + "\n")

"""The one reader of a study's ``runs.csv``: every command that uses its rows (a study's resume, ``swirl show``,
``swirl report``, ``swirl plot``, the summaries, ``examples/read_study.py``) keeps the same rows and drops the
same ones, each with a warning naming the file and the line.

A line of a table is dropped when it is

* **torn**: no end of line (a run cut short while its row was written), or another number of fields than
  the header's;
* **duplicated**: the same key (cell tags, start, engine, N, seed) as an earlier row, which is kept;
* **wrongly typed**, column by column (:data:`RUN_KINDS`; a column not named there is free text):

  ============================  ======================================================================
  ``n``                         an integer >= 1, written as one (``1.0`` is not an N)
  ``seed``                      an integer >= 0, written as one
  ``engine``                    not empty
  ``status``                    ``ok`` or ``error: <message>``
  ``periods``                   a finite number > 0 [drive periods]
  ``settle``                    a finite number >= 0 [drive periods]
  ``dt``, ``wall_s``            a finite number >= 0 [s], or empty
  ``steps``                     an integer >= 0, or empty
  observables (``f``, ``D``...)  a finite number, or empty (``nan`` reads as empty). A row with status
                                ``error: ...`` has them empty, and an ``ok`` row may too where the
                                observable is undefined (f of one disk, errors of runs < 2 periods);
                                ``inf`` is never a measurement
  ``config``                    a JSON object, or empty
  ============================  ======================================================================

  The floor study's hops and floor penetration (``airborne_fraction``, ``max_hop``, ...: a floor run's
  ``reference_dem.floor_contact.KEYS``) are typed as the observables.

* **foreign** (:func:`foreign_reason`, the rows a folder's own records cannot have made): an engine not in
  the registry (``studies.engines.ENGINES``) or not among the folder's recorded engines, an N or seed
  outside the ones ``settings.json`` and ``provenance.json`` record, a cell that is not one of the folder's
  cells, another scene, run length or start protocol than the folder's. A study's resume refuses such a row
  (it is no damage a rerun can repair: someone put it there); the read-only commands drop it with a
  warning.

Where a folder records no N (or no seeds), they are not checked: only the typing above applies.
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
import sys
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from reference_dem.floor_contact import KEYS as FLOOR_KEYS
from reference_dem.observables import SUMMARY_KEYS

__all__ = ["RUN_KINDS", "FolderGrid", "Parsed", "foreign_reason", "folder_grid", "format_cell", "parse_lines",
           "read_table", "warn_dropped"]

#: What each column of a study table must hold (the module docstring's table); the key of a kind in ``_CHECKS``.
RUN_KINDS: dict[str, str] = {
    "n": "int>=1", "seed": "int>=0", "engine": "text", "status": "status", "periods": "float>0",
    "settle": "float>=0", "dt": "float>=0?", "wall_s": "float>=0?", "steps": "int>=0?", "config": "json?",
    **{k: "float?" for k in SUMMARY_KEYS},
    **{k: "float?" for k in FLOOR_KEYS},  # the floor study's hops and floor penetration
}  # fmt: skip

_INT = re.compile(r"[+-]?[0-9]+")


def _as_int(text: str, low: int) -> str | None:
    if not _INT.fullmatch(text.strip()):
        return "not an integer"
    return None if int(text) >= low else f"not an integer >= {low}"


def _as_float(text: str, low: float | None, *, nan_ok: bool = False, above: bool = False) -> str | None:
    """Why ``text`` is not a finite number (>= ``low``, or > it with ``above``), or None; ``nan_ok``: NaN
    is no value (an observable the run could not define), not an error."""
    try:
        x = float(text)
    except ValueError:
        return "not a finite number"
    if math.isnan(x):
        return None if nan_ok else "not a number"
    if not math.isfinite(x):
        return "not a finite number"
    if low is not None and (x <= low if above else x < low):
        return f"not a finite number {'>' if above else '>='} {low:g}"
    return None


def _check(kind: str, text: str) -> str | None:
    """Why ``text`` is not a value of ``kind`` (``RUN_KINDS``), or None. A kind ending in ``?`` may be empty."""
    if kind.endswith("?"):
        if text == "":
            return None
        kind = kind[:-1]
    elif text == "" and kind != "text":
        return "empty"
    if kind == "text":
        return "empty" if not text.strip() else None
    if kind == "status":
        return None if text == "ok" or text.startswith("error") else "neither ok nor error: ..."
    if kind.startswith("int>="):
        return _as_int(text, int(kind[5:]))
    if kind.startswith("float>="):
        return _as_float(text, float(kind[7:]))
    if kind.startswith("float>"):
        return _as_float(text, float(kind[6:]), above=True)
    if kind == "float":
        return _as_float(text, None, nan_ok=True)
    if kind == "json":
        try:
            value = json.loads(text)
        except ValueError:
            return "not JSON"
        return None if isinstance(value, dict) else "not a JSON object"
    raise AssertionError(f"unknown column kind {kind!r}")  # pragma: no cover


def row_problem(row: Mapping[str, str], kinds: Mapping[str, str]) -> str | None:
    """The first column of ``row`` that is not of its kind, as ``"n '1.0': not an integer"``, or None."""
    for col, kind in kinds.items():
        if col in row:
            why = _check(kind, row[col])
            if why:
                shown = row[col] if len(row[col]) <= 24 else row[col][:21] + "..."
                return f"{col} {shown!r}: {why}"
    return None


@dataclass
class Parsed:
    """A table's rows as text: ``rows`` the kept ones (header columns plus ``missing`` ones, empty), with
    ``lines`` their line numbers in the file (the header is line 1); ``dropped`` (line, reason) pairs."""

    header: list[str]
    rows: list[dict[str, str]]
    lines: list[int]
    dropped: list[tuple[int, str]]


def parse_lines(lines: Sequence[str], header: Sequence[str], key: Sequence[str], kinds: Mapping[str, str],
                missing: Sequence[str] = ()) -> Parsed:
    """The data ``lines`` (each with its end of line; the header is not among them) checked as the module
    docstring says: torn, wrongly typed, then duplicated (so that a torn or mistyped row never shadows a good
    one of the same key)."""
    good: list[dict[str, str]] = []
    where: list[int] = []
    dropped: list[tuple[int, str]] = []
    seen: dict[tuple[str, ...], int] = {}
    for k, line in enumerate(lines, start=2):
        fields = next(csv.reader([line]), [])
        if not line.endswith(("\n", "\r")):
            dropped.append((k, "torn: no end of line, a run cut short while its row was written"))
            continue
        if len(fields) != len(header):
            dropped.append((k, f"torn: {len(fields)} fields, the header has {len(header)}"))
            continue
        row = {c: "" for c in missing} | dict(zip(header, fields, strict=True))
        why = row_problem(row, kinds)
        if why:
            dropped.append((k, f"wrongly typed: {why}"))
            continue
        ident = tuple(row.get(c, "") for c in key)
        if ident in seen:  # e.g. two processes writing one folder (before folders had a lock)
            dropped.append((k, f"duplicate of line {seen[ident]} (same {', '.join(key)}; the first is kept)"))
            continue
        seen[ident] = k
        good.append(row)
        where.append(k)
    return Parsed(list(header), good, where, dropped)


def warn_dropped(path: Path, dropped: Sequence[tuple[int, str]], what: str = "dropped") -> None:
    """One warning line on stderr naming ``path`` and each dropped line (the first five, then a count)."""
    if not dropped:
        return
    shown = "; ".join(f"line {k}: {why}" for k, why in dropped[:5])
    more = f"; and {len(dropped) - 5} more" if len(dropped) > 5 else ""
    print(f"warning: {path}: {what} {len(dropped)} row(s) ({shown}{more})", file=sys.stderr)


def read_table(path: Path, key: Sequence[str] | None = None, kinds: Mapping[str, str] = RUN_KINDS) -> Parsed:
    """``path`` read and checked (nothing is written). ``key`` defaults to a study table's: the columns before
    ``engine`` (the cell's tags), ``start``, ``engine``, ``n``, ``seed``. A ValueError naming the file if it
    cannot be read or has no complete header line."""
    try:
        text = Path(path).read_text()
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not a readable study table (not text: {exc.reason})") from None
    lines = text.splitlines(keepends=True)
    if not lines or not lines[0].endswith(("\n", "\r")):
        raise ValueError(f"{path}: cut inside its header line (no complete row): delete it and rerun the study")
    header = next(csv.reader([lines[0]]), [])
    if key is None:
        tags = header[: header.index("engine")] if "engine" in header else []
        key = [*tags, *(c for c in ("start", "engine", "n", "seed") if c in header)]
    return parse_lines(lines[1:], header, key, kinds)


def rows_text(parsed: Parsed, rows: Iterable[dict[str, str]] | None = None) -> str:
    """The CSV text of the header and ``rows`` (default the kept rows), for ``pandas.read_csv``."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(parsed.header)
    for row in parsed.rows if rows is None else rows:
        writer.writerow([row.get(c, "") for c in parsed.header])
    return buf.getvalue()


# ---- the folder's grid: what its own records say its rows can be --------------------------------------


@dataclass(frozen=True)
class FolderGrid:
    """What a folder's ``settings.json`` and ``provenance.json`` record (None: not recorded, not checked).

    ``engines``: the engines with recorded settings; ``ns``: every N an invocation ran or was asked for;
    ``seeds``: per engine (key ``""``: every engine), the seeds likewise; ``cells``: the tag dicts of a
    grid's cells; ``scene``: a reversal study's changed Scene fields (its rows' tag columns); ``starts``: the
    start protocols; ``periods``, ``settle``: the run length [drive periods]."""

    engines: frozenset[str] | None = None
    ns: frozenset[int] | None = None
    seeds: Mapping[str, frozenset[int]] | None = None
    cells: tuple[Mapping[str, str], ...] | None = None
    scene: Mapping[str, str] | None = None
    starts: frozenset[str] | None = None
    periods: float | None = None
    settle: float | None = None


def _ints(values: Any) -> set[int] | None:
    if isinstance(values, list) and all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return set(values)
    return None


def format_cell(value: Any) -> str:
    """A value as the results tables (studies.table) write it into a CSV cell (NaN and None empty, floats
    round-tripping)."""
    if value is None:
        return ""
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    if isinstance(value, (dict, list, tuple)):
        return json.dumps(value, sort_keys=True)
    return str(value)


_cell = format_cell


def folder_grid(folder: Path) -> FolderGrid:
    """The :class:`FolderGrid` of ``folder`` from its ``settings.json`` and ``provenance.json`` (a file that is
    missing or unreadable records nothing: the commands that need it refuse it themselves)."""
    def load(name: str) -> Any:
        try:
            return json.loads((Path(folder) / name).read_text())
        except (OSError, UnicodeDecodeError, ValueError):
            return None

    s = load("settings.json")
    s = s if isinstance(s, dict) else {}
    prov = load("provenance.json")
    records = [s, *(e for e in (prov if isinstance(prov, list) else []) if isinstance(e, dict))]
    ns: set[int] | None = None
    seeds: dict[str, set[int]] | None = None
    gap_n = gap_seeds = False  # an invocation that made rows without recording its N (seeds): an older version
    for k, rec in enumerate(records):
        made_rows = k > 0 and rec.get("runs", 1) != 0
        got = _ints(rec.get("n"))
        if got is not None:
            ns = (ns or set()) | got
        gap_n |= made_rows and "n" not in rec
        given = rec.get("seeds")
        per = {"": _ints(given)} if isinstance(given, list) else (
            {e: _ints(v) for e, v in given.items()} if isinstance(given, dict) else {})
        for e, v in per.items():
            if v is not None:
                seeds = seeds or {}
                seeds[e] = seeds.get(e, set()) | v
        gap_seeds |= made_rows and "seeds" not in rec
    # settings.json's N and seeds are widened by every run that adds some (studies.table.check_settings), so
    # they cover such gaps; without them the grid is not known, and not checked.
    if gap_n and _ints(s.get("n")) is None:
        ns = None
    if gap_seeds and not isinstance(s.get("seeds"), list):
        seeds = None
    block = s.get("engines") if isinstance(s.get("engines"), dict) else s.get("configs")
    cells = s.get("cells")
    cell_tags = tuple({k: _cell(v) for k, v in c.get("tags", {}).items()} for c in cells
                      if isinstance(c, dict) and isinstance(c.get("tags"), dict)) if isinstance(cells, list) else None
    scene = s.get("scene")
    starts = s.get("starts") if isinstance(s.get("starts"), list) else (
        [s.get("start", "crystal")] if s else None)
    if starts is not None and isinstance(cells, list):  # a cell's own start protocol (studies.sweep.Cell.start)
        starts = [*starts, *(c["start"] for c in cells if isinstance(c, dict) and isinstance(c.get("start"), str))]

    def number(key: str) -> float | None:
        v = s.get(key)
        return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None

    return FolderGrid(
        engines=frozenset(block) if isinstance(block, dict) else None, ns=frozenset(ns) if ns is not None else None,
        seeds={e: frozenset(v) for e, v in seeds.items()} if seeds is not None else None, cells=cell_tags or None,
        scene={k: _cell(v) for k, v in scene.items()} if isinstance(scene, dict) and scene else None,
        starts=frozenset(str(x) for x in starts) if starts else None, periods=number("periods"),
        settle=number("settle"),
    )  # fmt: skip


def foreign_reason(row: Mapping[str, str], grid: FolderGrid) -> str | None:
    """Why a (well-typed) row cannot belong to the folder whose records are ``grid``, or None."""
    from . import engines

    name = row.get("engine", "")
    if name not in engines.ENGINES:
        return f"engine {name!r} is not a registered engine ({', '.join(engines.ENGINES)})"
    if grid.engines is not None and name not in grid.engines:
        return f"engine {name} has no settings in the folder (it records {', '.join(sorted(grid.engines))})"
    if grid.ns is not None and row.get("n") and int(row["n"]) not in grid.ns:
        return f"N = {row['n']} is not among the folder's N ({_span(grid.ns)})"
    if grid.seeds is not None and row.get("seed"):
        allowed = grid.seeds.get(name, frozenset()) | grid.seeds.get("", frozenset())
        if int(row["seed"]) not in allowed:
            return f"seed {row['seed']} is not among the folder's seeds of {name} ({_span(allowed) or 'none'})"
    if grid.cells is not None and not any(all(row.get(k) == v for k, v in c.items()) for c in grid.cells):
        tags = sorted({k for c in grid.cells for k in c})
        shown = ", ".join(f"{k} {row.get(k, '')!r}" for k in tags)
        return f"cell ({shown}) is not one of the folder's cells"
    if grid.scene is not None:
        for k, v in grid.scene.items():
            if k in row and row[k] != v:
                return f"scene field {k} = {row[k]}, the folder's {v}"
    if grid.starts is not None and (row.get("start") or "crystal") not in grid.starts:
        return f"start {row.get('start')}, the folder's {', '.join(sorted(grid.starts))}"
    for col, want in (("periods", grid.periods), ("settle", grid.settle)):
        if want is not None and row.get(col) and float(row[col]) != want:
            return f"{col} {row[col]}, the folder's {want:g}"
    return None


def _span(values: Iterable[int]) -> str:
    """``1-42`` or ``0, 3, 7``: a set of integers in a few characters."""
    v = sorted(values)
    if not v:
        return ""
    if v == list(range(v[0], v[-1] + 1)) and len(v) > 2:
        return f"{v[0]}-{v[-1]}"
    return ", ".join(map(str, v[:8])) + (", ..." if len(v) > 8 else "")

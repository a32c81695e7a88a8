"""Resumable result tables: one CSV row per finished run, appended and synced as it completes.

A sweep writes ``settings.json`` beside its table. Rerunning with the same settings skips the rows
already present; different settings are refused (so a table never mixes two studies). A row cut short
by a crash (no final newline or the wrong number of fields), a duplicated one and, with ``kinds``, a wrongly
typed one are dropped on the next open, with a warning naming the lines (``studies.rows``, the one reader).
A table written by an older version with fewer columns resumes: its rows get the new columns empty, with
one warning naming them (a table with a column this study does not know is refused).
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from reference_dem.atomic import UnsafePath, WriteError, atomic_write_text, no_follow, refuse_link

from . import signals

# format_cell lives with the reader (rows.py) so that the reader needs nothing from this writer.
from .rows import format_cell, parse_lines, warn_dropped


class TableError(ValueError):
    """A results table or its settings file is malformed or belongs to another study."""


def git_revision() -> str:
    """The current git commit (with ``-dirty`` if the tree has changes), or "unknown"."""
    here = Path(__file__).resolve().parent
    try:
        rev = subprocess.run(
            ["git", "rev-parse", "--short=12", "HEAD"], cwd=here, capture_output=True, text=True, timeout=5
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"], cwd=here, capture_output=True, text=True,
            timeout=5,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return (rev + ("-dirty" if dirty else "")) if rev else "unknown"


@contextlib.contextmanager
def provenance(folder: Path, argv: Sequence[str] | None = None, git_rev: str | None = None,
               **extra: Any) -> Iterator[dict[str, Any]]:
    """Append this invocation (command line, git revision, start time, ``extra``) to ``folder/provenance.json``
    at once, and its wall time on exit. An invocation ended by Ctrl-C, SIGTERM or an error is marked
    ``"interrupted"`` (with the exception's name) and keeps ``"finished_runs"``, which the caller counts up in
    the yielded entry as rows arrive. Enter it only when there is work: a run with nothing to do should
    leave the folder untouched."""
    path = folder / "provenance.json"
    entries = read_provenance(path)
    entry = {"command": " ".join(["swirl", *(sys.argv[1:] if argv is None else argv)]),
             "git_rev": git_revision() if git_rev is None else git_rev, "started": time.strftime("%F %T"), **extra}
    entries.append(entry)
    atomic_write_text(path, json.dumps(entries, indent=2) + "\n")
    t0 = time.perf_counter()
    _OPEN[os.path.realpath(folder)] = entry
    try:
        yield entry
    except BaseException as exc:
        entry["interrupted"] = "KeyboardInterrupt (Ctrl-C or SIGTERM)" if signals.interruption(exc) else \
            f"{type(exc).__name__}: {' '.join(str(exc).split())[:200]}"
        entry.setdefault("finished_runs", 0)
        raise
    finally:
        _OPEN.pop(os.path.realpath(folder), None)
        entry["wall_s"] = round(time.perf_counter() - t0, 1)
        _write_entries(path, entries, quiet="interrupted" in entry)


def _write_entries(path: Path, entries: list[dict[str, Any]], quiet: bool = False) -> None:
    """Replace ``path`` by ``entries`` (atomically); with ``quiet``, a failed write is not raised: an error is
    on its way out already (e.g. the full disk that stopped the rows), which names its own file."""
    try:
        atomic_write_text(path, json.dumps(entries, indent=2) + "\n")
    except WriteError:
        if not quiet:
            raise


#: The provenance entry being written per folder (``provenance`` is open): derived files written meanwhile are
#: recorded in it (``studies.derived``) rather than in an entry of their own.
_OPEN: dict[str, dict[str, Any]] = {}


def open_entry(folder: Path) -> dict[str, Any] | None:
    """The entry of the invocation now recording in ``folder/provenance.json``, or None."""
    return _OPEN.get(os.path.realpath(folder))


def read_provenance(path: Path) -> list[dict[str, Any]]:
    """The entries of a ``provenance.json`` (none if it does not exist); a TableError naming the file if it
    cannot be read or is not a JSON list."""
    if not path.exists():
        return []
    try:
        entries = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise TableError(f"{path}: unreadable provenance file ({' '.join(str(exc).split())}); move it away "
                         "(it only records past invocations) to go on") from None
    if not isinstance(entries, list):
        raise TableError(f"{path}: not a provenance file (a JSON list of invocations); move it away to go on")
    return entries


_fmt = format_cell


def _flatten(d: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def _cells_with_new_engines(stored: dict[str, Any], clean: dict[str, Any]) -> dict[str, Any]:
    """``stored`` with, in each of its grid cells, the config of every engine that the cells name now but the
    folder never ran (absent from its stored ``configs`` and from that cell): an engine that gained the study's
    mode since the folder was written (e.g. a floor mode) is a whole engine added, a warning like any other
    added engine, not a conflict. Cells are matched by their tags and start; any other difference is left for
    the comparison to refuse."""
    old, new = stored.get("cells"), clean.get("cells")
    if not (isinstance(old, list) and isinstance(new, list) and len(old) <= len(new)):
        return stored  # cells beyond the stored ones are new (check_settings' extend): compared as a whole
    ran = set(stored.get("configs") or {}) if isinstance(stored.get("configs"), dict) else set()
    out = []
    for o, n in zip(old, new[:len(old)], strict=True):
        if not (isinstance(o, dict) and isinstance(n, dict) and isinstance(o.get("config"), dict)
                and isinstance(n.get("config"), dict) and o.get("tags") == n.get("tags")
                and o.get("start") == n.get("start") and isinstance(o.get("engines"), list)
                and isinstance(n.get("engines"), list)):
            return stored
        extra = [e for e in n["config"] if e not in o["config"] and e not in ran]
        if extra and [e for e in n["engines"] if e not in extra] == o["engines"]:
            o = {**o, "config": {**o["config"], **{e: n["config"][e] for e in extra}}, "engines": n["engines"]}
        out.append(o)
    return {**stored, "cells": out}


def _merge(base: dict[str, Any], extra: dict[str, Any]) -> dict[str, Any]:
    """``base`` with the keys of ``extra`` it lacks added, recursively (``base`` wins where both have one)."""
    out = dict(base)
    for k, v in extra.items():
        if k not in out:
            out[k] = v
        elif isinstance(out[k], dict) and isinstance(v, dict):
            out[k] = _merge(out[k], v)
    return out


def _write_settings(path: Path, settings: dict[str, Any]) -> None:
    atomic_write_text(path, json.dumps(settings, indent=2, sort_keys=True) + "\n")


def check_settings(folder: Path, settings: dict[str, Any],
                   upgrade: Callable[[dict[str, Any]], dict[str, Any]] | None = None,
                   tables: Sequence[str] = ("runs.csv",), defer: bool = False,
                   grow: Sequence[str] = (), extend: Sequence[str] = ()) -> Callable[[], None]:
    """Write ``settings.json`` in a new folder; in an existing one, refuse settings that differ.

    A setting that exists now but not in the stored file (a field added by a newer version of an engine
    config, whose default keeps the old behaviour, or a whole engine run in the folder for the first time)
    is reported as a warning, not refused, and added to the stored file, so that it records every setting
    its rows were made with. An engine stored in the file but not run now (``--engines`` naming a subset) is
    no conflict. ``upgrade``, if given, reads the stored settings of an older version in today's shape
    before comparing (the file is left in its old shape unless settings are added). A folder whose
    ``tables`` hold rows but which has no settings file is refused: what made those rows is unknown.

    ``grow`` names settings that only add rows (the N values, the seeds): never a conflict. One the stored
    file records as a list is widened to the union of both (more N or seeds extend a finished study, and the
    file keeps naming every N and seed its rows have); one it does not record stays out of it (a grid's N
    and seeds are recorded in provenance.json only).

    ``extend`` names list settings that may gain items at their end (a grid's cells: the floor study's cells at
    other floor frictions): the stored items must come first, unchanged, so a changed cell is still refused.

    Returns the function that writes the file (a no-op if nothing changes); with ``defer`` it is not called
    here, so a caller that finds nothing to do writes nothing.
    """
    path = folder / "settings.json"
    clean = json.loads(json.dumps(settings, sort_keys=True, default=str))

    def nothing() -> None:
        return None

    if path.exists():
        try:
            raw = json.loads(path.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise TableError(f"{path}: corrupt settings file ({exc}); move it away to start afresh") from exc
        if not isinstance(raw, dict):  # `[]` or `null` ended in an AttributeError traceback
            kind = {list: "an array", type(None): "null", str: "a string", bool: "a boolean"}.get(type(raw), "a number")
            raise TableError(f"{path}: corrupt settings file (JSON {kind}, not an object of settings); move it "
                             "away to start afresh")
        stored = upgrade(raw) if upgrade is not None and isinstance(raw, dict) else raw
        grown, unlisted = {}, set()
        for k in grow:
            if isinstance(stored.get(k), list) and isinstance(clean.get(k), list):
                union = sorted(set(stored[k]) | set(clean[k]))
                if union != stored[k]:
                    grown[k] = union
                clean[k] = union
            else:
                clean.pop(k, None)
                unlisted.add(k)
        stored = _cells_with_new_engines({**stored, **grown}, clean)
        for k in extend:
            old_l, new_l = stored.get(k), clean.get(k)
            if isinstance(old_l, list) and isinstance(new_l, list) and new_l[:len(old_l)] == old_l != new_l:
                grown[k] = stored[k] = new_l
        old = _flatten({k: v for k, v in stored.items() if k not in unlisted})
        now = _flatten(clean)
        running = {k.split(".")[1] for k in now if k.startswith("engines.") and k.count(".") >= 2}

        def not_run(k: str) -> bool:
            return k.startswith("engines.") and k.count(".") >= 2 and k.split(".")[1] not in running

        diff = sorted(k for k in set(old) | set(now) if k in old and not not_run(k) and old.get(k) != now.get(k))
        added = sorted(set(now) - set(old))
        if diff:
            detail = "; ".join(f"{k}: stored {old.get(k)!r}, now {now.get(k)!r}" for k in sorted(diff + added))
            raise TableError(
                f"{folder} holds a sweep with other settings ({detail}). Rerun with the stored settings to "
                "resume, or choose another --out folder."
            )
        if grown and not added:
            said = [f"{k} now {len(v)}, the new at the end" if k in extend else f"{k} now {v}"
                    for k, v in grown.items()]
            # Deferred (a study's run): written when its runs start, never by an --estimate, so not "extended".
            print(f"{path}: {'grows' if defer else 'extended'} ({', '.join(said)})"
                  + ("; written when the runs start" if defer else ""), file=sys.stderr)

            def widen() -> None:
                _write_settings(path, stored)

            if not defer:
                widen()
            return widen
        if not added:
            return nothing
        print(f"warning: {path} predates the settings {added}; resuming with their current values "
              f"{[now[k] for k in added]} (added to {path.name} when a run is made)", file=sys.stderr)

        def write() -> None:
            _write_settings(path, _merge(stored, clean))
    else:
        for k in grow:  # recorded as a list (the N values, a seed list), else in provenance.json only
            if not isinstance(clean.get(k), list):
                clean.pop(k, None)
        for name in tables:
            rows = _data_lines(folder / name)
            if rows:
                raise TableError(f"{folder / name} holds {rows} row(s) but {folder} has no settings.json, so what "
                                 "made them is unknown and the folder cannot be resumed: restore settings.json, or "
                                 f"move {name} away, or choose another --out folder")

        def write() -> None:
            folder.mkdir(parents=True, exist_ok=True)
            _write_settings(path, clean)
    if not defer:
        write()
    return write


def _data_lines(path: Path) -> int:
    """The number of lines after the header of a table file (0 if it does not exist)."""
    try:
        with open(path, "rb") as fh:
            return max(sum(1 for _ in fh) - 1, 0)
    except FileNotFoundError:
        return 0


class ResultTable:
    """Append-only CSV with fixed ``columns``; rows are identified by the ``key`` columns. ``derived``: columns
    the caller fills from a row's other columns after loading (e.g. a sweep's ``engine_code`` from ``engine``),
    so a table that predates them is not said to leave them empty. ``kinds``: what each column must hold
    (``studies.rows.RUN_KINDS`` for a study's runs.csv); a row that does not is dropped on loading."""

    def __init__(self, path: str | Path, columns: Sequence[str], key: Sequence[str],
                 derived: Sequence[str] = (), kinds: Mapping[str, str] | None = None) -> None:
        self.path = Path(path)
        self.columns = list(columns)
        self.key = list(key)
        self.derived = list(derived)
        self.kinds = dict(kinds or {})
        self.rows: list[dict[str, str]] = []
        self.lines: list[int] = []
        self._stale_header = self._dropped = False
        refuse_link(self.path)  # rows would be appended wherever it points
        if self.path.exists():
            self._load()
        else:  # the file (with its header) is made with the first row: a table nothing is added to is not made
            self._stale_header = True

    def _load(self) -> None:
        try:
            text = self.path.read_text()
        except OSError as exc:
            raise TableError(f"{self.path}: cannot be read ({exc.strerror or exc}); check its permissions, or choose "
                             "another --out folder") from None
        except UnicodeDecodeError as exc:
            raise TableError(
                f"{self.path}: not a text CSV table ({exc}); move it away to start afresh, "
                "or choose another --out folder"
            ) from exc
        lines = text.splitlines(keepends=True)
        if not lines:  # an empty file gets its header with the first row (a reader writes nothing)
            self._stale_header = True
            return
        header = next(csv.reader([lines[0]]))
        unknown = [c for c in header if c not in self.columns]
        if unknown or len(set(header)) != len(header) or not set(self.key) <= set(header):
            raise TableError(
                f"{self.path}: columns {header[:6]}... differ from this study's {self.columns[:6]}...; "
                "it was written by another study or version: choose another --out folder"
            )
        missing = [c for c in self.columns if c not in header]
        if missing:
            # A table from a version with fewer columns (an observable or column added since): its rows
            # keep their values, the new columns are empty for them; the file gets the new header (rewritten
            # atomically) before the first new row is appended, and not at all if nothing is appended.
            empty = [c for c in missing if c not in self.derived]
            filled = [c for c in missing if c in self.derived]
            said = [f"its rows resume with {empty} empty"] if empty else []
            said += [f"{filled} filled from each row's other columns"] if filled else []
            print(f"warning: {self.path} predates the columns {missing}; {'; '.join(said)}", file=sys.stderr)
        # The one reader of study tables (studies.rows): torn, wrongly typed (``kinds``) and duplicated rows
        # are dropped, with one warning naming the file and each line (a torn row is redone; a duplicate's
        # first row is kept). The file is rewritten without them only before the first row is appended, as
        # a stale header is: a reader (show, report, plot, an --estimate) takes no lock and must not write.
        parsed = parse_lines(lines[1:], header, self.key, self.kinds, missing)
        self._stale_header = header != self.columns or bool(parsed.dropped)
        self._dropped = bool(parsed.dropped)
        warn_dropped(self.path, parsed.dropped)
        self.rows = parsed.rows
        #: The line of each row in the file as it now is (the header is line 1).
        self.lines = parsed.lines

    def repair(self) -> None:
        """Rewrite the file without the rows dropped on loading (atomically); only a writer holding the
        folder's lock calls it (a study's run, even one with nothing left to do)."""
        if self._dropped:
            self._rewrite(self.rows)

    def _rewrite(self, rows: Iterable[dict[str, str]]) -> None:
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(self.columns)
        for row in rows:
            writer.writerow([row.get(c, "") for c in self.columns])
        atomic_write_text(self.path, buf.getvalue())
        self._stale_header = self._dropped = False
        self.lines = [k + 2 for k in range(len(self.rows))]

    def key_of(self, row: dict[str, Any]) -> tuple[str, ...]:
        return tuple(_fmt(row[k]) for k in self.key)

    def done(self) -> set[tuple[str, ...]]:
        return {self.key_of(r) for r in self.rows}

    def append(self, row: dict[str, Any]) -> None:
        """Write one row and sync it to disk before returning (a crash loses at most this row)."""
        missing = [c for c in self.columns if c not in row]
        if missing:
            raise TableError(f"row lacks columns {missing}")
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow([_fmt(row[c]) for c in self.columns])
        if self._stale_header:
            self._rewrite(self.rows)
        try:
            with open(self.path, "a", opener=no_follow) as fh:  # never through a link planted meanwhile
                fh.write(buf.getvalue())
                fh.flush()
                os.fsync(fh.fileno())
        except (WriteError, UnsafePath):
            raise
        except OSError as exc:  # a file error (exit 1), naming the file; the rows before it are on disk
            raise WriteError(self.path, exc) from exc
        self.rows.append({c: _fmt(row[c]) for c in self.columns})
        self.lines.append(len(self.rows) + 1)

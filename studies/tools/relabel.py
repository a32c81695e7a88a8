"""Rewrite the ``contact_model`` cells of results tables from each row's own ``config`` (the config as run).

A row's ``contact_model`` words are written when the row is made, by the label function of that day. Rows
made before the words followed the settings (issue 29 item 2: a ``dem-spring`` row at k_t = Y said "default
k_t = 2/7 Y"), or before a setting existed whose default has changed since (``DemConfig.tangential_coulomb``:
rows written before it ran ``"spring_only"``, today's default is ``"total"``), carry words that no longer
tell the physics they ran. This tool applies today's label function (``studies.sweep_task.contact_words``,
the one the sweeps use) to every row's recorded ``config`` and rewrites only the cells that differ; no run
is made and every other cell stays byte for byte (the ``physics`` fingerprint among them: the words are made by
label-only code, ``studies.physics.LABEL_ONLY``, so today's rows of the same physics get the same fingerprint).
Issue 31: the floor rows (studies/results/floor*, mujoco_floor*, dem_floor_bounce) did not name the floor's
contact (MuJoCo's condim, the rolling model and its parameter); today's words do, so this tool renames them.
A folder it changes gets a provenance entry (``runs`` 0, ``relabelled``: the number of rows per old -> new
words), under the folder's lock.

    .venv/bin/python -m studies.tools.relabel                       # every runs.csv below studies/results
    .venv/bin/python -m studies.tools.relabel stiffness dense       # some committed folders
    .venv/bin/python -m studies.tools.relabel --check               # only say what would change (exit 1 if any)
    .venv/bin/python -m studies.tools.relabel path/to/my_study      # a folder of one's own
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import sys
import time
from collections import Counter
from collections.abc import Sequence
from pathlib import Path

from reference_dem.atomic import atomic_write_text

RESULTS = Path(__file__).resolve().parents[1] / "results"


def relabelled(text: str) -> tuple[str, Counter[tuple[str, str]]]:
    """``text`` (a runs.csv) with every ``contact_model`` cell made from its row's ``config`` by today's label
    function, and the count of rows changed per (old words, new words). Rows of an engine outside the registry,
    or with an empty or unreadable config, are left as they are (nothing recorded says what they ran), and so are
    rows whose words depend on their Scene (``contact_words_need_scene``: MuJoCo's condim None)."""
    from studies import engines
    from studies.sweep_task import contact_words, contact_words_need_scene

    rows = list(csv.reader(io.StringIO(text, newline="")))
    changed: Counter[tuple[str, str]] = Counter()
    if not rows or "contact_model" not in rows[0] or "config" not in rows[0] or "engine" not in rows[0]:
        return text, changed
    at = {name: rows[0].index(name) for name in ("contact_model", "config", "engine")}
    for row in rows[1:]:
        if len(row) != len(rows[0]) or row[at["engine"]] not in engines.ENGINES or not row[at["config"]].strip():
            continue
        try:
            config = json.loads(row[at["config"]])
            if contact_words_need_scene(row[at["engine"]], config):
                continue  # its words were made with its Scene, which the row does not record: they are its record
            words = contact_words(row[at["engine"]], config)
        except (ValueError, TypeError):
            continue
        if words != row[at["contact_model"]]:
            changed[(row[at["contact_model"]], words)] += 1
            row[at["contact_model"]] = words
    if not changed:
        return text, changed
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(rows)  # the sweeps' own dialect (studies.table.ResultTable)
    return buf.getvalue(), changed


def relabel(folder: Path, command: str, *, check: bool = False) -> Counter[tuple[str, str]]:
    """Rewrite ``folder/runs.csv``'s contact_model cells (:func:`relabelled`) and record it in the folder's
    provenance.json; with ``check``, only count. Returns the rows changed per (old, new) words."""
    from studies.folder_lock import locked
    from studies.table import git_revision, read_provenance

    path = folder / "runs.csv"
    with locked(folder):
        text = path.read_text()
        new, changed = relabelled(text)
        if changed and not check:
            entries = read_provenance(folder / "provenance.json")
            entries.append({"command": command, "git_rev": git_revision(), "started": time.strftime("%F %T"),
                            "runs": 0, "relabelled": {"contact_model": [
                                {"rows": k, "was": old, "now": now} for (old, now), k in changed.items()]}})
            atomic_write_text(path, new)
            atomic_write_text(folder / "provenance.json", json.dumps(entries, indent=2) + "\n")
    return changed


def folders(names: Sequence[str]) -> list[Path]:
    """The folders named (a committed folder's name below studies/results, or a path), or every folder below
    studies/results with a runs.csv."""
    if not names:
        return sorted(p.parent for p in RESULTS.rglob("runs.csv"))
    out = []
    for name in names:
        path = RESULTS / name if (RESULTS / name).is_dir() else Path(name)
        found = sorted(p.parent for p in path.rglob("runs.csv"))
        if not found:
            raise ValueError(f"{name}: no runs.csv in it or below it (a results folder, or a folder name below "
                             "studies/results)")
        out += found
    return out


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m studies.tools.relabel", description=__doc__.split("\n\n")[0])
    p.add_argument("folders", nargs="*", help="folders (names below studies/results, or paths); default: all")
    p.add_argument("--check", action="store_true", help="say what would change, write nothing (exit 1 if any)")
    args = p.parse_args(argv)
    command = " ".join(["python -m studies.tools.relabel", *(sys.argv[1:] if argv is None else argv)])
    any_change = False
    try:
        for folder in folders(args.folders):
            changed = relabel(folder, command, check=args.check)
            any_change |= bool(changed)
            for (old, now), k in changed.items():
                print(f"{folder}: {k} rows {'would say' if args.check else 'now say'} {now!r} (was {old!r})")
    except (ValueError, OSError) as exc:  # a folder without a table, locked, or unreadable: one line, no traceback
        print(f"relabel: {exc}", file=sys.stderr)
        return 2
    return 1 if args.check and any_change else 0


if __name__ == "__main__":
    raise SystemExit(main())

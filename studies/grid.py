"""Parameter-grid studies (``swirl study ablation``, ``swirl study phase``): their shared options and the
step from options to a :class:`studies.sweep.Sweep` of tagged cells. CGS units.

A grid's ``settings.json`` holds the run length, the cells and every recorded engine's config (the
default study engines and those chosen); the N values and seeds only add rows (recorded in
provenance.json), and ``--engines``/``--only`` choose what runs now, so a subset first and more later
fill the same table.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from reference_dem.starts import ENGINE_FREE

from . import engines
from .options import SEEDS, out_folder
from .physics import add_physics_option
from .study_options import (
    add_engine_options,
    add_run_options,
    dest,
    engine_configs,
    int_list_option,
    recorded_engines,
    run_length,
)
from .sweep import Cell, Sweep
from .table import ResultTable

#: Settings that only add rows to a table (not checked against settings.json; recorded in provenance.json).
GROWABLE = ("n", "seeds")


def add_grid_options(p: argparse.ArgumentParser, default_out: str) -> None:
    p.add_argument("--n", default=None, help="N values, e.g. 20,26,30-34 (default: the preset's)")
    p.add_argument("--seeds", type=SEEDS, default=None,
                   help="seeds 0..K-1 of each engine without its own --seeds-ENGINE or preset count "
                   "(default: the preset's)")
    p.add_argument("--only", default=None,
                   help="comma-separated cell names to run now (default all; not part of the settings)")
    add_engine_options(p, "engines to run now (not part of the settings: run one, then the other, same folder)",
                       seeds_per_engine=True)
    alone = add_run_options(p, batch_disks=400, n_boot=1000)
    alone.add_argument("--summary-only", action="store_true", help="only recompute the summary from runs.csv")
    p.add_argument("--start", choices=ENGINE_FREE, default="crystal",
                   help="start protocol of every run (default crystal, today's placement; compress: random "
                   "positions, radii grown; swirl study dense compares all four)")
    p.add_argument("--out", type=out_folder, default=default_out, help=f"output folder (default {default_out})")
    add_physics_option(p)


def _seeds(args: argparse.Namespace, preset: Mapping[str, Any], name: str) -> list[int]:
    """Seeds of engine ``name``: --seeds-NAME, else the preset's seeds_NAME, else --seeds, else the preset's."""
    for count in (getattr(args, dest("seeds", name)), preset.get(f"seeds_{name}"), args.seeds, preset["seeds"]):
        if count is not None:
            if count < 1:
                raise ValueError(f"--seeds-{name} / --seeds must be >= 1, got {count}")
            return list(range(count))
    raise AssertionError("the preset has seeds")  # pragma: no cover


def grid_settings(args: argparse.Namespace, preset: Mapping[str, Any], study: str,
                  cells: Sequence[Cell]) -> dict[str, Any]:
    """The grid's settings from the options and the preset (a ValueError naming a bad option)."""
    ns = int_list_option("--n", args.n, low=1) if args.n else list(preset["n"])
    periods, settle = run_length(args, preset)
    names = recorded_engines(args.engines)
    return {"study": study, "n": ns, "seeds": {e: _seeds(args, preset, e) for e in names}, "periods": periods,
            "settle": settle, "configs": engine_configs(args, names), "cells": [c.to_json() for c in cells],
            # in settings.json only when not today's start, so the committed folders resume as they are
            **({} if args.start == "crystal" else {"start": args.start})}


def select_cells(cells: Sequence[Cell], only: str | None, name_tag: str) -> list[Cell]:
    if not only:
        return list(cells)
    wanted = [w.strip() for w in only.split(",") if w.strip()]
    names = [str(c.tags[name_tag]) for c in cells]
    if not wanted:
        raise ValueError(f"--only: no cell names in {only!r}; choose from {names}")
    unknown = sorted(set(wanted) - set(names))
    if unknown:
        raise ValueError(f"--only: unknown cell(s) {unknown}; choose from {names}")
    return [c for c, nm in zip(cells, names, strict=True) if nm in wanted]


def run_grid(args: argparse.Namespace, settings: dict[str, Any], cells: Sequence[Cell], tag_columns: Sequence[str],
             key_tags: Sequence[str], label: str, derive: Callable[[], object] | None = None,
             extend_cells: bool = False, extra_columns: Sequence[str] = ()) -> ResultTable:
    """Run every chosen (cell, engine, N, seed) not yet in ``args.out/runs.csv``; then ``derive`` (the summary)
    under the folder's lock (``Sweep.run``). ``extend_cells``: the folder's stored cells may be followed by new
    ones (the floor study's other floor frictions), each stored one unchanged. ``extra_columns``: the table's
    columns after the observables beyond the common ones (``Sweep.extra_columns``)."""
    chosen = tuple(e for e in engines.names() if e in args.engines)
    sweep = Sweep(label, Path(args.out), tuple(settings["n"]), settings["seeds"], settings["periods"],
                  settings["settle"], settings["configs"], chosen, tuple(cells), tuple(tag_columns), tuple(key_tags),
                  batch_disks=args.batch_disks, start=args.start, extra_columns=tuple(extra_columns))
    return sweep.run(settings, growable=GROWABLE, extendable=("cells",) if extend_cells else (),
                     jobs=args.jobs, scheduler=args.scheduler, yes=args.yes, estimate=args.estimate,
                     lower="fewer --n, --seeds or cells (--only), shorter --periods, fewer --engines", derive=derive,
                     allow_mixed_physics=args.allow_mixed_physics)

"""``swirl study reversal``: f(N), D(N) for each engine and the critical number N_c with a bootstrap CI.

Output folder layout (the plot scripts read only these files):

    settings.json          the study's settings (a rerun must match them to resume)
    provenance.json        command lines, git revisions and wall times of each invocation
    runs.csv               one row per (engine, N, seed), appended as each run finishes (studies.sweep)
    nc_<engine>.csv        N_c (first + to - sign change) of f and of Omega_L, with a 95 % bootstrap
                           interval, and the other crossings in their own columns (studies.critical)
    traj/<engine>_N<n>_seed<k>.npz   the last periods of the snapshot runs (N = 26 and 37, seed 0)

Units: angular velocities rad/s (positive counterclockwise), D cm^2/s, phase lag rad, times s.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import pandas as pd

from reference_dem import Scene
from reference_dem.placement import check_fits
from reference_dem.starts import ENGINE_FREE

from . import engines
from .critical import PAPER_NC, critical_n, crossing, nc_text, tag
from .derived import write_derived
from .figures import read_runs
from .options import SEEDS, out_folder
from .physics import add_physics_option
from .study_options import (
    PRESET_RULE,
    add_engine_options,
    add_run_options,
    add_scene_option,
    chosen_preset,
    engine_configs,
    int_list_option,
    parse_int_list,
    run_length,
    scene_overrides,
)
from .sweep import BASE_COLUMNS, KEY, SNAPSHOT_PERIODS, Cell, Sweep

#: The paper's Figs. 1 and 2 (L and H in its Fig. 3).
SNAPSHOT_N = (26, 37)
#: The table's columns (``studies.sweep.BASE_COLUMNS``: one row per engine, N, seed).
COLUMNS = BASE_COLUMNS

PRESETS: dict[str, dict[str, Any]] = {
    # A result worth looking at in <= 5 minutes on 2 cores: the transition region densely, the rest sparsely.
    "quick": {
        "n": [2, 6, 10, 14, 18, 22, 24, 26, 28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 40, 42],
        "seeds": 2,
        "periods": 20.0,
        "settle": 10.0,
    },
    # The committed study: every N, 4 seeds, 50 measured periods.
    "full": {"n": list(range(1, 43)), "seeds": 4, "periods": 50.0, "settle": 15.0},
}

__all__ = ["COLUMNS", "KEY", "PAPER_NC", "PRESETS", "SNAPSHOT_N", "SNAPSHOT_PERIODS", "critical_n", "crossing",
           "parse_int_list", "summarise"]


def summarise(out: Path, n_boot: int = 2000) -> pd.DataFrame:
    """Write ``nc_<engine>.csv`` for every engine in ``runs.csv`` and return the combined table (written
    under the folder's lock, only where it changes, recorded in provenance.json: ``studies.derived``)."""
    df = read_runs(out, ok_only=False, study="reversal")
    tables = {}
    for engine, g in df.groupby("engine", sort=True):
        t = pd.DataFrame([critical_n(g, obs, n_boot) for obs in ("f", "omega_l")])
        t.insert(0, "engine", engine)
        t["paper_N_c"] = PAPER_NC
        tables[f"nc_{_registered(engine, out)}.csv"] = t
    write_derived(out, {name: t.to_csv(index=False) for name, t in tables.items()}, {"n_boot": n_boot})
    return pd.concat(tables.values(), ignore_index=True) if tables else pd.DataFrame()


def _registered(engine: str, out: Path) -> str:
    """``engine`` if the registry has it: a file is named after it, so a name read from ``runs.csv`` that is not
    an engine (``x/../../outside``) is refused in one line rather than steering the write."""
    if engine not in engines.ENGINES:
        raise ValueError(f"{out / 'runs.csv'}: engine {engine!r} is not a registered engine "
                         f"({', '.join(engines.ENGINES)}); refusing to write a file named after it")
    return engine


def format_nc_table(table: pd.DataFrame) -> str:
    return nc_text(table, [tag("engine", 10), tag("observable", 8, header="from")],
                   [("sign changes", 12, lambda r: f"{int(r['sign_changes']):3d}")], f"(paper: N_c = {PAPER_NC})")


# ---- command -----------------------------------------------------------------------------------------


#: Settings that only add rows to a finished study (widened in settings.json, never a conflict).
GROWABLE = ("n", "seeds")


def _settings_from_args(args: argparse.Namespace) -> dict[str, Any]:
    preset = chosen_preset(args, PRESETS)
    ns = int_list_option("--n", args.n, low=1) if args.n else preset["n"]
    seeds = (int_list_option("--seed-list", args.seed_list, low=0) if args.seed_list
             else list(range(args.seeds if args.seeds is not None else preset["seeds"])))
    periods, settle = run_length(args, preset)
    scene = scene_overrides(args.scene)
    for n in ns:  # fail before any work (and before settings.json) on an N that does not fit
        try:
            check_fits(Scene(n=n, **scene))
        except ValueError as exc:
            raise ValueError(str(exc).replace("Scene.n=", "--n ", 1)) from None
    # The start protocol joins settings.json only when it is not today's (so the committed folders resume as
    # they are, and a folder of one protocol refuses another).
    start = {} if args.start == "crystal" else {"start": args.start}
    # Likewise the Scene fields changed by --scene (the paper's scene records nothing).
    changed = {"scene": scene} if scene else {}
    return {"study": "reversal", "n": ns, "seeds": seeds, "periods": periods, "settle": settle,
            "engines": engine_configs(args, args.engines), **start, **changed}


def _paper_valued_columns(out: Path, scene: dict[str, Any]) -> dict[str, Any]:
    """The Scene columns of a folder made when ``--scene`` kept fields at the paper's value (e.g. ``--scene
    dish_radius=4.5``, recorded in its settings.json and as a column of its rows): the same columns, at the
    paper's values, so the folder resumes; {} for any other folder."""
    import json

    try:
        stored = json.loads((out / "settings.json").read_text()).get("scene")
    except (OSError, ValueError, AttributeError):
        return {}
    if not isinstance(stored, dict):
        return {}
    paper = Scene()
    return {k: getattr(paper, k) for k, v in stored.items()
            if k not in scene and hasattr(paper, k) and k != "n" and v == getattr(paper, k)}


def cmd_reversal(args: argparse.Namespace) -> int:
    settings = _settings_from_args(args)
    out = Path(args.out)
    chosen = tuple(settings["engines"])
    scene = settings.get("scene", {})
    # A changed Scene field is a column of every row (its value as run), not part of the row's key: a folder
    # holds one scene, and settings.json refuses another.
    tags = {**_paper_valued_columns(out, scene), **scene}
    sweep = Sweep(
        "reversal", out, tuple(settings["n"]), {e: settings["seeds"] for e in chosen}, settings["periods"],
        settings["settle"], settings["engines"], chosen, cells=(Cell(tags=tags, scene=scene),),
        tag_columns=tuple(tags), save=tuple((n, settings["seeds"][0]) for n in SNAPSHOT_N),
        batch_disks=args.batch_disks, min_chunks=args.jobs, start=args.start,
    )  # fmt: skip
    # More N or seeds extend a finished study (its settings.json then lists them all); anything else must match.
    # The N_c tables are written under the folder's lock, in the runs' provenance entry (studies.derived).
    made: dict[str, pd.DataFrame] = {}
    sweep.run(settings, growable=GROWABLE, jobs=args.jobs, scheduler=args.scheduler, yes=args.yes,
              estimate=args.estimate,
              lower="--quick, fewer --n or --seeds, shorter --periods, fewer --engines",
              derive=lambda: made.update(summary=summarise(out, n_boot=args.n_boot)),
              allow_mixed_physics=args.allow_mixed_physics)
    if args.estimate:  # the plan and estimate printed, nothing run: no N_c tables
        return 0
    summary = made["summary"]
    sys.stderr.flush()
    print(format_nc_table(summary), flush=True)
    print(f"tables in {out}; draw the figures with: swirl plot reversal {out}", file=sys.stderr)
    return 0


def register(sub: argparse._SubParsersAction, groups: dict[str, argparse._SubParsersAction]) -> None:
    from .options import add_command

    p = add_command(groups["study"], "reversal", __doc__, "f(N) and D(N) for each engine, N_c with a bootstrap "
                    "interval (the main study)", cmd_reversal, "\nPresets: --quick (default; <= 5 min on 2 "
                    "cores) and --full (every N, 4 seeds, 50 periods; the committed run). " + PRESET_RULE)
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--quick", action="store_true", help="quick preset (default)")
    mode.add_argument("--full", action="store_true", help="full preset: N = 1..42, 4 seeds, 50 periods")
    p.add_argument("--n", default=None, help="N values, e.g. 1-42 or 10,20,30-34 (default: the preset's)")
    p.add_argument("--out", type=out_folder, default="studies/results/quick",
                   help="output folder (default studies/results/quick)")
    p.add_argument("--seeds", type=SEEDS, default=None,
                   help=f"number of seeds 0..K-1, {SEEDS.describe()} (preset: quick 2, full 4)")
    p.add_argument("--seed-list", default=None, help="explicit seeds, e.g. 0,3,7 (overrides --seeds)")
    p.add_argument("--start", choices=ENGINE_FREE, default="crystal",
                   help="start protocol of every run (default crystal, today's placement; compress: random "
                   "positions, radii grown; swirl study dense compares all four)")
    add_scene_option(p)
    add_physics_option(p)
    add_engine_options(p, "engines to run")
    add_run_options(p, batch_disks=1000, n_boot=2000)

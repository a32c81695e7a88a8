"""The command-line options shared by the sweep studies (reversal, ablation, phase, stiffness, dense). CGS units.

Per-engine options (``--dt-<name>``, ``--set-<name>``, ``--seeds-<name>``) come from the registry
(``studies.engines``); run lengths, jobs, batching, bootstrap and the Dask scheduler are checked here when the
command line is read, so a bad value is one line naming the option before any work.
"""

from __future__ import annotations

import argparse
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from . import engines
from .options import DT, JOBS, MAX_PERIODS, SCENE_RANGES, SEEDS, SETTLE, engine_config, first_line, integer, real
from .sweep_task import MAX_TASK_S


def int_list_option(option: str, text: str, low: int = 0) -> list[int]:
    """:func:`parse_int_list` for option ``option`` (e.g. ``--n``): errors name it, values below ``low`` fail."""
    try:
        values = parse_int_list(text)
    except ValueError as exc:
        raise ValueError(f"{option}: {first_line(exc)} (expected e.g. 1-5,8,10-12)") from None
    if values[0] < low:
        raise ValueError(f"{option} values must be integers >= {low}, got {values[0]}")
    return values


def parse_int_list(text: str) -> list[int]:
    """ "1-5,8,10-12" -> [1, 2, 3, 4, 5, 8, 10, 11, 12]."""
    out: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        if "-" in part[1:]:
            a, b = part.split("-", 1)
            lo, hi = int(a), int(b)
            if hi < lo:
                raise ValueError(f"empty range {part!r}")
            out.extend(range(lo, hi + 1))
        else:
            out.append(int(part))
    if not out:
        raise ValueError(f"no integers in {text!r}")
    return sorted(set(out))


# ---- cells and tasks ---------------------------------------------------------------------------------




def add_scene_option(p: argparse.ArgumentParser) -> None:
    """``--scene KEY=VALUE``: a Scene field for every run of the study (repeatable)."""
    from reference_dem.scene import SCENE_FIELDS

    p.add_argument("--scene", action="append", default=[], metavar="KEY=VALUE",
                   help="a Scene field for every run, repeatable, e.g. --scene dish_radius=5 --scene mu_wall=0.3 "
                   "(CGS units; fields: " + ", ".join(f for f in SCENE_FIELDS if f != "n") + "; ranges in "
                   "`swirl run --help`); recorded in settings.json and as a column of runs.csv; a field at the paper's "
                   "value is no change, and a folder holds one scene (one made without --scene: the paper's)")


def scene_overrides(items: Sequence[str]) -> dict[str, Any]:
    """The ``--scene KEY=VALUE`` options as Scene fields (typed, range-checked, the Scene they make valid);
    a ValueError naming the option otherwise."""
    from reference_dem import Scene
    from reference_dem.scene import SCENE_FIELDS


    out: dict[str, Any] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        key = key.strip().replace("-", "_")
        if not sep:
            raise ValueError(f"--scene expects KEY=VALUE, got {item!r}")
        if key == "n":
            raise ValueError("--scene n=...: the number of disks is the study's --n")
        if key not in SCENE_FIELDS:
            raise ValueError(f"--scene {item}: the Scene has no field {key!r}; fields: "
                             + ", ".join(f for f in SCENE_FIELDS if f != "n"))
        try:
            out[key] = SCENE_RANGES[key](raw.strip())
        except argparse.ArgumentTypeError as exc:
            raise ValueError(f"--scene {key}: {exc}") from None
    try:
        Scene(**out)
    except (TypeError, ValueError) as exc:
        raise ValueError("--scene: " + re.sub(r"Scene\.(\w+)", r"\1", first_line(exc))) from None
    return scene_changes(out)


def scene_changes(scene: Mapping[str, Any] | None) -> dict[str, Any]:
    """The Scene fields of ``scene`` (field -> value, CGS) that differ from the paper's (``Scene()``'s
    defaults), in their Scene types: ``--scene dish_radius=4.5`` is the paper's dish, no scene change."""
    from reference_dem import Scene

    if not scene:
        return {}
    made, paper = Scene(**scene), Scene()
    return {k: getattr(made, k) for k in scene if getattr(made, k) != getattr(paper, k)}


def _scene_text(scene: Mapping[str, Any]) -> str:
    return ", ".join(f"{k}={_g(v)}" for k, v in scene.items()) if scene else "the paper's scene"


def _g(value: Any) -> str:
    return f"{value:g}" if isinstance(value, (int, float)) else repr(value)


def check_scene(folder: Path, scene: Mapping[str, Any] | None, study: str | None = None) -> None:
    """Refuse (one line, a ``TableError``) a run of ``scene`` (the Scene fields a study changes, ``--scene``)
    in a ``folder`` whose ``settings.json`` records another: a folder's scene is the one that made its rows,
    and a folder whose settings record none holds the paper's. Both sides are compared as changes from the
    paper's scene (:func:`scene_changes`). An unreadable settings file, or one of another ``study`` than this
    one, is left to ``check_settings`` (which names the difference)."""
    import json

    from .table import TableError

    path = Path(folder) / "settings.json"
    try:
        stored = json.loads(path.read_text()) if path.is_file() else None
    except (OSError, UnicodeDecodeError, ValueError):
        return
    raw = stored.get("scene") or {} if isinstance(stored, dict) else None
    if not isinstance(raw, dict) or (study is not None and stored.get("study") != study):
        return
    try:
        have = scene_changes(raw)
    except (TypeError, ValueError):  # a hand-edited scene: named as stored
        have = dict(raw)
    want = scene_changes(scene)
    if have == want:
        return
    where = Path(folder)
    diff = ", ".join(f"scene.{k}" for k in sorted(set(have) | set(want)) if have.get(k) != want.get(k))
    resume = (f"rerun with --scene {' --scene '.join(f'{k}={_g(v)}' for k, v in have.items())} to resume it"
              if have else "rerun without --scene to resume it")
    new = (f"or write this scene to a new folder, e.g. --out "
           f"{where.with_name(where.name + '_' + '_'.join(f'{k}{_g(v)}' for k, v in want.items()))}"
           if want else "or choose another --out folder")
    raise TableError(f"{where} holds runs of {_scene_text(have)} ({path.name}"
                     + (", which records no --scene" if not have else "")
                     + f"), not of {_scene_text(want)} (--scene; they differ in {diff}): a folder holds one scene; "
                     f"{resume}, {new}")


def dest(kind: str, engine: str) -> str:
    """The argparse attribute of a per-engine option, e.g. ``dest("dt", "dem-spring") == "dt_dem_spring"``."""
    return f"{kind}_{engine.replace('-', '_')}"


def add_engine_options(p: argparse.ArgumentParser, engines_help: str, seeds_per_engine: bool = False) -> None:
    """``--engines`` and, per registered engine E, ``--dt-E``, ``--set-E KEY=VALUE`` (and ``--seeds-E``)."""
    p.add_argument("--engines", nargs="+", choices=engines.names(), default=list(engines.DEFAULT_STUDY_ENGINES),
                   help=f"{engines_help} (default: {' '.join(engines.DEFAULT_STUDY_ENGINES)})")
    for name, engine in engines.ENGINES.items():
        p.add_argument(f"--dt-{name}", dest=dest("dt", name), type=DT, default=None, metavar="DT",
                       help=f"time step of engine {name} ({engine.label}) [s], {DT.describe()}; checked against "
                       "every scene of the plan before any run")
        p.add_argument(f"--set-{name}", dest=dest("set", name), action="append", default=[], metavar="KEY=VALUE",
                       help=f"engine {name} setting, repeatable (`swirl config --engine {name}` lists them)")
        if seeds_per_engine:
            p.add_argument(f"--seeds-{name}", dest=dest("seeds", name), type=SEEDS, default=None, metavar="K",
                           help=f"engine {name}: seeds 0..K-1 (default: the preset's, else --seeds)")


def engine_configs(args: argparse.Namespace, names: Sequence[str]) -> dict[str, dict[str, Any]]:
    """Each engine's config from its ``--dt-E`` and ``--set-E`` options, as ``to_dict()``, for the engines
    ``names``. An option of an engine outside ``names`` is refused: it would be ignored, and the runs made
    without the setting. (A grid study records the configs of its default engines too, so that a resume of
    a subset compares them with its folder: there ``--set-pymunk`` with ``--engines dem`` is used, not lost.)"""
    unused = {f"--{kind}-{name}": name for name in engines.names() if name not in names
              for kind in ("set", "dt", "seeds") if getattr(args, dest(kind, name), None) not in (None, [])}
    if unused:
        which = " ".join(dict.fromkeys(unused.values()))
        verb = "are" if " " in which else "is"
        raise ValueError(f"{', '.join(unused)}: {which} {verb} not among --engines ({' '.join(args.engines)}), so the "
                         f"setting would be ignored; add {which} to --engines or leave out {', '.join(unused)}")
    out = {}
    for name in names:
        try:
            items, dt = getattr(args, dest("set", name)), getattr(args, dest("dt", name))
            config = engine_config(engines.get(name), items, dt, "--set", f"--dt-{name}")
        except (ValueError, TypeError) as exc:  # name the option as typed here (--set-E, not swirl run's --set)
            raise ValueError(re.sub(r"^--set\b", f"--set-{name}", first_line(exc))) from None
        # Every row is labelled with its entry: a --set that selects another entry's contact law would label
        # that law's runs as this entry's, so it is refused (the other entry is a choice of --engines).
        model = engines.get(name).model_name(config)
        if model != name:
            given = " ".join(getattr(args, dest("set", name)) or [])
            raise ValueError(f"--set-{name} {given}: runs the {model} model, not {name}; choose it with "
                             f"--engines {model}")
        out[name] = config.to_dict()
    return out


def recorded_engines(chosen: Sequence[str]) -> list[str]:
    """The default study engines and the chosen ones, in registry order (whose configs a grid records)."""
    return [e for e in engines.names() if e in engines.DEFAULT_STUDY_ENGINES or e in chosen]


def run_length(args: argparse.Namespace, preset: Mapping[str, Any]) -> tuple[float, float]:
    """(periods, settle) from the options or the preset; a ValueError naming the option if out of range."""
    periods = args.periods if args.periods is not None else preset["periods"]
    settle = args.settle if args.settle is not None else preset["settle"]
    for name, value, low in (("periods", periods, 1), ("settle", settle, 0)):
        if not math.isfinite(value) or value < low:
            raise ValueError(f"--{name} must be finite and >= {low}, got {value}")
    return float(periods), float(settle)


#: The one preset rule of every ``swirl study``, said at the end of each one's ``--help``.
PRESET_RULE = ("Without a preset option every study runs its smallest preset (the fewest runs x periods); a "
               "larger one, the committed results' included, is asked for by name (the Makefile and the "
               "results pages name theirs). Explicit options override the preset. Rerunning the same command "
               "resumes.")


def smallest_preset(presets: Mapping[str, Mapping[str, Any]]) -> str:
    """The name of the preset with the fewest simulated periods (N values x seeds x (settle + periods))."""
    return min(presets, key=lambda k: len(presets[k]["n"]) * presets[k]["seeds"]
               * (presets[k]["periods"] + presets[k]["settle"]))


def chosen_preset(args: argparse.Namespace, presets: Mapping[str, Mapping[str, Any]]) -> Mapping[str, Any]:
    """The preset named on the command line (its flag ``--NAME``), else the smallest (:data:`PRESET_RULE`)."""
    for name in presets:
        if getattr(args, name, False):
            return presets[name]
    return presets[smallest_preset(presets)]


def add_run_options(p: argparse.ArgumentParser, batch_disks: int, n_boot: int) -> argparse._MutuallyExclusiveGroup:
    """Run length, jobs, batching, bootstrap, scheduler and ``--estimate`` options shared by the studies; returns
    the group ``--estimate`` is in, for a study's options that cannot go with it (a grid's ``--summary-only``)."""
    p.add_argument("--periods", type=real(1, MAX_PERIODS), default=None,
                   help="measured drive periods per run (default: the preset's; < 2 gives nan error bars)")
    p.add_argument("--settle", type=SETTLE, default=None,
                   help="unrecorded periods before measuring (default: the preset's)")
    p.add_argument("--jobs", type=JOBS, default=2, help=f"worker processes, {JOBS.describe()} (default 2)")
    p.add_argument("--batch-disks", type=integer(1, 10**7), default=batch_disks,
                   help=f"batched engines: at most about this many disks per task (default {batch_disks}), and at "
                   f"most ~{MAX_TASK_S:g} CPU s of estimated work, so an interruption loses little; larger "
                   "batches run faster")
    p.add_argument("--n-boot", type=integer(1, 10**6), default=n_boot,
                   help=f"bootstrap replicas for the N_c intervals (default {n_boot})")
    p.add_argument("--yes", action="store_true",
                   help="start without asking even when the estimate (printed before the runs) is above "
                   "15 min or 4 GB; without a terminal a study that large is refused unless --yes is given")
    alone = p.add_mutually_exclusive_group()
    alone.add_argument("--estimate", action="store_true",
                       help="only print the plan (runs to do, runs already done) and the estimated time and "
                       "memory, after checking every option as a run would, then exit: nothing is run or written "
                       "(no folder, settings.json, provenance entry or lock)")
    p.add_argument("--scheduler", type=scheduler_address, default=None,
                   help="run on a Dask cluster at this address, tcp://host:port (needs the optional extra: "
                   "pip install -e '.[dask]')")
    return alone


def scheduler_address(text: str) -> str:
    """``--scheduler``: an address, and the Dask extra installed (checked now, before any work)."""
    import importlib.util

    if importlib.util.find_spec("distributed") is None:
        raise argparse.ArgumentTypeError("needs the optional Dask extra: pip install -e '.[dask]'")
    if not text.strip():
        raise argparse.ArgumentTypeError("must be a scheduler address such as tcp://host:8786")
    return text

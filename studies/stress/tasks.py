"""The stress test's presets, result tables and task list (one task per row group, weighted by Engine.cost)."""

from __future__ import annotations

import argparse
import math
from typing import Any

from reference_dem import Scene
from studies import engines

from .classify import ACCURACY_THRESHOLD, ENERGY_GROWTH, OVERLAP_INACCURATE, OVERLAP_UNSTABLE, has_field, make_config
from .long import LONG_COLUMNS
from .workers import drive_scenes, dt_families, dt_ladder, hard_cases, spin_references

#: The generic part of each preset; every engine adds its own keys (``StressProfile.presets``: e.g. its dt
#: list, its long-run length ``long_<name>``), see :data:`PRESETS`.
GENERIC_PRESETS: dict[str, dict[str, Any]] = {
    # The committed study (about 10-15 min CPU on this machine).
    "default": {
        "n_stab": 37, "stab_s": 0.2, "stiffness": [1, 10, 100], "ladder": {"verlet": [-6, 6], "gear5": [-4, 7]},
        "amp": [0.1, 0.3, 1.0, 2.0, 5.0], "freq": [0.25, 0.5, 1.0, 2.0, 4.0, 8.0], "n_drive": 37,
        "drive_periods": 1.5, "long_n": 37,
    },
    # A smoke test (seconds): tiny ladders, N = 6, short runs.
    "tiny": {
        "n_stab": 6, "stab_s": 0.02, "stiffness": [1, 100], "ladder": {"verlet": [-1, 1], "gear5": [-1, 1]},
        "amp": [1.0, 5.0], "freq": [1.0, 8.0], "n_drive": 6, "drive_periods": 0.5, "long_n": 6,
    },
}  # fmt: skip


def _presets() -> dict[str, dict[str, Any]]:
    out = {}
    for preset, generic in GENERIC_PRESETS.items():
        out[preset] = dict(generic)
        for engine in engines.ENGINES.values():
            out[preset].update(engine.stress_profile().presets.get(preset, {}))
    return out


#: The presets: the generic keys and every registered engine's own.
PRESETS: dict[str, dict[str, Any]] = _presets()

DT_COLUMNS = [
    "engine", "integrator", "stiffness_factor", "dt", "dt_over_limit", "guard", "cls", "reason",
    "e_disk_err", "e_wall_err", "spin_err", "max_overlap_driven", "max_overlap_undriven", "energy_ratio",
    "dt_limit_guard", "wall_s", "git_rev",
]  # fmt: skip
DRIVE_COLUMNS = [
    "engine", "amp_factor", "freq_factor", "peak_accel_g", "dt", "guard", "cls", "reason", "max_overlap",
    "max_speed_dish", "wall_s", "git_rev",
]  # fmt: skip
HARD_COLUMNS = ["engine", "case", "detail", "guard", "cls", "reason", "max_overlap", "energy_ratio", "wall_s",
                "git_rev"]  # fmt: skip
SERIES_COLUMNS = ["engine", "period", "ke_dish", "max_overlap", "max_radius"]
COST_COLUMNS = ["engine", "n", "periods", "check_every", "wall_s_checks", "wall_s_no_checks", "overhead",
                "repeats", "git_rev"]  # fmt: skip
#: table name -> (columns, key columns); each worker row names its table in "_table".
TABLES = {
    "dt": (DT_COLUMNS, ["engine", "integrator", "stiffness_factor", "dt"]),
    "drive": (DRIVE_COLUMNS, ["engine", "amp_factor", "freq_factor"]),
    "hard": (HARD_COLUMNS, ["engine", "case"]),
    "long": (LONG_COLUMNS, ["engine"]),
    "long_series": (SERIES_COLUMNS, ["engine", "period"]),
    "cost": (COST_COLUMNS, ["engine"]),
}
SECTIONS = ("dt", "drive", "hard", "long", "cost")


def long_key(engine: str) -> str:
    """The settings key (and ``--long-<engine>`` option) of an engine's long-run length in periods."""
    return f"long_{engine}"


def long_default(preset: dict[str, Any], engine: str) -> float:
    """Periods of ``engine``'s long run in ``preset``: its own value, else the shortest listed one."""
    listed = [v for k, v in preset.items() if k.startswith("long_") and k != "long_n"]
    return preset.get(long_key(engine), min(listed))


def build_settings(args: argparse.Namespace) -> dict[str, Any]:
    preset = dict(PRESETS[args.preset])
    for name in engines.names():
        key = long_key(name)
        if key not in preset and getattr(args, key, None) is None:
            continue  # an engine the preset does not list runs long_default periods (settings unchanged)
        if getattr(args, key, None) is not None:
            preset[key] = getattr(args, key)
        v = preset.get(key)
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"--long-{name} must be a finite number of periods > 0, got {v!r}")
    return {
        "study": "stress",
        "preset": args.preset,
        **preset,
        "thresholds": {
            "overlap_unstable": OVERLAP_UNSTABLE,
            "overlap_inaccurate": OVERLAP_INACCURATE,
            "accuracy": ACCURACY_THRESHOLD,
            "energy_growth": ENERGY_GROWTH,
        },
    }


def _cost(engine: str, scenes: list[Scene], config: Any, periods: float) -> float:
    e = engines.get(engine)
    return sum(e.cost(sc, config, periods) for sc in scenes)


def build_tasks(settings: dict, sections: list[str], done: dict[str, set], rev: str,
                names: list[str] | None = None) -> list[dict]:
    """The tasks of engines ``names`` (default ``engines.DEFAULT_STUDY_ENGINES``) not yet in ``done`` (per
    table: the keys already written), longest first."""
    tasks = []
    names = list(engines.DEFAULT_STUDY_ENGINES) if names is None else list(names)
    if "dt" in sections:
        spin_ref = spin_references(settings, names)
        n = settings["n_stab"]
        for engine in names:
            for integ, overrides in dt_families(engine):
                for dt in dt_ladder(settings, engine, integ, overrides):
                    keys = {(engine, integ, str(f), repr(float(dt))) for f in settings["stiffness"]}
                    if keys <= done["dt"]:
                        continue
                    cfg = make_config(engine, True, dt=float(dt), **overrides)
                    sc = Scene(n=n)
                    weight = 2 * len(settings["stiffness"]) * _cost(engine, [sc], cfg, settings["stab_s"] / sc.period)
                    tasks.append({"section": "dt", "engine": engine, "integrator": integ, "overrides": overrides,
                                  "dt": float(dt), "stiffness": settings["stiffness"], "n_stab": n,
                                  "stab_s": settings["stab_s"], "spin_ref": spin_ref.get(engine, {}),
                                  "git_rev": rev, "weight": weight})  # fmt: skip
    if "drive" in sections:
        for engine in names:
            for ff in settings["freq"]:
                keys = {(engine, str(float(a)), str(float(ff))) for a in settings["amp"]}
                if keys <= done["drive"]:
                    continue
                task = {"section": "drive", "engine": engine, "freq_factor": float(ff),
                        "amp": [float(a) for a in settings["amp"]], "n_drive": settings["n_drive"],
                        "drive_periods": settings["drive_periods"], "git_rev": rev}  # fmt: skip
                cfg = make_config(engine, True)
                task["weight"] = _cost(engine, drive_scenes(task), cfg, settings["drive_periods"])
                tasks.append(task)
    if "hard" in sections:
        cases = hard_cases(0)
        for engine in names:
            cfg = make_config(engine, True)
            for case, spec in cases.items():
                if (engine, case) not in done["hard"]:
                    tasks.append({"section": "hard", "engine": engine, "case": case, "git_rev": rev,
                                  "weight": _cost(engine, [spec["scene"]], cfg, spec["periods"])})  # fmt: skip
    if "cost" in sections:
        for engine in names:  # the cost of the safety checks, for engines that have check_every
            if (engine,) not in done["cost"] and has_field(engines.get(engine).config_class, "check_every"):
                p = settings.get("cost_periods", 2.0)
                cfg = make_config(engine, False)
                tasks.append({"section": "cost", "engine": engine, "n": settings["long_n"], "periods": p,
                              "git_rev": rev,
                              "weight": 6 * _cost(engine, [Scene(n=settings["long_n"])], cfg, p)})  # fmt: skip
    if "long" in sections:
        for engine in names:
            if (engine,) not in done["long"]:
                p = long_default(settings, engine)
                cfg = make_config(engine, False)
                tasks.append({"section": "long", "engine": engine, "long_n": settings["long_n"], "periods": p,
                              "git_rev": rev,
                              "weight": _cost(engine, [Scene(n=settings["long_n"])], cfg, p)})  # fmt: skip
    tasks.sort(key=lambda t: -t["weight"])
    return tasks

"""``swirl study floor``: f(N) of solid spheres on the dish's floor, against floor friction and rolling resistance.

The paper's disks were ceramic spheres rolling on the Petri dish's floor. Every engine with a floor mode
(``Engine.floor_settings``: ``dem`` and ``dem-spring``, docs/engines.md "On a floor"; ``mujoco``,
``MujocoConfig(floor=True)``; ``bullet``, ``BulletConfig(floor=True)``) runs the same grid of *cells*, all with
solid-sphere inertia (``Scene.inertia_factor = 0.4``) and the engine's default floor stiffness and damping:

    mu<m>               floor friction mu_floor = m, no rolling resistance (m in MU_FLOORS: 0, 0.05, 0.1, 0.2, 0.5)
    mu<m>_roll<r>       the same with rolling resistance mu_roll = r (MU_ROLLS: 0.002, 0.01), each engine's own
                        model: the soft engine Luding's sds model (``floor_rolling="sds"``); Bullet its rolling
                        friction mu_r = r R; MuJoCo its rolling friction mu_r = r R (``floor_rolling_friction``,
                        the floor contact condim 6 instead of 3, a torque up to mu_r N in one elliptic cone with the
                        sliding friction; its torsional friction at its default, 0: MuJoCo's least, 1e-5 cm); R the
                        sphere radius (``Scene().disk_radius`` = 0.6115 cm). Not at mu_floor = 0 (a frictionless
                        floor exerts no tangential force, so a rolling torque there only damps spins the
                        sphere-sphere contacts give). A folder recorded before MuJoCo's rolling cells keeps its
                        cells without MuJoCo (below)
    <cell>_locked       the cell at N = 1 only (when the N values include 1), from the start locked to the drive
                        (``reference_dem.starts`` ``locked``: the disk at the wall co-moving with the dish's circular
                        motion) instead of the placement start (``--start``, default crystal)

Other floor frictions: ``--only`` may name a cell at any mu_floor m with 0 <= m <= 1 (MU_FLOOR_RANGE), named as
the grid's cells are (``mu0.15``, ``mu0.15_roll0.002``, ``mu0.15_locked``; m and r written as Python's ``%g``
writes them, r one of MU_ROLLS). Such a cell and its ``_locked`` twin are appended to the folder's
settings.json after the grid's cells when it first runs (the grid's cells, and so the --reduced/--full grids
and the committed folders' settings, are unchanged); a later run in that folder, with or without ``--only``,
keeps them, so ``swirl study floor`` without ``--only`` resumes them too. More seeds in a resumed folder:
``--seeds K`` runs seeds 0..K-1 (the ones done are skipped), e.g. ``--seeds 4 --n 26,30`` adds seeds 2 and 3.

A folder's settings.json decides which engines each of its cells has. The floor folders recorded before MuJoCo's
rolling cells were mapped (studies/results/floor, floor_full, floor_bullet, floor_bullet_ring, floor_mujoco_*,
floor_near_nc) list their mu<m>_roll<r> cells without ``mujoco``, and resume so: no MuJoCo rolling rows are added
to them (a run there that asks for them says so in one note and runs none). A new folder, and a cell first
recorded now (an off-grid ``--only`` cell), has MuJoCo's rolling cells: e.g. ``swirl study floor --engines mujoco
--only mu0.1_roll0.01 --out DIR_mujoco_rolling`` beside a folder DIR (its figure draws DIR's siblings ``DIR_*`` as
models).

Why these mu_roll: the rolling-friction coefficient (rolling torque / (R F_N)) of hard spheres on hard flat
surfaces is 1e-3 .. 1e-2 in the DEM literature (e.g. Ai et al., Powder Technol. 206, 269 (2011), and the
values they quote for glass beads and steel balls); 0.002 and 0.01 bracket that range. A rolling sphere then
decelerates at (5/7) mu_roll g = 1.4 .. 7 cm/s^2, against the drive's A omega^2 = 313 cm/s^2. Bullet's and
MuJoCo's rolling friction are lengths, the torque cap over N: mu_r = mu_roll R = 0.001223 and 0.006115 cm.

Output folder (``--out``; the committed first pass is ``studies/results/floor``):

    settings.json, provenance.json   as for every study (a rerun with the same settings resumes)
    runs.csv          one row per (cell, engine, N, seed): the reversal study's columns + cell, mu_floor, mu_roll
                      (the ``start`` column names each row's start protocol), and after the observables the
                      floor contact over the recorded frames, one definition for every engine, computed from
                      the sphere centres' heights z by reference_dem/floor_contact.py: airborne_fraction, the
                      fraction of sphere-frames with the centre above touching (z - r > 0: no overlap with the
                      floor, so no floor force); max_hop [cm], the largest z - r (0 if none left the floor);
                      max_floor_penetration [cm], the largest r - z; mean_floor_penetration [cm], the mean of
                      max(0, r - z) (on the soft engine's linear floor the resting value m g / k_f, resting or
                      hopping: momentum balance). Empty in rows made before these columns (a resumed table)
    summary.csv       per (cell, engine), placement start: N_c from f with a 95 % bootstrap interval and the other
                      crossings (studies.critical), the plateau f(10), f(26) and f(37) with their errors (seed
                      means; NaN where that N did not run), the most negative seed-mean f
    n1.csv            per (mu_floor, mu_roll, engine, start) at N = 1: the lone sphere's mean distance from the
                      dish centre com_radius [cm] and its gap to the wall (R - r - com_radius) [cm], omega_wall and
                      omega_l [rad/s] (seed means with errors; omega_l is NaN for a lone sphere), phase_lag [rad]
                      behind the inertial force (circular mean over seeds, circular spread phase_lag_spread; 0: on
                      the side the dish is displaced to, +-pi: opposite). A sphere locked to the drive has
                      omega_wall ~ omega; the locked start at N = 1 is the same for every seed (its seeds repeat
                      one run)

``swirl plot floor DIR`` writes ``DIR/figures/fig_floor.png``: per engine, f against N per cell with error bars
(the error of the seed mean, max(seed spread, block errors) / sqrt(seeds)), a zoom on the reversal, and the
planar-disk curve of the same engine (the committed main study, studies/results/full: disks with I = m r^2/2, no
floor) for comparison; and N_c against mu_floor with its 95 % interval. It also writes
``DIR/figures/fig_floor_plane.png``, the confrontation with the experiment over the (mu_floor, mu_roll) plane,
one row of panels per model, the models of DIR and of its sibling floor folders ``DIR_*`` (studies.floor_plane).

Units: angular velocities rad/s (positive counterclockwise), lengths cm.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path
from typing import Any

from . import engines
from .floor_figure import plot_floor
from .floor_grid import MU_FLOORS, MU_ROLLS, cell_name, parse_cell
from .floor_summary import FLOOR_TAGS, format_summary, summaries
from .grid import _seeds, add_grid_options, run_grid, select_cells
from .options import engine_config, parse_settings
from .study_options import PRESET_RULE, chosen_preset, dest, engine_configs, int_list_option, run_length
from .sweep import Cell
from .sweep_task import FLOOR_COLUMNS

# The command's names, importable from here as before the summaries and the figure had their own modules.
__all__ = ["FLOOR_TAGS", "MU_FLOORS", "MU_ROLLS", "PRESETS", "SPHERE", "cell_name", "check_engines", "cmd_floor",
           "floor_cells", "floor_settings", "parse_cell", "plot_floor", "register", "study_cells", "summaries"]

#: Solid spheres: the floor's bodies.
SPHERE = {"inertia_factor": 0.4}

PRESETS: dict[str, dict[str, Any]] = {
    # The committed first pass (studies/results/floor, with --engines dem --only mu0,mu0.1,mu0.5): the transition
    # region on 2 shared cores, at the main study's quick run length (10 + 20 periods).
    "reduced": {"n": [10, 20, 26, 30, 32, 34, 37, 40], "seeds": 2, "periods": 20.0, "settle": 10.0},
    # Every N of the paper, 4 seeds, the main study's quick run length.
    "full": {"n": list(range(1, 43)), "seeds": 4, "periods": 20.0, "settle": 10.0},
}

def _cell_pair(mu: float, roll: float) -> list[Cell]:
    """The placement cell of (mu_floor, mu_roll) and its N = 1 locked cell, each on the floor engines that have
    that setting (``Engine.floor_settings``), their floor fields as config."""
    config = {name: engines.get(name).floor_settings(mu, roll) for name in engines.with_floor()}
    config = {name: c for name, c in config.items() if c is not None}
    tags = {"mu_floor": mu, "mu_roll": roll}
    return [Cell({"cell": cell_name(mu, roll, locked), **tags}, dict(SPHERE), config, engines=tuple(config),
                 start="locked" if locked else None, n=(1,) if locked else None) for locked in (False, True)]


def _stored(out: Path) -> dict[str, Any] | None:
    """``out/settings.json``, or None where there is none or it cannot be read (a corrupt file is refused later,
    by the settings check)."""
    try:
        stored = json.loads((out / "settings.json").read_text())
    except (OSError, ValueError):
        return None
    return stored if isinstance(stored, dict) else None


def _stored_extras(out: Path) -> list[tuple[float, float]]:
    """The off-grid (mu_floor, mu_roll) pairs recorded in ``out/settings.json``, in its order (none for a
    folder without one: a corrupt file is refused later, by the settings check)."""
    try:
        stored = _stored(out)
        tags = [c["tags"] for c in stored["cells"]]  # type: ignore[index]
        pairs = [(float(t["mu_floor"]), float(t["mu_roll"])) for t in tags]
    except (OSError, ValueError, KeyError, TypeError):
        return []
    return [p for p in dict.fromkeys(pairs) if p not in _grid_pairs()]


def _grid_pairs() -> list[tuple[float, float]]:
    return [(mu, roll) for mu in MU_FLOORS for roll in (0.0, *MU_ROLLS) if not (roll and mu == 0.0)]


def floor_cells(extra: list[tuple[float, float]] | tuple[()] = ()) -> list[Cell]:
    """The grid (module docstring), then the cells of each (mu_floor, mu_roll) of ``extra`` off it."""
    return [c for mu, roll in [*_grid_pairs(), *(p for p in extra if p not in _grid_pairs())]
            for c in _cell_pair(mu, roll)]


def study_cells(out: Path, only: str | None) -> list[Cell]:
    """The cells of a run into ``out``: the grid, the off-grid ones ``out`` records, those ``only`` names; each
    cell ``out`` records with the engines its record gives it (:func:`as_recorded`)."""
    extra = _stored_extras(out)
    for name in (w.strip() for w in (only or "").split(",")):
        pair = parse_cell(name) if name else None
        if pair is not None and pair not in extra and pair not in _grid_pairs():
            extra.append(pair)
    return as_recorded(floor_cells(extra), _stored(out))


def as_recorded(cells: list[Cell], stored: dict[str, Any] | None) -> list[Cell]:
    """``cells`` with each one the stored settings ``stored`` record (by its name) left without the engines that
    record leaves out although the folder recorded their config (``configs``): the stored settings decide which
    engines a cell has, so the folders recorded before MuJoCo's rolling cells were mapped (their mu<m>_roll<r>
    cells list no ``mujoco``) resume as recorded, with no MuJoCo rolling rows added. An engine the folder never
    recorded joins as before (``studies.table.check_settings``: a whole engine added); a cell not recorded (a new
    folder, an off-grid cell first run now) is today's."""
    try:
        known = set(stored["configs"])  # type: ignore[index]
        recorded = {c["tags"]["cell"]: c.get("engines") for c in stored["cells"]}  # type: ignore[index]
    except (TypeError, KeyError, AttributeError):
        return list(cells)
    out = []
    for c in cells:
        listed = recorded.get(c.tags["cell"])
        drop = [e for e in c.engines or () if isinstance(listed, list) and e in known and e not in listed]
        if drop:
            keep = tuple(e for e in c.engines or () if e not in drop)
            c = dataclasses.replace(c, engines=keep, config={e: v for e, v in c.config.items() if e in keep})
        out.append(c)
    return out


def not_recorded(cells: list[Cell], chosen: list[str], only: str | None) -> dict[str, list[str]]:
    """Per engine of ``chosen``, the names of the cells of this run (all, or those ``only`` names) that today's map
    gives it (``Engine.floor_settings``) but the folder's record does not (:func:`as_recorded`): runs that will
    not be made in this folder."""
    wanted = {w.strip() for w in (only or "").split(",") if w.strip()}
    out: dict[str, list[str]] = {}
    for c in cells:
        if wanted and c.tags["cell"] not in wanted:
            continue
        for name in chosen:
            if (not c.runs_on(name) and name in engines.with_floor()
                    and engines.get(name).floor_settings(c.tags["mu_floor"], c.tags["mu_roll"]) is not None):
                out.setdefault(name, []).append(str(c.tags["cell"]))
    return out


def check_engines(chosen: list[str]) -> None:
    """A one-line ValueError naming ``--engines`` if one of ``chosen`` has no floor mode."""
    bad = [e for e in chosen if e not in engines.with_floor()]
    if bad:
        raise ValueError(f"--engines {' '.join(bad)}: no floor mode; the floor study runs "
                         f"{', '.join(engines.with_floor())}")


def floor_settings(args: argparse.Namespace, preset: dict[str, Any], cells: list[Cell]) -> dict[str, Any]:
    """The study's settings (as ``studies.grid.grid_settings``, every floor engine's config recorded)."""
    ns = int_list_option("--n", args.n, low=1) if args.n else list(preset["n"])
    periods, settle = run_length(args, preset)
    names = engines.with_floor()
    return {"study": "floor", "n": ns, "seeds": {e: _seeds(args, preset, e) for e in names}, "periods": periods,
            "settle": settle, "configs": floor_engine_configs(args, names, cells),
            "cells": [c.to_json() for c in cells], **({} if args.start == "crystal" else {"start": args.start})}


def floor_engine_configs(args: argparse.Namespace, names: list[str], cells: list[Cell]) -> dict[str, dict[str, Any]]:
    """Each floor engine's config from its ``--dt-E`` / ``--set-E`` options (``engine_configs``), by the floor
    study's rule: every run is on the floor, so

    * an engine's floor setting needs no ``floor=true`` beside it (``--set-mujoco floor_damping=4000`` was
      refused, "used with floor=True only", although no run of the study is planar): where the engine's config
      refuses the settings as given and takes them with ``floor=true``, they are recorded with it, as the
      committed ``--set-mujoco floor=true --set-mujoco floor_damping=4000`` folder recorded them (so both
      commands resume it); settings the planar config takes are recorded as before (the committed folders
      resume as they are);
    * a setting that contradicts the study is refused in one line naming it (:func:`contradiction`)."""
    for name in names:
        contradiction(name, getattr(args, dest("set", name)) or [], cells)
    chosen = argparse.Namespace(**vars(args))
    for name in names:
        items = list(getattr(args, dest("set", name)) or [])
        if not items or "floor" in parse_settings(items):
            continue
        entry, dt = engines.get(name), getattr(args, dest("dt", name))
        try:
            engine_config(entry, items, dt)
        except (ValueError, TypeError):
            # Refused as given: with the floor (refused either way, its message is the one that applies here).
            setattr(chosen, dest("set", name), ["floor=true", *items])
    return engine_configs(chosen, names)


def contradiction(name: str, items: list[str], cells: list[Cell]) -> None:
    """A one-line ValueError naming ``--set-<name>`` if ``items`` (its KEY=VALUE settings) contradict the floor
    study: ``floor`` other than true (every run of the study is on the floor), or a field the cells set (the
    floor friction and the rolling resistance are the study's axes, chosen with ``--only``: the cell's value
    would silently replace the one given, or run in rows tagged otherwise: MuJoCo's rolling friction in its cells
    tagged mu_roll = 0, which leave the field at its default), or a rolling resistance where the engine's cells
    have none. The fields are those of ``cells`` and of today's grid (:func:`floor_cells`): a folder recorded
    before MuJoCo's rolling cells has none that sets ``floor_rolling_friction``, and refuses it all the same."""
    entry = engines.get(name)
    settings = parse_settings(items)
    ours = [c.config[name] for c in [*cells, *floor_cells()] if name in c.config]
    for key, raw in settings.items():
        if key == "floor":
            try:
                floor = entry.make_config({"floor": raw}).floor
            except ValueError:
                floor = None
            if floor is not True:
                raise ValueError(f"--set-{name} floor={raw}: the floor study runs every engine on its floor, so "
                                 "floor must be true (the study's value; leave it out); planar disks are the other "
                                 "studies' (swirl study reversal)")
        elif any(key in c for c in ours):
            values = ", ".join(dict.fromkeys(f"{c[key]:g}" if isinstance(c[key], float) else str(c[key])
                                             for c in ours if key in c))
            fate = ("replaced by the cell's" if all(key in c for c in ours) else
                    "replaced by the cell's where a cell sets it and run in the rows of the others, tagged otherwise")
            raise ValueError(f"--set-{name} {key}={raw}: the floor study's cells set {key} ({values}; choose "
                             f"cells with --only), so this value would be {fate}; leave it out")
        elif key in rolling_fields(entry, ours):
            raise ValueError(f"--set-{name} {key}={raw}: a rolling resistance, which the floor study's mu_roll "
                             f"cells set and {name}'s floor has none of in this study (its rows are tagged "
                             "mu_roll = 0); allowed: the default, 0; leave it out")


def rolling_fields(entry: engines.Engine, ours: list[dict[str, Any]]) -> set[str]:
    """The config fields of ``entry`` that give its floor rolling resistance but that no cell sets: the numeric
    floor fields whose name says rolling, where the cells never ask the entry for rolling resistance
    (``floor_settings(mu, mu_roll > 0)`` is None: an engine with a floor but no rolling map; every floor engine
    maps one today, MuJoCo's since its condim 6 cells)."""
    if entry.floor_settings(0.1, MU_ROLLS[0]) is not None:
        return set()
    default = entry.default_config().to_dict()
    return {k for k, v in default.items() if "rolling" in k and isinstance(v, float) and not any(k in c for c in ours)}


def cmd_floor(args: argparse.Namespace) -> int:
    out = Path(args.out)
    made: dict[str, Any] = {}

    def derive() -> None:
        made["t"] = summaries(out, n_boot=args.n_boot)

    if not args.summary_only:
        check_engines(args.engines)
        preset = chosen_preset(args, PRESETS)
        cells = study_cells(out, args.only)
        settings = floor_settings(args, preset, cells)
        for name, names in not_recorded(cells, args.engines, args.only).items():
            shown = ", ".join(names[:4]) + (f" and {len(names) - 4} more" if len(names) > 4 else "")
            print(f"note: {out / 'settings.json'} records {shown} without {name} (recorded before {name} had these "
                  f"cells): no {name} rows for them here; a new --out folder runs them", file=sys.stderr)
        run_grid(args, settings, select_cells(cells, args.only, "cell"), FLOOR_TAGS, ["cell"], "floor", derive,
                 extend_cells=True, extra_columns=FLOOR_COLUMNS)
        if args.estimate:  # the plan and estimate printed, nothing run: no summary
            return 0
    else:
        derive()
    t, t1 = made["t"]
    print(format_summary(t), flush=True)
    if not t1.empty:
        print(t1.to_string(index=False, float_format=lambda v: f"{v:.3g}"), flush=True)
    print(f"tables in {out}; draw the figure with: swirl plot floor {out}", file=sys.stderr)
    return 0


def register(sub: argparse._SubParsersAction, groups: dict[str, argparse._SubParsersAction]) -> None:
    from .options import add_command, add_plot_command

    p = add_command(groups["study"], "floor", __doc__, "spheres on the dish's floor: f(N) and N_c against floor "
                    "friction and rolling resistance, per engine with a floor mode", cmd_floor,
                    "\nPresets: --reduced (default; the committed first pass) and --full. " + PRESET_RULE)
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--reduced", action="store_true", help="reduced preset (default): 8 N, 2 seeds, 10 + 20 periods")
    mode.add_argument("--full", action="store_true", help="full preset: N = 1..42, 4 seeds, 10 + 20 periods")
    add_grid_options(p, "studies/results/floor")
    floor = engines.with_floor()
    for action in p._actions:  # only the engines with a floor mode are offered (and run by default)
        if action.dest == "engines":
            action.choices, action.default = floor, list(floor)
            action.help = f"engines to run now, any with a floor mode (default: {' '.join(floor)})"
    add_plot_command(groups["plot"], "floor", __doc__, "f(N) and N_c from a `swirl study floor` folder",
                     plot_floor, "a `swirl study floor` output folder")

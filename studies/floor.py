"""``swirl study floor``: f(N) of solid spheres on the dish's floor, against floor friction and rolling resistance.

The paper's disks were ceramic spheres rolling on the Petri dish's floor. Every engine with a floor mode
(``Engine.floor_settings``: ``dem`` and ``dem-spring``, docs/engines.md "On a floor"; ``mujoco``,
``MujocoConfig(floor=True)``) runs the same grid of *cells*, all with solid-sphere inertia
(``Scene.inertia_factor = 0.4``) and the engine's default floor stiffness and damping:

    mu<m>               floor friction mu_floor = m, no rolling resistance (m in MU_FLOORS: 0, 0.05, 0.1, 0.2, 0.5)
    mu<m>_roll<r>       the same with rolling resistance mu_roll = r (MU_ROLLS: 0.002, 0.01; soft engine: Luding's
                        sds model, ``floor_rolling="sds"``). Not at mu_floor = 0 (a frictionless floor exerts no
                        tangential force, so a rolling torque there only damps spins the sphere-sphere contacts give)
                        and not on MuJoCo (condim 3: no rolling friction in its floor mode)
    <cell>_locked       the cell at N = 1 only (when the N values include 1), from the start locked to the drive
                        (``reference_dem.starts`` ``locked``: the disk at the wall co-moving with the dish's circular
                        motion) instead of the placement start (``--start``, default crystal)

Why these mu_roll: the rolling-friction coefficient (rolling torque / (R F_N)) of hard spheres on hard flat
surfaces is 1e-3 .. 1e-2 in the DEM literature (e.g. Ai et al., Powder Technol. 206, 269 (2011), and the
values they quote for glass beads and steel balls); 0.002 and 0.01 bracket that range. A rolling sphere then
decelerates at (5/7) mu_roll g = 1.4 .. 7 cm/s^2, against the drive's A omega^2 = 313 cm/s^2.

Output folder (``--out``; the committed first pass is ``studies/results/floor``):

    settings.json, provenance.json   as for every study (a rerun with the same settings resumes)
    runs.csv          one row per (cell, engine, N, seed): the reversal study's columns + cell, mu_floor, mu_roll
                      (the ``start`` column names each row's start protocol)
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
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from reference_dem import Scene
from reference_dem.atomic import save_figure

from . import engines
from .critical import NC_COLUMNS, PAPER_NC, curve_row, nc_text, seed_means, tag
from .derived import stored_or, write_derived
from .figures import engine_order, engine_style, figures_dir, read_runs, use_agg
from .floor_grid import MU_FLOORS, MU_ROLLS, ROLL_STYLES
from .floor_plane import plot_plane
from .grid import _seeds, add_grid_options, run_grid, select_cells
from .labels import floor_words_of
from .options import engine_config, parse_settings
from .study_options import PRESET_RULE, chosen_preset, dest, engine_configs, int_list_option, run_length
from .sweep import Cell

#: Solid spheres: the floor's bodies.
SPHERE = {"inertia_factor": 0.4}
#: N of the plateau and of the paper's two figures (co-rotating at 26, counter-rotating at 37).
PLATEAU_N, PAPER_FIGURE_N = 10, (26, 37)

PRESETS: dict[str, dict[str, Any]] = {
    # The committed first pass (studies/results/floor, with --engines dem --only mu0,mu0.1,mu0.5): the transition
    # region on 2 shared cores, at the main study's quick run length (10 + 20 periods).
    "reduced": {"n": [10, 20, 26, 30, 32, 34, 37, 40], "seeds": 2, "periods": 20.0, "settle": 10.0},
    # Every N of the paper, 4 seeds, the main study's quick run length.
    "full": {"n": list(range(1, 43)), "seeds": 4, "periods": 20.0, "settle": 10.0},
}

FLOOR_TAGS = ["cell", "mu_floor", "mu_roll"]


def cell_name(mu_floor: float, mu_roll: float = 0.0, locked: bool = False) -> str:
    return f"mu{mu_floor:g}" + (f"_roll{mu_roll:g}" if mu_roll else "") + ("_locked" if locked else "")


def floor_cells() -> list[Cell]:
    """The grid (module docstring): per (mu_floor, mu_roll) a placement cell and its N = 1 locked cell, each on
    the floor engines that have that setting (``Engine.floor_settings``), their floor fields as config."""
    cells = []
    for mu in MU_FLOORS:
        for roll in (0.0, *MU_ROLLS):
            if roll and mu == 0.0:
                continue
            config = {name: engines.get(name).floor_settings(mu, roll) for name in engines.with_floor()}
            config = {name: c for name, c in config.items() if c is not None}
            tags = {"mu_floor": mu, "mu_roll": roll}
            for locked in (False, True):
                cells.append(Cell({"cell": cell_name(mu, roll, locked), **tags}, dict(SPHERE), config,
                                  engines=tuple(config), start="locked" if locked else None,
                                  n=(1,) if locked else None))
    return cells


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
    would silently replace the one given), or a rolling resistance where the engine's cells have none (MuJoCo's
    floor runs condim 3 in this study: rows tagged mu_roll = 0 would have run another floor)."""
    entry = engines.get(name)
    settings = parse_settings(items)
    ours = [c.config[name] for c in cells if name in c.config]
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
            raise ValueError(f"--set-{name} {key}={raw}: the floor study's cells set {key} ({values}; choose "
                             "cells with --only), so this value would be replaced by the cell's; leave it out")
        elif key in rolling_fields(entry, ours):
            raise ValueError(f"--set-{name} {key}={raw}: a rolling resistance, which the floor study's mu_roll "
                             f"cells set and {name}'s floor has none of in this study (its rows are tagged "
                             "mu_roll = 0); allowed: the default, 0; leave it out")


def rolling_fields(entry: engines.Engine, ours: list[dict[str, Any]]) -> set[str]:
    """The config fields of ``entry`` that give its floor rolling resistance but that no cell sets: the numeric
    floor fields whose name says rolling (``floor_rolling_friction`` of MuJoCo's condim 6), where the cells
    never ask the entry for rolling resistance (``floor_settings(mu, mu_roll > 0)`` is None)."""
    if entry.floor_settings(0.1, MU_ROLLS[0]) is not None:
        return set()
    default = entry.default_config().to_dict()
    return {k for k, v in default.items() if "rolling" in k and isinstance(v, float) and not any(k in c for c in ours)}


def _at(means: pd.DataFrame, n: int) -> tuple[float, float]:
    """(seed mean, its error) at N = ``n`` of a :func:`seed_means` table; NaNs where it has none."""
    if means.empty:
        return np.nan, np.nan
    row = means[means["n"] == n]
    return (float(row["mean"].iloc[0]), float(row["err"].iloc[0])) if len(row) else (np.nan, np.nan)


def summaries(out: Path, n_boot: int = 1000, write: bool = True) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``summary.csv`` and ``n1.csv`` (module docstring), written (``write``; ``studies.derived``) and returned."""
    df = read_runs(out, columns=tuple(FLOOR_TAGS), study="floor")
    locked = df["cell"].astype(str).str.endswith("_locked")
    rows = []
    for (mu, roll, engine), g in df[~locked].groupby(["mu_floor", "mu_roll", "engine"], sort=True):
        g = g[g["n"] > 1]  # f is undefined for a lone sphere: its state is n1.csv's
        if g.empty:
            continue
        curve, means = curve_row(g, "f", n_boot), seed_means(g, "f")
        row = {"cell": cell_name(mu, roll), "mu_floor": mu, "mu_roll": roll, "engine": engine,
               **{k: curve[k] for k in (*NC_COLUMNS, "f_min", "f_min_err", "n_at_f_min", "n_min", "f_at_n_min",
                                        "n_max", "f_at_n_max")}}
        for n in (PLATEAU_N, *PAPER_FIGURE_N):
            row[f"f_{n}"], row[f"f_{n}_err"] = _at(means, n)
        rows.append({**row, "seeds": int(g["seed"].nunique()), "runs": len(g)})
    scene = Scene(n=1)
    lone = []
    for (mu, roll, engine, start), g in df[df["n"] == 1].groupby(["mu_floor", "mu_roll", "engine", "start"]):
        row = {"mu_floor": mu, "mu_roll": roll, "engine": engine, "start": start, "seeds": int(g["seed"].nunique())}
        for col in ("com_radius", "omega_wall", "omega_l"):
            m = seed_means(g, col)  # empty where no run has the value (omega_l of a lone sphere may be NaN)
            row[col], row[f"{col}_err"] = _at(m, 1)
        # an angle: its circular mean over seeds (an arithmetic one would put +pi and -pi at 0)
        z = np.exp(1j * g["phase_lag"].dropna().to_numpy(float))
        row["phase_lag"] = float(np.angle(z.mean())) if z.size else np.nan
        row["phase_lag_spread"] = float(np.sqrt(max(0.0, -2 * np.log(min(abs(z.mean()), 1.0))))) if z.size else np.nan
        row["wall_gap"] = scene.dish_radius - scene.disk_radius - row["com_radius"]
        lone.append(row)
    t, t1 = pd.DataFrame(rows), pd.DataFrame(lone)
    if write:
        write_derived(out, {"summary.csv": t.to_csv(index=False), "n1.csv": t1.to_csv(index=False)},
                      {"n_boot": n_boot})
    return t, t1


def format_summary(t: pd.DataFrame) -> str:
    if t.empty:
        return "no floor runs with N > 1"

    def pm(n: int) -> tuple[str, int, Any]:
        return (f"f({n})", 14, lambda r: "" if not np.isfinite(r[f"f_{n}"]) else
                f"{r[f'f_{n}']:+.2f} +- {r[f'f_{n}_err']:.2f}")

    return nc_text(t, [tag("cell", 16), tag("engine", 11)], [pm(PLATEAU_N), *(pm(n) for n in PAPER_FIGURE_N)])


def cmd_floor(args: argparse.Namespace) -> int:
    out = Path(args.out)
    made: dict[str, Any] = {}

    def derive() -> None:
        made["t"] = summaries(out, n_boot=args.n_boot)

    if not args.summary_only:
        check_engines(args.engines)
        preset = chosen_preset(args, PRESETS)
        cells = floor_cells()
        settings = floor_settings(args, preset, cells)
        run_grid(args, settings, select_cells(cells, args.only, "cell"), FLOOR_TAGS, ["cell"], "floor", derive)
    else:
        derive()
    t, t1 = made["t"]
    print(format_summary(t), flush=True)
    if not t1.empty:
        print(t1.to_string(index=False, float_format=lambda v: f"{v:.3g}"), flush=True)
    print(f"tables in {out}; draw the figure with: swirl plot floor {out}", file=sys.stderr)
    return 0


# ---- figure ------------------------------------------------------------------------------------------

#: The N_c panel's marker per rolling resistance (0: none).
ROLL_MARKERS = {0.0: "o", 0.002: "s", 0.01: "D"}
#: One colour per floor friction; line style per rolling resistance.
MU_COLORS = {0.0: "tab:blue", 0.05: "tab:green", 0.1: "tab:orange", 0.2: "tab:purple", 0.5: "tab:red"}
#: The committed main study (planar disks, I = m r^2/2): the figure's reference curve per engine.
PLANAR = Path(__file__).resolve().parent / "results" / "full"


def _planar(engine: str) -> pd.DataFrame | None:
    try:
        full = read_runs(PLANAR, study="reversal")
    except (ValueError, OSError):
        return None
    g = full[full["engine"] == engine]
    return seed_means(g[g["n"] > 1], "f") if len(g) else None


def plot_floor(folder: Path, out: Path | None = None) -> list[Path]:
    """``fig_floor.png`` and ``fig_floor_plane.png`` (module docstring) from ``folder``; returns the files
    written."""
    plt = use_agg()
    df = read_runs(folder, columns=tuple(FLOOR_TAGS), study="floor")
    df = df[~df["cell"].astype(str).str.endswith("_locked") & (df["n"] > 1)]
    if df.empty:
        raise ValueError(f"{folder}: no floor runs with N > 1 to draw")
    out = figures_dir(folder, out)
    table = stored_or(folder, "summary.csv", lambda: summaries(folder, write=False)[0])
    names = engine_order(df["engine"])
    # Each row's f(N) key sits below its panel (inside, it hid the planar curve's first points): room for it.
    keys = max(1 + 2 * len(df[df["engine"] == e].groupby(["mu_floor", "mu_roll"])) for e in names)  # 2 lines
    fig, axs = plt.subplots(len(names), 3, figsize=(16, (4.6 + 0.16 * keys) * len(names)), squeeze=False,
                            gridspec_kw={"width_ratios": [1.4, 1.1, 0.9]})
    n_run = sorted(df["n"].unique())
    for i, engine in enumerate(names):
        a, z, b = axs[i]
        ref = _planar(engine)
        for ax in (a, z):
            if ref is not None:
                ax.errorbar(ref["n"], ref["mean"], yerr=ref["err"], color="0.55", lw=1, ms=3, marker=".", capsize=1.5,
                            label=f"planar disks, no floor, I = m r²/2 (main study, {PLANAR.name}/)")
        g_e = df[df["engine"] == engine]
        rolling = engines.get(engine).rolling_model or "?"  # each engine's own model (the rows' config says which)
        # The floor's contact as each cell's rows ran it (MuJoCo's condim, the rolling model and its parameter):
        # another condim or rolling model is another floor, never read as this one. What every cell shares goes
        # in the title, the rest in the cell's key.
        cells = {key: _phrases(floor_words_of(engine, g["config"]) if "config" in g else [])
                 for key, g in g_e.groupby(["mu_floor", "mu_roll"], sort=True)}
        shared = [w for w in next(iter(cells.values()), []) if len(cells) > 1 and all(w in c for c in cells.values())]
        for (mu, roll), g in g_e.groupby(["mu_floor", "mu_roll"], sort=True):
            m = seed_means(g, "f")
            r = table[(table["engine"] == engine) & (table["mu_floor"] == mu) & (table["mu_roll"] == roll)]
            nc = ("no sign change" if r.empty or not np.isfinite(r["N_c"].iloc[0]) else
                  f"N_c = {r['N_c'].iloc[0]:.1f} [{r['ci_low'].iloc[0]:.1f}, {r['ci_high'].iloc[0]:.1f}]")
            own = [w for w in cells[(mu, roll)] if w not in shared]
            what = own or [f"μ_floor = {mu:g}", f"μ_roll = {roll:g} ({rolling})" if roll else "no rolling resistance"]
            for ax in (a, z):
                ax.errorbar(m["n"], m["mean"], yerr=m["err"], color=MU_COLORS.get(mu, "k"),
                            ls=ROLL_STYLES.get(roll, "-."), marker="o", ms=4, capsize=2, lw=1.2,
                            label=_lines([*what[:-1], f"{what[-1]}: {nc}"]) if ax is a else None)
        for ax in (a, z):
            ax.axhline(0, color="k", lw=0.8)
            ax.axvline(PAPER_NC, color="0.5", ls=":", lw=1)
            ax.set_xlabel("number of spheres N")
            ax.set_ylabel("cluster angular velocity f [rad/s]")
        z.set_xlim(23.5, 42.5)
        z.set_ylim(-1.5, 2.5)
        seeds = int(g_e["seed"].nunique())
        a.set_title(f"{engine} ({engine_style(engine)['label']}) run as spheres on the floor, I = 2/5 m r²\n"
                    f"dt = {g_e['dt'].iloc[0]:g} s, seed mean of {seeds} seeds, {g_e['settle'].iloc[0]:g} + "
                    f"{g_e['periods'].iloc[0]:g} periods; error bars: the seed mean's error"
                    + (f"\n{_lines(['floor in every cell: ' + shared[0], *shared[1:]], 100)}" if shared else ""),
                    fontsize=9.5)
        z.set_title("zoom on the reversal (dotted line: the paper's N_c = 32)", fontsize=9.5)
        a.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0, -0.13), frameon=False)
        t = table[table["engine"] == engine]
        # Points only, one marker per rolling resistance, side by side at a shared mu_floor: a line joined cells
        # across ones the series did not run (mu_roll = 0.01 from 0.1 to 0.5 over 0.2), a trend not measured.
        rolls = {mu: sorted(g["mu_roll"]) for mu, g in t.groupby("mu_floor")}  # the series run at each mu_floor
        said: set[str] = set()
        for roll, g in t.groupby("mu_roll", sort=True):
            ok = np.isfinite(g["N_c"]).to_numpy()
            lo = np.where(np.isfinite(g["ci_low"]), g["N_c"] - g["ci_low"], 0)
            hi = np.where(np.isfinite(g["ci_high"]), g["ci_high"] - g["N_c"], 0)
            x = g["mu_floor"] + [0.015 * (rolls[mu].index(roll) - (len(rolls[mu]) - 1) / 2) for mu in g["mu_floor"]]
            b.errorbar(x[ok], g["N_c"][ok], yerr=[lo[ok], hi[ok]], marker=ROLL_MARKERS.get(roll, "P"), capsize=3,
                       ls="", color="k",
                       label="no rolling resistance" if not roll else f"μ_roll = {roll:g} ({rolling})")
            # no crossing: f <= 0 already at the smallest N run (N_c below it) or > 0 up to the largest
            for (_, r), xr in zip(g[~ok].iterrows(), x[~ok], strict=True):
                below = r["f_at_n_min"] <= 0
                # The series' own marker, open: which series has no crossing stays readable where two share a cell.
                text = (f"open marker: no crossing, f ≤ 0 from N = {r['n_min']:g} (N_c < {r['n_min']:g})" if below
                        else f"open marker: no crossing, f > 0 up to N = {r['n_max']:g} (N_c > {r['n_max']:g})")
                b.plot([xr], [r["n_min"] if below else r["n_max"]], marker=ROLL_MARKERS.get(roll, "P"), color="k",
                       mfc="none", ms=7, ls="", label=None if text in said else text)
                said.add(text)
        b.set_xticks(sorted(set(t["mu_floor"])), [f"{m:g}" for m in sorted(set(t["mu_floor"]))], fontsize=8)
        b.set_ylim(n_run[0] - 1.5, n_run[-1] + 1.5)  # every row on the N range run, so the rows compare
        b.axhline(PAPER_NC, color="gold", lw=2, label="paper: N_c ≈ 32")
        b.set_xlabel("floor friction μ_floor")
        b.set_ylabel("N_c (first + to − crossing of f) [spheres]")
        b.set_title("N_c with its 95 % bootstrap interval", fontsize=9.5)
        b.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0, -0.13), frameon=False)
    fig.tight_layout()
    path = out / "fig_floor.png"
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return [path, plot_plane(folder, out, summarize=lambda f: summaries(f, write=False)[0])]


def _phrases(words: list[str]) -> list[str]:
    """The comma-separated phrases of floor words (``Engine.floor_words``, "floor: " dropped), commas inside
    parentheses kept; several configs' words joined by "; or "."""
    out, depth, start = [], 0, 0
    text = "; or ".join(w.removeprefix("floor: ") for w in words)
    for k, ch in enumerate(text):
        depth += (ch == "(") - (ch == ")")
        if depth == 0 and text.startswith(", ", k):
            out.append(text[start:k])
            start = k + 2
    return [*out, text[start:]] if text else []


def _lines(phrases: list[str], width: int = 90) -> str:
    """``phrases`` joined by ", ", broken into lines of about ``width`` characters between phrases only (a
    legend key as wide as its panel: wider ones pushed the figure's layout apart)."""
    lines = [""]
    for p in phrases:
        if lines[-1] and len(lines[-1]) + 2 + len(p) > width:
            lines[-1] += ","
            lines.append(p)
        else:
            lines[-1] += (", " if lines[-1] else "") + p
    return "\n".join(lines)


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

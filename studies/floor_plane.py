"""The floor study confronted with the experiment: ``fig_floor_plane.png`` (``swirl plot floor DIR`` draws it
beside ``fig_floor.png``).

The paper's experiment shows the cluster co-rotating at N = 26 and counter-rotating at N = 37, with N_c near
32 (``studies.critical.PAPER_NC``). For every model (an engine of a floor study folder) and every cell of the
(mu_floor, mu_roll) plane it ran, :func:`verdict` says whether the cell gives that picture:

    "experiment"      f(26) > 0 and f(37) < 0, each by more than 2 errors of its seed mean, and the 95 %
                      bootstrap interval of N_c (the first + to - crossing) reaches within NC_NEAR of 32
    "both states"     co-rotation at 26 and counter-rotation at 37 as above, N_c farther from 32
    "counter at 26"   f(26) < 0 by more than 2 errors (the co-rotation is gone below the paper's N_c)
    "co at 37"        f(37) > 0 by more than 2 errors (no counter-rotation at the paper's N = 37)
    "undecided"       neither sign settled at 26 or 37 (within 2 errors of 0), or that N was not run

The models are the engines of ``DIR/summary.csv`` and of every sibling floor study folder ``DIR_*`` (e.g.
``studies/results/floor_bullet``, the Bullet engine's rows of the same study, or
``studies/results/floor_mujoco_impratio10``, MuJoCo with another setting): one row of panels each, named with its
folder and the engine settings in which the folder differs from the engine's defaults (:func:`changed_settings`), so
a controlled test's rows are never read as the default model's. Per model: (a) the plane as a grid of cells coloured
by verdict, each cell printing N_c with its interval and f(26) with its error; (b) N_c against mu_floor with its 95
% interval, one line per mu_roll; (c) f(26) and f(37) against mu_floor with their errors. Cells a model does not
run (:func:`planned`: a frictionless floor with rolling resistance; a cell the folder's settings.json records
without that engine, as MuJoCo's rolling cells in the folders recorded before they were mapped) are marked "not in
this model", cells it would run but has no rows for yet "not run".

Units: f in rad/s (positive: with the drive), N_c in spheres, mu_floor and mu_roll dimensionless.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .critical import PAPER_NC

#: How near N_c's interval must come to the paper's 32 [spheres] for a cell to count as the experiment's picture:
#: the paper reads N_c off f(N) at integer N, and 26 and 37 are its two figures.
NC_NEAR = 2.0
#: The significance asked of a sign: the seed mean beyond this many of its errors from 0.
SIGMAS = 2.0
#: Where the literature puts the experiment's floor (docs/results/floor.md, "Friction coefficients from the
#: literature"): sliding friction from 0.16 (glass beads on glass, measured) to 0.8 (tabulated, PMMA), rolling
#: friction of hard spheres on hard flats 1e-5 .. 1e-4, i.e. in the plane's row without rolling resistance.
LITERATURE = {"mu_floor": (0.16, 0.8), "mu_roll": (1e-5, 1e-4)}
VERDICTS = {
    "experiment": ("#1a9850", "co-rotates at N = 26, counter-rotates at 37, N_c within 2 of 32 (the experiment)"),
    "both states": ("#a6d96a", "co-rotates at 26, counter-rotates at 37, N_c farther than 2 from 32"),
    "counter at 26": ("#d73027", "counter-rotates already at N = 26"),
    "co at 37": ("#fdae61", "still co-rotates at N = 37"),
    "undecided": ("#ffffbf", "sign at 26 or 37 within 2 errors of 0"),
}


def verdict(row: pd.Series | dict) -> str:
    """The verdict (module docstring) of one ``summary.csv`` row."""
    f26, e26, f37, e37 = (float(row[k]) for k in ("f_26", "f_26_err", "f_37", "f_37_err"))
    if not (np.isfinite(f26) and np.isfinite(f37)):
        return "undecided"
    if f26 + SIGMAS * e26 < 0:
        return "counter at 26"
    if f37 - SIGMAS * e37 > 0:
        return "co at 37"
    if not (f26 - SIGMAS * e26 > 0 and f37 + SIGMAS * e37 < 0):
        return "undecided"
    lo, hi = float(row["ci_low"]), float(row["ci_high"])
    near = np.isfinite(row["N_c"]) and lo <= PAPER_NC + NC_NEAR and hi >= PAPER_NC - NC_NEAR
    return "experiment" if near else "both states"


def model_folders(folder: Path) -> list[Path]:
    """``folder`` and its sibling floor study folders ``folder_*`` that hold rows (module docstring)."""
    folder = Path(folder)
    out = [folder]
    for sib in sorted(folder.parent.glob(f"{folder.name}_*")):
        try:
            study = json.loads((sib / "settings.json").read_text()).get("study")
        except (OSError, ValueError, AttributeError):
            continue
        if study == "floor" and (sib / "runs.csv").exists():
            out.append(sib)
    return out


def changed_settings(folder: Path, engine: str) -> dict[str, Any]:
    """The settings of ``engine`` in ``folder/settings.json`` that differ from the engine's defaults, leaving out
    the fields the cells set (floor, mu_floor, rolling resistance): what makes a sibling folder's model another
    physics than the engine's default floor (e.g. ``{"impratio": 10.0}``). {} where the folder names none."""
    from . import engines

    try:
        settings = json.loads((Path(folder) / "settings.json").read_text())
    except (OSError, ValueError):
        return {}
    config = (settings.get("configs") or {}).get(engine)
    entry = engines.ENGINES.get(engine)
    if not config or entry is None:
        return {}
    cell_keys = {k for c in settings.get("cells") or [] for k in (c.get("config") or {}).get(engine, {})}
    fields = {f.name for f in dataclasses.fields(entry.config_class)}
    changed = entry.changed_settings(entry.config_class(**{k: v for k, v in config.items() if k in fields}))
    return {k: v for k, v in changed.items() if k not in cell_keys}


def planned(folder: Path, engine: str) -> Callable[[float, float], bool]:
    """Whether ``engine``'s model in ``folder`` runs the cell (mu_floor, mu_roll): never with rolling resistance on
    a frictionless floor; where ``folder/settings.json`` records the cell, whether it lists ``engine`` (the stored
    settings decide, as ``studies.floor.as_recorded`` does for a resume); elsewhere (a cell or a folder without a
    record) whether today's map gives the engine that cell (``Engine.floor_settings``)."""
    from . import engines

    listed: dict[tuple[float, float], set[str] | None] = {}
    try:
        cells = json.loads((Path(folder) / "settings.json").read_text()).get("cells") or []
        for c in cells:
            key = (float(c["tags"]["mu_floor"]), float(c["tags"]["mu_roll"]))
            names = c.get("engines")
            if names is None or listed.get(key, set()) is None:
                listed[key] = None  # a cell of every engine
            else:
                listed[key] = (listed.get(key) or set()) | set(names)
    except (OSError, ValueError, AttributeError, KeyError, TypeError):
        listed = {}
    entry = engines.ENGINES.get(engine)

    def runs(mu: float, roll: float) -> bool:
        if roll and mu == 0:
            return False
        if (mu, roll) in listed:
            names = listed[(mu, roll)]
            return names is None or engine in names
        return entry is None or entry.floor_settings(mu, roll) is not None

    return runs


def plane_table(folders: list[Path], summarize: Callable[[Path], pd.DataFrame] | None = None) -> pd.DataFrame:
    """The summary rows of every folder (the stored ``summary.csv``, else ``summarize(folder)``: the floor
    study's summaries computed from its runs), with a ``folder`` column and the ``verdict`` of each row."""
    from .derived import stored_or

    def missing(f: Path) -> pd.DataFrame:
        raise ValueError(f"{f}: no summary.csv (make it with: swirl study floor --summary-only --out {f})")

    parts = []
    for f in folders:
        t = stored_or(f, "summary.csv", lambda f=f: (summarize or missing)(f))
        if len(t):
            parts.append(t.assign(folder=Path(f).name))
    if not parts:
        return pd.DataFrame()
    t = pd.concat(parts, ignore_index=True)
    t["verdict"] = [verdict(r) for _, r in t.iterrows()]
    return t


def _nc_text(r: pd.Series) -> str:
    if np.isfinite(r["N_c"]):
        return f"N_c {r['N_c']:.1f}\n[{r['ci_low']:.1f}, {r['ci_high']:.1f}]"
    if r["f_at_n_min"] <= 0:
        return f"no crossing:\nf ≤ 0 from N = {r['n_min']:g}"
    return f"no crossing:\nf > 0 to N = {r['n_max']:g}"


def _f_text(r: pd.Series, n: int) -> str:
    return "" if not np.isfinite(r[f"f_{n}"]) else f"f({n}) {r[f'f_{n}']:+.2f} ± {r[f'f_{n}_err']:.2f}"


def _plane(ax: Any, t: pd.DataFrame, mus: list[float], rolls: list[float],
           possible: Callable[[float, float], bool]) -> None:
    from matplotlib.patches import Patch, Rectangle

    for i, mu in enumerate(mus):
        for j, roll in enumerate(rolls):
            r = t[(t["mu_floor"] == mu) & (t["mu_roll"] == roll)]
            if len(r):
                r = r.iloc[0]
                ax.add_patch(Rectangle((i - 0.5, j - 0.5), 1, 1, color=VERDICTS[r["verdict"]][0], ec="w"))
                ax.text(i, j, f"{_nc_text(r)}\n{_f_text(r, 26)}\n{_f_text(r, 37)}", ha="center", va="center",
                        fontsize=6.3)
            else:
                cannot = not possible(mu, roll)
                ax.add_patch(Rectangle((i - 0.5, j - 0.5), 1, 1, fc="0.93", ec="w", hatch="" if cannot else "//"))
                ax.text(i, j, "not in this\nmodel" if cannot else "not run", ha="center", va="center", fontsize=7,
                        color="0.45")
    # the literature's region: from mu_floor 0.16 (placed between its neighbouring columns) past the last column,
    # in the row without rolling resistance (1e-5 .. 1e-4 is far below the next row's mu_roll)
    lo = LITERATURE["mu_floor"][0]
    i = max(k for k, m in enumerate(mus) if m <= lo)
    x0 = i + (lo - mus[i]) / (mus[i + 1] - mus[i]) if i + 1 < len(mus) else i
    ax.add_patch(Rectangle((x0, -0.47), len(mus) - 0.53 - x0, 0.94, fill=False, ls="--", lw=2.2, ec="k"))
    ax.set_xlim(-0.5, len(mus) - 0.5)
    ax.set_ylim(-0.5, len(rolls) - 0.5)
    ax.set_xticks(range(len(mus)), [f"{m:g}" for m in mus])
    ax.set_yticks(range(len(rolls)), [f"{r:g}" for r in rolls])
    ax.set_xlabel("floor friction μ_floor (dimensionless)")
    ax.set_ylabel("rolling resistance μ_roll (dimensionless)")
    handles = [Patch(color=c, label=label) for c, label in VERDICTS.values()]
    handles += [Patch(fill=False, ls="--", lw=2.2, ec="k", label="the literature's friction: μ_floor 0.16–0.8, "
                      "μ_roll 1e-5–1e-4 (docs/results/floor.md)"),
                Patch(fc="0.93", hatch="//", label="not run in this pass"),
                Patch(fc="0.93", label="not in this model (a frictionless floor, or a cell this folder's settings "
                      "give the engine no runs in)")]
    ax.legend(handles=handles, fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2)


def _curves(b: Any, c: Any, t: pd.DataFrame) -> None:
    from .floor_grid import MU_FLOORS, ROLL_FILLS, ROLL_STYLES

    rolls = {mu: sorted(g["mu_roll"]) for mu, g in t.groupby("mu_floor")}  # the series run at each mu_floor
    for roll, g in t.groupby("mu_roll", sort=True):
        g = g.sort_values("mu_floor")
        what = "no rolling resistance" if not roll else f"μ_roll = {roll:g}"
        ok = np.isfinite(g["N_c"]).to_numpy()
        # On the whole mu_floor grid: a cell this series did not run (or without a crossing) is a gap in its
        # line, which joined 0.1 to 0.5 over an unrun 0.2 (a trend not measured). Where points stand alone, the
        # marker's fill tells the series, and the series stand side by side (they sat on one another).
        line = g.set_index("mu_floor").reindex(sorted({*MU_FLOORS, *t["mu_floor"]}))  # every mu of the model
        x = line.index + [0.012 * (rolls[mu].index(roll) - (len(rolls[mu]) - 1) / 2) if roll in rolls.get(mu, ())
                          else 0.0 for mu in line.index]
        style = {"ls": ROLL_STYLES.get(roll, "-."), "fillstyle": ROLL_FILLS.get(roll, "none"), "capsize": 3}
        if ok.any():
            # the line through N_c and each interval as it is (a bootstrap interval need not hold its N_c: errorbar's
            # offsets from N_c were then negative and the figure failed)
            b.plot(x, line["N_c"], marker="o", color="k", label=f"N_c, {what}", ls=style["ls"],
                   fillstyle=style["fillstyle"])
            b.errorbar(x, (line["ci_low"] + line["ci_high"]) / 2, yerr=(line["ci_high"] - line["ci_low"]).abs() / 2,
                       fmt="none", color="k", capsize=style["capsize"])
        said: set[str] = set()
        for (_, r), xr in zip(g[~ok].iterrows(), x[line.index.isin(g["mu_floor"][~ok])], strict=True):
            below = r["f_at_n_min"] <= 0
            text = (f"no crossing, {what}: f ≤ 0 from N = {r['n_min']:g}" if below
                    else f"no crossing, {what}: f > 0 up to N = {r['n_max']:g}")
            b.plot([xr], [r["n_min"] if below else r["n_max"]], marker="v" if below else "^", color="k", ms=8,
                   ls="", fillstyle=style["fillstyle"], label=None if text in said else text)  # in the key once
            said.add(text)
        for n, color in ((26, "tab:blue"), (37, "tab:red")):
            c.errorbar(x, line[f"f_{n}"], yerr=line[f"f_{n}_err"], marker="o" if n == 26 else "s", color=color,
                       label=f"f({n}), {what}", **style)
    b.axhspan(PAPER_NC - NC_NEAR, PAPER_NC + NC_NEAR, color="gold", alpha=0.3,
              label=f"paper: N_c ≈ {PAPER_NC} (± {NC_NEAR:g})")
    b.set_xlabel("floor friction μ_floor (dimensionless)")
    b.set_ylabel("N_c [spheres], 95 % bootstrap interval")
    c.axhline(0, color="k", lw=0.8)
    c.set_xlabel("floor friction μ_floor (dimensionless)")
    c.set_ylabel("f [rad/s], error of the seed mean")
    ticks = sorted({*MU_FLOORS, *t["mu_floor"]})  # the grid's and this model's other floor frictions (mu0.15)
    for ax in (b, c):
        ax.set_xlim(min(ticks) - 0.02, max(ticks) + 0.02)
        ax.set_xticks(ticks, [f"{m:g}" for m in ticks], rotation=90)
        ax.legend(fontsize=6)


#: The widest bracket of cells (in mu_floor) over which the f panel draws the boundary of f(26)'s sign.
BAND_BRACKET = 0.1


def _boundary(c: Any, t: pd.DataFrame, engine: str) -> None:
    """Where f(26) changes sign along mu_floor (``studies.floor_boundary``), a band on the f panel ``c``."""
    from .floor_boundary import sign_boundary

    b = sign_boundary(t, engine)
    # only where neighbouring cells place it, at most the grid's step 0.1 apart (the soft laws' fine cells 0.025,
    # MuJoCo's 0.2-0.3, Bullet's 0.1-0.2): a line over a wider bracket (MuJoCo's 0.2-0.5 before its cells 0.3 and
    # 0.4 ran) is no measurement
    if np.isfinite(b["mu_c"]) and b["above"] - b["below"] <= BAND_BRACKET + 1e-9:
        lo, hi = (b["ci_low"], b["ci_high"]) if np.isfinite(b["ci_low"]) else (b["mu_c"], b["mu_c"])
        c.axvspan(lo, hi, color="tab:blue", alpha=0.15, lw=0,
                  label=f"f(26) = 0 at μ_floor = {b['mu_c']:.3f} [{lo:.3f}, {hi:.3f}]\n(linear between the cells "
                  f"{b['below']:g} and {b['above']:g}; 95 %, seed errors)")
        c.legend(fontsize=6, loc="center right", framealpha=0.5)  # see-through: points near the boundary show


def plot_plane(folder: Path, out: Path, summarize: Callable[[Path], pd.DataFrame] | None = None) -> Path:
    """``out/fig_floor_plane.png`` (module docstring) from ``folder`` and its sibling floor folders (their
    ``summary.csv``, else ``summarize(folder)``, as :func:`plane_table`)."""
    from reference_dem.atomic import save_figure

    from .engines.defaults import settings_text
    from .figures import engine_order, engine_style, use_agg
    from .floor_grid import MU_FLOORS, MU_ROLLS

    plt = use_agg()
    t = plane_table(model_folders(folder), summarize)
    if t.empty:
        raise ValueError(f"{folder}: no floor summary rows to draw")
    models = [(f, e) for f in dict.fromkeys(t["folder"]) for e in engine_order(t[t["folder"] == f]["engine"])]
    mus = sorted({*MU_FLOORS, *t["mu_floor"]})
    rolls = sorted({0.0, *MU_ROLLS, *t["mu_roll"]})
    fig, axs = plt.subplots(len(models), 3, figsize=(19, 5.6 * len(models)), squeeze=False,
                            gridspec_kw={"width_ratios": [1.6, 1, 1]})
    for (name, engine), (a, b, c) in zip(models, axs, strict=True):
        g = t[(t["folder"] == name) & (t["engine"] == engine)]
        _plane(a, g, mus, rolls, planned(Path(folder).parent / name, engine))
        _curves(b, c, g)
        _boundary(c, g, engine)
        # summary.csv's seeds: a cell's most at any N (more seeds near a crossing), so a range is "at most"
        seeds = f"{g['seeds'].max():g}" if g["seeds"].nunique() == 1 else f"up to {g['seeds'].max():g}"
        changed = changed_settings(Path(folder).parent / name, engine)
        setting = f"settings: {settings_text(changed)}" if changed else "the engine's default settings"
        a.set_title(f"{engine} ({engine_style(engine)['label']}) run as solid spheres on its floor, rows of "
                    f"{name}/, {seeds} seeds per N\n{setting}; "
                    f"colour: the cell against the experiment (signs by > {SIGMAS:g} errors)", fontsize=9)
        b.set_title(f"{engine}: N_c against floor friction", fontsize=9)
        c.set_title(f"{engine}: f at the paper's N = 26 (circles) and 37 (squares)", fontsize=9)
    fig.tight_layout()
    path = Path(out) / "fig_floor_plane.png"
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path

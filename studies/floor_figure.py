"""The floor study's figure, ``swirl plot floor DIR`` (:mod:`studies.floor`'s docstring): ``fig_floor.png``, per
engine f against N per cell, a zoom on the reversal, the planar-disk reference curve and N_c against mu_floor; and
the confrontation over the (mu_floor, mu_roll) plane (:mod:`studies.floor_plane`). Drawn from the saved tables
only (runs.csv, summary.csv).

Units: angular velocities rad/s (positive counterclockwise), lengths cm.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from reference_dem.atomic import save_figure

from . import engines
from .critical import PAPER_NC, seed_means
from .derived import stored_or
from .figures import engine_order, engine_style, figures_dir, interval_bar, read_runs, use_agg
from .floor_grid import ROLL_STYLES
from .floor_plane import plot_plane
from .floor_summary import floor_runs, summaries
from .labels import floor_words_of

#: The N_c panel's marker per rolling resistance (0: none).
ROLL_MARKERS = {0.0: "o", 0.002: "s", 0.01: "D"}
#: One colour per floor friction; line style per rolling resistance.
MU_COLORS = {0.0: "tab:blue", 0.05: "tab:green", 0.1: "tab:orange", 0.2: "tab:purple", 0.5: "tab:red"}
#: The colours of floor frictions off the grid (``--only mu0.15``), in order of mu_floor.
OTHER_COLORS = ("tab:brown", "tab:pink", "tab:olive", "tab:cyan", "tab:gray", "gold", "navy", "lime")


def mu_colors(mus: Any) -> dict[float, str]:
    """A colour per floor friction of ``mus``: the grid's own, then OTHER_COLORS (black past them)."""
    other = sorted({float(m) for m in mus} - set(MU_COLORS))
    return {**MU_COLORS, **{m: OTHER_COLORS[k] if k < len(OTHER_COLORS) else "k" for k, m in enumerate(other)}}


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
    df = floor_runs(folder)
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
    colors = mu_colors(df["mu_floor"])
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
                ax.errorbar(m["n"], m["mean"], yerr=m["err"], color=colors[mu],
                            ls=ROLL_STYLES.get(roll, "-."), marker="o", ms=4, capsize=2, lw=1.2,
                            label=_lines([*what[:-1], f"{what[-1]}: {nc}"]) if ax is a else None)
        for ax in (a, z):
            ax.axhline(0, color="k", lw=0.8)
            ax.axvline(PAPER_NC, color="0.5", ls=":", lw=1)
            ax.set_xlabel("number of spheres N")
            ax.set_ylabel("cluster angular velocity f [rad/s]")
        z.set_xlim(23.5, 42.5)
        z.set_ylim(-1.5, 2.5)
        per = g_e.groupby(["mu_floor", "mu_roll", "n"])["seed"].nunique()  # more seeds near a crossing: a range
        seeds = f"{per.min()}" if per.min() == per.max() else f"{per.min()}–{per.max()}"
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
            x = g["mu_floor"] + [0.015 * (rolls[mu].index(roll) - (len(rolls[mu]) - 1) / 2) for mu in g["mu_floor"]]
            label = "no rolling resistance" if not roll else f"μ_roll = {roll:g} ({rolling})"
            # the interval as it is: a bootstrap interval need not hold its N_c (interval_bar; errorbar's offsets
            # from N_c were then negative and the figure failed)
            for k, ((_, r), xr) in enumerate(zip(g[ok].iterrows(), x[ok], strict=True)):
                interval_bar(b, xr, r["N_c"], r["ci_low"], r["ci_high"], horizontal=False, color="k", capsize=3,
                             marker=ROLL_MARKERS.get(roll, "P"), label=label if k == 0 else None)
            # no crossing: f <= 0 already at the smallest N run (N_c below it) or > 0 up to the largest
            for (_, r), xr in zip(g[~ok].iterrows(), x[~ok], strict=True):
                below = r["f_at_n_min"] <= 0
                # The series' own marker, open: which series has no crossing stays readable where two share a cell.
                text = (f"open marker: no crossing, f ≤ 0 from N = {r['n_min']:g} (N_c < {r['n_min']:g})" if below
                        else f"open marker: no crossing, f > 0 up to N = {r['n_max']:g} (N_c > {r['n_max']:g})")
                b.plot([xr], [r["n_min"] if below else r["n_max"]], marker=ROLL_MARKERS.get(roll, "P"), color="k",
                       mfc="none", ms=7, ls="", label=None if text in said else text)
                said.add(text)
        # off-grid cells crowd the ticks (0.1, 0.125, 0.15, ...): turned, so each stays readable
        b.set_xticks(sorted(set(t["mu_floor"])), [f"{m:g}" for m in sorted(set(t["mu_floor"]))], fontsize=8,
                     rotation=90)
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

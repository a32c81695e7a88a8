"""``swirl study ablation``: which ingredient of the contact model does the reversal need?

Each *variant* changes one thing at the paper's set-up (Scene defaults) and is run on each engine (by
default dem and pymunk) for N across the transition:

    baseline            the paper's parameters
    no_wall_friction    mu_wall = 0, mu_disk = 0.5
    no_disk_friction    mu_disk = 0, mu_wall = 0.5
    no_friction         mu_disk = mu_wall = 0
    mu=<x>              both frictions = x (x in [0, 1])
    e=<x>               disk-disk normal restitution x (0.1 ... 0.95), set through gamma_N (Scene.gamma_n,
                        e = exp(-gamma_N t_c / 2)); pymunk takes its elasticities from the same Scene, so
                        both engines see the same e (the disk-wall e follows from the same gamma_N)
    sphere_inertia      I = 2/5 m r^2 instead of the disk's 1/2 m r^2
    clipped_force       dem engine only: the normal force clipped at 0 (DemConfig.clip_attraction)

Output folder (``--out``; the committed run is ``studies/results/ablation``):

    settings.json, provenance.json   as for every study (a rerun with the same settings resumes)
    runs.csv          one row per (variant, engine, N, seed): the reversal study's columns + variant, param,
                      value (the varied quantity and its value)
    summary.csv       per (variant, engine): N_c from f with a 95 % bootstrap interval; the most negative
                      seed-mean f (f_min +- f_min_err, at n_at_f_min); ``reverses`` = f_min is below zero by
                      more than 2 error bars; f at the smallest and largest N; and the mean change of f
                      against the baseline over the same (N, seed) points with its standard error

``swirl plot ablation DIR`` writes ``DIR/figures/fig_ablation_f.png`` (f against N for every variant, one
panel per group, every engine) and ``fig_ablation_nc.png`` (N_c per variant with 95 % bootstrap intervals).
Error bars: the error of the seed mean, max(seed spread, runs' block errors) / sqrt(seeds) (the error model
of studies.critical).

Units: angular velocities rad/s (positive counterclockwise), times s.
"""

from __future__ import annotations

import argparse
import math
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
from .figures import LINESTYLES, engine_order, engine_style, figures_dir, interval_bar, read_runs, use_agg
from .grid import add_grid_options, grid_settings, run_grid, select_cells
from .study_options import PRESET_RULE, chosen_preset
from .sweep import Cell


def gamma_for_restitution(e: float, kind: str = "disk", scene: Scene | None = None) -> float:
    """gamma_N [1/s] that gives the linear spring-dashpot restitution ``e`` for a ``kind`` contact.

    From e = exp(-gamma t_c / 2), t_c = pi / sqrt(w0^2 - gamma^2/4): gamma = 2 b w0 / sqrt(1 + b^2) with
    b = -ln(e) / pi and w0^2 = Y / m_eff.
    """
    if not 0.0 < e <= 1.0:
        raise ValueError(f"restitution must be in (0, 1], got {e!r}")
    scene = scene or Scene()
    w0 = math.sqrt(scene.stiffness / scene.m_eff(kind))
    b = -math.log(e) / math.pi
    return 2.0 * b * w0 / math.sqrt(1.0 + b * b)


def paired_change(df: pd.DataFrame, ref: pd.DataFrame, column: str = "f") -> tuple[float, float, int]:
    """Mean of ``column`` minus its value in ``ref`` at the same (N, seed), its standard error, the count."""
    a = df.set_index(["n", "seed"])[column]
    b = ref.set_index(["n", "seed"])[column]
    common = a.index.intersection(b.index)
    if len(common) == 0:
        return math.nan, math.nan, 0
    d = (a.loc[common] - b.loc[common]).to_numpy(float)
    d = d[np.isfinite(d)]
    if d.size == 0:
        return math.nan, math.nan, 0
    err = d.std(ddof=1) / math.sqrt(d.size) if d.size > 1 else math.nan
    return float(d.mean()), float(err), int(d.size)


MU_SCAN = (0.0, 0.1, 0.25, 0.5, 1.0)
RESTITUTION_SCAN = (0.1, 0.4, 0.664, 0.95)

PRESETS: dict[str, dict[str, Any]] = {
    # The committed run (reduced for a shared 2-core machine; see studies/results/ablation/README.md).
    "reduced": {"n": [20, 26, 30, 32, 34, 37, 40], "seeds": 1, "seeds_pymunk": 3, "periods": 8.0,
                "settle": 4.0},
    # What a full ablation would be.
    "full": {"n": sorted(list(range(16, 43, 2)) + [31, 33]), "seeds": 4, "seeds_pymunk": 8,
             "periods": 40.0, "settle": 10.0},
}


def ablation_cells() -> list[Cell]:
    paper = Scene()

    def variant(name: str, param: str, value: float, scene: dict | None = None, **kw: Any) -> Cell:
        return Cell({"variant": name, "param": param, "value": value}, scene or {}, **kw)

    cells = [
        variant("baseline", "paper", 0.0),
        variant("no_wall_friction", "mu_wall", 0.0, {"mu_wall": 0.0}),
        variant("no_disk_friction", "mu_disk", 0.0, {"mu_disk": 0.0}),
    ]
    for mu in MU_SCAN:
        if mu == paper.mu_disk == paper.mu_wall:
            continue  # the baseline
        cells.append(variant("no_friction" if mu == 0.0 else f"mu={mu:g}", "mu", mu, {"mu_disk": mu, "mu_wall": mu}))
    for e in RESTITUTION_SCAN:
        if abs(e - paper.restitution_disk) < 0.005:
            continue
        cells.append(variant(f"e={e:g}", "restitution", e, {"gamma_n": round(gamma_for_restitution(e), 3)}))
    cells.append(variant("sphere_inertia", "inertia_factor", 0.4, {"inertia_factor": 0.4}))
    # A setting of the soft-disk engine's config, so only the default study engines that have it run it.
    clipped = engines.with_setting("clip_attraction", among=list(engines.DEFAULT_STUDY_ENGINES))
    cells.append(variant("clipped_force", "clip_attraction", 1.0,
                         config={name: {"clip_attraction": True} for name in clipped}, engines=tuple(clipped)))
    return cells


ABLATION_TAGS = ["variant", "param", "value"]


def ablation_summary(out: Path, n_boot: int = 1000, write: bool = True) -> pd.DataFrame:
    """``summary.csv`` (see the module docstring), written (``write``; under the folder's lock, recorded in
    provenance.json: ``studies.derived``) and returned."""
    df = read_runs(out, columns=tuple(ABLATION_TAGS), study="ablation")
    cells = {c.tags["variant"]: c for c in ablation_cells()}
    rows = []
    for (variant, engine), g in df.groupby(["variant", "engine"], sort=False):
        ref = df[(df["variant"] == "baseline") & (df["engine"] == engine)]
        d, d_err, d_count = paired_change(g, ref)
        scene = Scene(**(cells[variant].scene if variant in cells else {}))
        curve = curve_row(g, "f", n_boot)
        rows.append({
            "variant": variant, "engine": engine, "param": g["param"].iloc[0], "value": g["value"].iloc[0],
            "e_disk": scene.restitution_disk, "e_wall": scene.restitution_wall,
            **{k: curve[k] for k in (*NC_COLUMNS, "f_min", "f_min_err", "n_at_f_min")},
            "reverses": bool(curve["f_min"] + 2 * curve["f_min_err"] < 0),
            **{k: curve[k] for k in ("n_min", "f_at_n_min", "n_max", "f_at_n_max")},
            "df_vs_baseline": d, "df_err": d_err, "paired_points": d_count, "runs": len(g),
        })  # fmt: skip
    table = pd.DataFrame(rows)
    order = {name: k for k, name in enumerate(cells)}
    if not table.empty:
        table = table.sort_values(["variant", "engine"], key=lambda col: col.map(order) if col.name == "variant"
                                  else col, kind="stable").reset_index(drop=True)
    if write:
        write_derived(out, {"summary.csv": table.to_csv(index=False)}, {"n_boot": n_boot})
    return table


def format_summary(t: pd.DataFrame) -> str:
    def fmin(r: pd.Series) -> str:
        return f"{r['f_min']:+.2f} +- {r['f_min_err']:.2f} ({int(r['n_at_f_min'])})"

    def dd(r: pd.Series) -> str:
        return "" if not np.isfinite(r["df_vs_baseline"]) else f"{r['df_vs_baseline']:+.2f} +- {r['df_err']:.2f}"

    return nc_text(t, [tag("variant", 18), tag("engine", 10)],
                   [tag("f_at_n_min", -8, "+.2f", "f(N_min)"), ("min f (at N)", 19, fmin), ("df vs baseline", 0, dd)])


def cmd_ablation(args: argparse.Namespace) -> int:
    out = Path(args.out)
    made: dict[str, pd.DataFrame] = {}

    def derive() -> None:
        made["table"] = ablation_summary(out, n_boot=args.n_boot)

    if not args.summary_only:
        preset = chosen_preset(args, PRESETS)
        cells = ablation_cells()
        settings = grid_settings(args, preset, "ablation", cells)
        run_grid(args, settings, select_cells(cells, args.only, "variant"), ABLATION_TAGS, ["variant"], "ablation",
                 derive)
        if args.estimate:  # the plan and estimate printed, nothing run: no summary
            return 0
    else:
        derive()
    table = made["table"]
    print(format_summary(table), flush=True)
    print(f"tables in {out}; draw the figures with: swirl plot ablation {out}", file=sys.stderr)
    return 0


# ---- figures -----------------------------------------------------------------------------------------

ABLATION_GROUPS = {
    "friction switched off": ["baseline", "no_wall_friction", "no_disk_friction", "no_friction"],
    "both friction coefficients varied together": ["no_friction", "mu=0.1", "mu=0.25", "baseline", "mu=1"],
    "disk–disk restitution varied": ["e=0.1", "e=0.4", "baseline", "e=0.95"],
    "disk inertia; normal force without attraction": ["baseline", "sphere_inertia", "clipped_force"],
}
#: What each variant changes, in the figures' legends (the variant names are the table's keys).
LABELS = {
    "baseline": "paper: μ = 0.5, e = 0.66, I = mr²/2",
    "no_wall_friction": "no wall friction (μ_wall = 0)",
    "no_disk_friction": "no disk–disk friction (μ_disk = 0)",
    "no_friction": "no friction (μ_disk = μ_wall = 0)",
    "mu=0.1": "μ_disk = μ_wall = 0.1",
    "mu=0.25": "μ_disk = μ_wall = 0.25",
    "mu=1": "μ_disk = μ_wall = 1",
    "e=0.1": "disk–disk restitution e = 0.1",
    "e=0.4": "disk–disk restitution e = 0.4",
    "e=0.95": "disk–disk restitution e = 0.95",
    "sphere_inertia": "sphere inertia I = 2mr²/5",
    "clipped_force": "normal force ≥ 0 (no attraction)",
}
#: One colour per variant in every panel and figure (the paper's set-up black).
COLORS = {
    "baseline": "k", "no_wall_friction": "#1f77b4", "no_disk_friction": "#ff7f0e", "no_friction": "#7f7f7f",
    "mu=0.1": "#9467bd", "mu=0.25": "#2ca02c", "mu=1": "#d62728", "e=0.1": "#17becf", "e=0.4": "#bcbd22",
    "e=0.95": "#e377c2", "sphere_inertia": "#8c564b", "clipped_force": "#6b6ecf",
}  # fmt: skip
#: Shift in N of the k-th engine's points, so the engines' error bars do not hide each other.
SHIFT = 0.25


def _engine_label(df: pd.DataFrame, engine: str, folder: Path) -> str:
    """The engine's label with the settings of its baseline rows that are not its defaults (as run, on the
    Scene the folder records for them; a variant's own change is its legend entry): e.g. pymunk's dt = 0.001 s
    in the committed study."""
    from .labels import row_scenes, run_label

    rows = df[(df["engine"] == engine) & (df["variant"] == "baseline")] if "variant" in df else df[:0]
    return run_label(engine, rows["config"] if "config" in rows else (), scenes=row_scenes(folder, rows))


def _plot_f(plt: Any, df: pd.DataFrame, order: list[str], path: Path, folder: Path) -> None:
    fig, axes = plt.subplots(2, 2, figsize=(15.5, 8.4), sharex=True, sharey=True)
    cmap = plt.get_cmap("tab10")
    omega = Scene().omega
    for ax, (title, variants) in zip(axes.flat, ABLATION_GROUPS.items(), strict=True):
        for j, variant in enumerate(variants):
            color = COLORS.get(variant, cmap(j % 10))
            for k, engine in enumerate(order):
                g = df[(df["variant"] == variant) & (df["engine"] == engine)]
                if g.empty:
                    continue
                m = seed_means(g, "f")
                ax.errorbar(m["n"] + SHIFT * k, m["mean"], yerr=m["err"], color=color,
                            ls=LINESTYLES[k % len(LINESTYLES)], marker=engine_style(engine)["marker"], ms=4,
                            mfc=None if k == 0 else "none", lw=1.1, capsize=2,
                            label=f"{LABELS.get(variant, variant)}" if k == 0 else None)
        ax.axhline(0, color="0.3", lw=0.8)
        ax.axhline(omega, color="0.6", ls="-.", lw=0.8)
        ax.text(df["n"].min(), omega, "locked to the drive: f = 2π × 2.5 Hz", fontsize=7, color="0.4",
                va="bottom")
        ax.axvline(PAPER_NC, color="0.5", ls=":", lw=1)
        ax.set_title(title, fontsize=10)
        # Beside the panel, never over its points.
        ax.legend(fontsize=7.5, loc="upper left", bbox_to_anchor=(1.01, 1.0), title="what is changed",
                  title_fontsize=7.5)
    for ax in axes[1]:
        ax.set_xlabel("number of disks N")
    for ax in axes[:, 0]:
        ax.set_ylabel("cluster angular velocity f [rad/s]")
    style_names = {"-": "solid", "--": "dashed", ":": "dotted", "-.": "dash-dotted"}
    keys = [f"{style_names[LINESTYLES[k % len(LINESTYLES)]]} lines, " + (
        "filled markers" if k == 0 else f"open markers shifted by +{SHIFT * k:g} in N") + ": "
        + _engine_label(df, e, folder) for k, e in enumerate(order)]
    fig.suptitle("What the reversal needs: f against N with one physical ingredient changed at a time (error bars: "
                 "max(seed spread, block error) / √seeds; vertical dotted line: the paper's N_c = 32)\n"
                 + "; ".join(keys), fontsize=10)
    fig.tight_layout()
    save_figure(fig, path, dpi=130, bbox_inches="tight")  # the legends sit outside the panels: keep them whole
    plt.close(fig)


def _plot_nc(plt: Any, df: pd.DataFrame, summary: pd.DataFrame, order: list[str], path: Path,
             folder: Path) -> None:
    variants = list(dict.fromkeys(summary["variant"]))
    fig, ax = plt.subplots(figsize=(7, 0.35 * len(variants) + 2.1))
    lo_x, hi_x = float(df["n"].min()), float(df["n"].max())
    for k, engine in enumerate(order):
        st = engine_style(engine)
        dy = 0.3 * (k - (len(order) - 1) / 2) / max(len(order) - 1, 1)  # dem -0.15, pymunk +0.15
        t = summary[summary["engine"] == engine].set_index("variant")
        for j, v in enumerate(variants):
            if v not in t.index:  # a variant this engine has no such setting for (e.g. attraction in impulses)
                ax.text(hi_x, j + dy, "not run for this engine ", fontsize=7, va="center", ha="right",
                        color=st["color"])
                continue
            r = t.loc[v]
            y = j + dy
            if np.isfinite(r["N_c"]):
                lo = r["ci_low"] if np.isfinite(r["ci_low"]) else r["N_c"]
                hi = r["ci_high"] if np.isfinite(r["ci_high"]) else r["N_c"]
                interval_bar(ax, r["N_c"], y, lo, hi, color=st["color"], marker=st["marker"], ms=5, capsize=2,
                             lw=1.2)
            else:
                x = hi_x if r["f_at_n_max"] > 0 else lo_x
                ax.plot([x], [y], marker=">" if x == hi_x else "<", color=st["color"], ms=6, mfc="none")
                ax.text(x, y, " no sign change ", fontsize=7, va="center", ha="right" if x == hi_x else "left",
                        color=st["color"])
        ax.plot([], [], marker=st["marker"], color=st["color"], ls="", label=_engine_label(df, engine, folder))
    ax.axvline(PAPER_NC, color="0.5", ls=":", lw=1, label="paper N_c = 32")
    ax.set_yticks(range(len(variants)))
    ax.set_yticklabels([LABELS.get(v, v) for v in variants], fontsize=8)
    ax.set_ylim(len(variants) - 0.45, -0.7)  # top to bottom in the table's order, the last row clear of the frame
    ax.set_xlim(lo_x - 0.5, hi_x + 0.5)
    ax.set_xlabel("N_c (first + to − sign change of f; 95 % bootstrap interval)")
    ax.set_title("Where the cluster reverses, with one ingredient changed at a time", fontsize=9)
    # Below the axis label, not over the rows: inside it hid the paper row's points.
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, -0.09), framealpha=0.9)
    fig.tight_layout()
    save_figure(fig, path, dpi=130)
    plt.close(fig)


def plot_ablation(folder: Path, out: Path | None = None) -> list[Path]:
    """The two ablation figures (see the module docstring) from ``folder``; returns the files written."""
    plt = use_agg()
    df = read_runs(folder, columns=tuple(ABLATION_TAGS), study="ablation")
    out = figures_dir(folder, out)
    order = engine_order(df["engine"])
    paths = [out / "fig_ablation_f.png", out / "fig_ablation_nc.png"]
    _plot_f(plt, df, order, paths[0], folder)
    _plot_nc(plt, df, stored_or(folder, "summary.csv", lambda: ablation_summary(folder, write=False)), order,
             paths[1], folder)
    return paths


def register(sub: argparse._SubParsersAction, groups: dict[str, argparse._SubParsersAction]) -> None:
    from .options import add_command, add_plot_command

    p = add_command(groups["study"], "ablation", __doc__, "switch contact-model ingredients off one at a time: "
                    "does N_c move, does the reversal vanish?", cmd_ablation, "\nPresets: --reduced (default; the "
                    "committed run) and --full. " + PRESET_RULE)
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--reduced", action="store_true", help="reduced preset (default): 7 N, 1 seed, 8 periods")
    mode.add_argument("--full", action="store_true", help="full preset: 16 N, 4 seeds, 40 periods")
    add_grid_options(p, "studies/results/ablation")
    add_plot_command(groups["plot"], "ablation", __doc__, "ablation figures from a `swirl study ablation` folder",
                     plot_ablation, "a `swirl study ablation` output folder")


__all__ = ["ablation_cells", "ablation_summary", "gamma_for_restitution", "paired_change",
           "plot_ablation"]

"""``swirl study phase``: f over (N, amplitude), (N, frequency) and (N, mu) and the N_c line, per engine.

Each *axis* varies one drive or material parameter away from the paper's set-up, everything else at the
paper's values: ``amplitude`` (Scene.amplitude, cm), ``frequency`` (Scene.frequency, 1/s; runs last the
same number of drive periods) and ``mu`` (both friction coefficients together, mu_disk = mu_wall). The
paper's point is amplitude 1.27 cm, frequency 2.5 /s, mu 0.5.

Output folder (``--out``; the committed run is ``studies/results/phase``):

    settings.json, provenance.json   as for every study (a rerun with the same settings resumes)
    runs.csv          one row per (axis, value, engine, N, seed): the reversal study's columns + axis, value
    nc_line.csv       per (axis, value, engine): N_c from f with a 95 % bootstrap interval, the number of sign
                      changes, the fraction of bootstrap replicas without a crossing, f at the smallest and largest N,
                      the most negative seed-mean f (f_min +- f_min_err at n_at_f_min), the peak acceleration

``swirl plot phase DIR`` writes ``DIR/figures/fig_phase.png``: f (colour, rad/s) over (N, parameter), one
column per axis and one row per engine, with the N_c line (points with 95 % intervals; open circles: a
crossing with no reversed branch, inside the jammed pack near close packing, see
``studies.critical.reversed_branch``) and the paper's point (N_c = 32 at the paper's parameters) marked.

Units: angular velocities rad/s (positive counterclockwise), amplitude cm, frequency 1/s.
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

from .critical import NC_COLUMNS, PAPER_NC, curve_row, nc_text, reversed_branch, tag
from .derived import stored_or, write_derived
from .figures import engine_order, figures_dir, read_runs, use_agg
from .grid import add_grid_options, grid_settings, run_grid, select_cells
from .labels import row_scenes, run_label
from .study_options import PRESET_RULE, chosen_preset
from .sweep import Cell

AXES: dict[str, dict[str, Any]] = {
    "amplitude": {"values": (0.8, 1.27, 1.8, 2.3), "paper": 1.27, "unit": "cm", "fields": ("amplitude",)},
    "frequency": {"values": (1.75, 2.5, 3.25, 4.0), "paper": 2.5, "unit": "1/s", "fields": ("frequency",)},
    "mu": {"values": (0.1, 0.25, 0.5, 1.0), "paper": 0.5, "unit": "", "fields": ("mu_disk", "mu_wall")},
}

#: Axis labels of the phase diagrams (descriptive, with units).
AXIS_LABELS = {"amplitude": "drive amplitude A [cm]", "frequency": "drive frequency [Hz]",
               "mu": "friction μ_disk = μ_wall"}
#: |f| [rad/s] below which fig_phase's colour scale is linear (logarithmic above).
LINTHRESH = 0.25

PRESETS: dict[str, dict[str, Any]] = {
    # The committed run (reduced for a shared 2-core machine; see studies/results/phase/README.md).
    "reduced": {"n": [16, 22, 26, 30, 32, 34, 38, 42], "seeds": 1, "seeds_pymunk": 2, "periods": 8.0,
                "settle": 4.0},
    "full": {"n": list(range(10, 43, 2)), "seeds": 3, "seeds_pymunk": 6, "periods": 30.0, "settle": 10.0},
}

PHASE_TAGS = ["axis", "value", "cell"]


def phase_cells(axes: dict[str, dict[str, Any]] | None = None) -> list[Cell]:
    """One cell per off-paper axis value, and one "paper" cell shared by all axes (run once)."""
    cells = [Cell({"axis": "paper", "value": 0.0, "cell": "paper"})]
    for axis, spec in (axes or AXES).items():
        for v in spec["values"]:
            if v == spec["paper"]:
                continue
            cells.append(Cell({"axis": axis, "value": float(v), "cell": f"{axis}={v:g}"},
                              {f: float(v) for f in spec["fields"]}))
    return cells


def load_runs(out: Path) -> pd.DataFrame:
    """``runs.csv`` with the shared paper-point rows copied into every axis at its paper value."""
    df = read_runs(out, columns=tuple(PHASE_TAGS), study="phase")
    paper = df[df["axis"] == "paper"]
    parts = [df[df["axis"] != "paper"]]
    for axis, spec in AXES.items():
        parts.append(paper.assign(axis=axis, value=float(spec["paper"]), cell="paper"))
    return pd.concat(parts, ignore_index=True)


def nc_line(out: Path, n_boot: int = 1000, write: bool = True) -> pd.DataFrame:
    """``nc_line.csv`` (see the module docstring), written (``write``; under the folder's lock, recorded in
    provenance.json: ``studies.derived``) and returned."""
    df = load_runs(out)
    rows = []
    for (axis, value, engine), g in df.groupby(["axis", "value", "engine"], sort=True):
        spec = AXES.get(axis, {"fields": ()})
        scene = Scene(**{f: float(value) for f in spec["fields"]})
        curve = curve_row(g, "f", n_boot)
        rows.append({
            "axis": axis, "value": value, "engine": engine,
            **{k: curve[k] for k in (*NC_COLUMNS, "f_at_n_min", "f_at_n_max", "f_min", "f_min_err", "n_at_f_min")},
            "peak_acceleration": scene.peak_acceleration, "runs": len(g),
        })  # fmt: skip
    t = pd.DataFrame(rows)
    if write:
        write_derived(out, {"nc_line.csv": t.to_csv(index=False)}, {"n_boot": n_boot})
    return t


def format_nc_line(t: pd.DataFrame) -> str:
    return nc_text(t, [tag("axis", 10), tag("value", -6, "g"), tag("engine", 10)],
                   [tag("f_at_n_min", -8, "+.2f", "f(N_min)"), tag("f_at_n_max", -9, "+.2f", "f(N_max)")])


def cmd_phase(args: argparse.Namespace) -> int:
    out = Path(args.out)
    made: dict[str, pd.DataFrame] = {}

    def derive() -> None:
        made["t"] = nc_line(out, n_boot=args.n_boot)

    if not args.summary_only:
        preset = chosen_preset(args, PRESETS)
        cells = phase_cells()
        settings = grid_settings(args, preset, "phase", cells)
        chosen = select_cells(cells, args.only, "cell")
        if args.axes:
            chosen = [c for c in chosen if c.tags["axis"] in args.axes + ["paper"]]
        run_grid(args, settings, chosen, PHASE_TAGS, ["axis", "value"], "phase", derive)
        if args.estimate:  # the plan and estimate printed, nothing run: no summary
            return 0
    else:
        derive()
    t = made["t"]
    print(format_nc_line(t), flush=True)
    print(f"tables in {out}; draw the figures with: swirl plot phase {out}", file=sys.stderr)
    return 0


# ---- figure ------------------------------------------------------------------------------------------


def _edges(values: np.ndarray) -> np.ndarray:
    v = np.asarray(sorted(values), float)
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    mid = (v[1:] + v[:-1]) / 2
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def plot_phase(folder: Path, out: Path | None = None) -> list[Path]:
    """``fig_phase.png`` (see the module docstring) from ``folder``; returns the files written."""
    plt = use_agg()
    from matplotlib.colors import SymLogNorm

    df = load_runs(folder)
    out = figures_dir(folder, out)
    line = stored_or(folder, "nc_line.csv", lambda: nc_line(folder, write=False))
    engines = engine_order(df["engine"])
    axes_names = [a for a in AXES if a in set(df["axis"])]
    means = df.groupby(["axis", "value", "engine", "n"])["f"].mean().reset_index()
    # One colour for one f on both sides of 0 (a symmetric scale), logarithmic in |f| beyond LINTHRESH: the
    # reversed branch (|f| ~ 1 rad/s) stays visible next to the locked pack (15.7 rad/s) without two slopes.
    vmax = max(float(np.nanmax(np.abs(means["f"]))), 1e-3)
    norm = SymLogNorm(linthresh=LINTHRESH, linscale=0.6, vmin=-vmax, vmax=vmax, base=10)
    fig, axs = plt.subplots(len(engines), len(axes_names), figsize=(4.2 * len(axes_names), 3.4 * len(engines)),
                            squeeze=False, sharex=True)
    mesh = None
    for i, engine in enumerate(engines):
        for j, axis in enumerate(axes_names):
            ax = axs[i, j]
            m = means[(means["axis"] == axis) & (means["engine"] == engine)]
            ns = np.array(sorted(m["n"].unique()), float)
            vs = np.array(sorted(m["value"].unique()), float)
            grid = np.full((vs.size, ns.size), np.nan)
            for _, r in m.iterrows():
                grid[np.searchsorted(vs, r["value"]), np.searchsorted(ns, r["n"])] = r["f"]
            mesh = ax.pcolormesh(_edges(ns), _edges(vs), np.ma.masked_invalid(grid), cmap="RdBu_r",
                                 norm=norm, shading="flat")
            ln = line[(line["axis"] == axis) & (line["engine"] == engine)].sort_values("value")
            n_max = float(df[(df["axis"] == axis) & (df["engine"] == engine)]["n"].max())
            real = np.array([reversed_branch(r["f_min"], r["f_min_err"], r["n_at_f_min"], r["f_at_n_max"], n_max)
                             for _, r in ln.iterrows()], bool)
            ok = np.isfinite(ln["N_c"]).to_numpy()
            lo = np.where(np.isfinite(ln["ci_low"]), ln["N_c"] - ln["ci_low"], 0)
            hi = np.where(np.isfinite(ln["ci_high"]), ln["ci_high"] - ln["N_c"], 0)
            for sel, face, label in ((ok & real, "k", "N_c (95 % CI)"),
                                     (ok & ~real, "white", "crossing in the jammed pack (f ≈ 0):\nno reversed branch")):
                if sel.any():
                    ax.errorbar(ln["N_c"][sel], ln["value"][sel], xerr=[lo[sel], hi[sel]], color="k", mfc=face,
                                marker="o", ms=5, capsize=2, lw=1.2, ls="-" if face == "k" else "none", label=label)
            for _, r in ln[~ok].iterrows():
                ax.text(ns[-1] + 0.3, r["value"], "no N_c", fontsize=7, va="center", ha="right")
            paper = AXES[axis]["paper"]
            ax.plot([PAPER_NC], [paper], marker="*", color="gold", mec="k", ms=13, ls="", label="paper (N_c=32)")
            ax.set_ylabel(AXIS_LABELS.get(axis, axis))
            what = AXIS_LABELS.get(axis, axis).split(" [")[0]
            rows = df[df["engine"] == engine]  # the label names the settings as run (studies.labels)
            label = run_label(engine, rows["config"] if "config" in rows else (), scenes=row_scenes(folder, rows))
            ax.set_title(f"{label}:\nf over N and {what}", fontsize=9.5)
            if i == len(engines) - 1:
                ax.set_xlabel("number of disks N")
    handles, labels = {}, {}
    for ax in axs.flat:  # one legend for the figure, outside the panels, with every kind of mark drawn
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(lab, h)
    labels = list(handles)
    fig.tight_layout(rect=(0, 0.07, 0.9, 1))
    fig.legend([handles[k] for k in labels], labels, loc="lower center", ncol=len(labels), fontsize=8,
               frameon=False)
    cax = fig.add_axes((0.915, 0.17, 0.015, 0.68))
    # Ticks at the same |f| on both sides, so the bar reads as symmetric.
    mags = [m for m in (LINTHRESH, 1.0, 3.0, 10.0) if m <= vmax]
    ticks = sorted({0.0, *mags, *(-m for m in mags)})
    cb = fig.colorbar(mesh, cax=cax, ticks=ticks)
    cb.ax.set_yticklabels([f"{t:+g}" if t else "0" for t in ticks])
    cb.set_label(f"seed-mean f [rad/s]: red with the swirl, blue reversed;\nsame colour = same |f| on both sides "
                 f"(linear within ±{LINTHRESH:g}, logarithmic beyond)", fontsize=8)
    path = out / "fig_phase.png"
    save_figure(fig, path, dpi=130)
    plt.close(fig)
    return [path]


def register(sub: argparse._SubParsersAction, groups: dict[str, argparse._SubParsersAction]) -> None:
    from .options import add_command, add_plot_command

    p = add_command(groups["study"], "phase", __doc__, "f over (N, amplitude), (N, frequency), (N, mu) and the "
                    "N_c line, per engine", cmd_phase, "\nPresets: --reduced (default; the committed run) and "
                    "--full. " + PRESET_RULE + " --axes and --only choose what runs now.")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--reduced", action="store_true", help="reduced preset (default): 8 N, 1 seed, 8 periods")
    mode.add_argument("--full", action="store_true", help="full preset: N = 10..42 step 2, 3 seeds, 30 periods")
    p.add_argument("--axes", nargs="+", choices=sorted(AXES), default=None, help="axes to run now (default all)")
    add_grid_options(p, "studies/results/phase")
    add_plot_command(groups["plot"], "phase", __doc__, "phase diagrams from a `swirl study phase` folder",
                     plot_phase, "a `swirl study phase` output folder")

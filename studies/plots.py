"""``swirl plot reversal DIR``: the paper's figures, drawn only from a study's saved tables and trajectories.

1. ``fig_reversal.{png,pdf}``: f (and Omega_L) against N for each engine with error bars, zero line, the
   paper's N_c = 32 and its L = 26 / H = 37 marked (top); the reptation branch N >= 25 on its own scale with
   each engine's N_c (middle); D against N (bottom). The paper's Fig. 3.
2. ``fig_snapshots_N26.{png,pdf}``, ``..._N37``: six frames T/5 apart in the comoving (dish) frame, one row
   per engine (named at its left), a few disks highlighted, an arrow along the momentary inertial force.
   The paper's Figs. 1-2.
3. ``anim_<engine>_N<n>.gif``: the same runs animated (the paper's WWW animations).

Error bars: the error of the seed mean, max(seed spread, runs' block errors) / sqrt(seeds) (the error model
of studies.critical).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from reference_dem import Trajectory
from reference_dem.atomic import atomic_path, inside, safe_part

from .critical import PAPER_NC, seed_means
from .figures import (
    ENGINE_STYLE,
    engine_order,
    engine_style,
    figures_dir,
    folder_scene,
    interval_bar,
    read_runs,
    scene_note,
    use_agg,
)
from .labels import row_scenes, run_label
from .plot_labels import (
    HIGH_N,
    LOW_N,
    mark_paper,
    marks_label,
    measured_f,
    ns_text,
    paper_marks,
    regime,
    row_label,
    run_row,
    snapshot_gap,
    turning,
    with_gaps,
)

__all__ = ["ENGINE_STYLE", "HIGH_N", "LOW_N", "PAPER_NC", "animate", "measured_f", "plot_reversal", "plot_snapshots",
           "seed_means", "snapshot_gap", "turning"]


#: PDF metadata without a creation date, so redrawing unchanged figures from the same tables gives the same
#: bytes (no churn in the committed results).
_STABLE = {".pdf": {"CreationDate": None}}

#: The reptation branch gets its own panel from this N on (its |f| is ~5 % of the rotation's f; from N = 28 on
#: the positive side is at most ~2 rad/s, so the negative branch fills a third of the panel).
REPTATION_FROM = 28


def _nc_table(folder: Path, engine: str):  # noqa: ANN202
    """``folder/nc_<engine>.csv`` indexed by observable, or None when the study wrote none."""
    import pandas as pd

    path = Path(folder) / f"nc_{engine}.csv"
    return pd.read_csv(path).set_index("observable") if path.exists() else None


def plot_reversal(folder: Path, out: Path | None = None) -> list[Path]:
    """Fig. 3 of the paper from ``folder/runs.csv``; returns the files written.

    Three panels: (a) f and Omega_L [rad/s] over every N run, (b) the same for N >= 28 on its own f scale,
    with each engine's N_c and 95 % interval (from ``nc_<engine>.csv`` when present) in a strip above it, (c) D
    [cm^2/s]. One colour and marker per engine (``studies.figures``), any number of engines.
    """
    plt = use_agg()
    from matplotlib.lines import Line2D

    df = read_runs(folder, study="reversal")
    out = figures_dir(folder, out)
    order = engine_order(df["engine"])
    # (b) has a strip of its own above it for the N_c bars (one row per engine, N on the shared axis), so that
    # no N_c marker sits at a height that reads as a value of f.
    fig = plt.figure(figsize=(8.6, 10.8))
    outer = fig.add_gridspec(3, 1, height_ratios=[3, 3.0, 2.2])
    # The strip grows with the engines so that each row's marker and bar have room.
    middle = outer[1].subgridspec(2, 1, height_ratios=[0.12 * len(order) + 0.1, 2.4], hspace=0.06)
    ax_f, ax_d = fig.add_subplot(outer[0]), fig.add_subplot(outer[2])
    ax_n = fig.add_subplot(middle[0])
    ax_z = fig.add_subplot(middle[1], sharex=ax_n)
    n_lo, n_hi = (float(df["n"].min()), float(df["n"].max())) if len(df) else (1.0, 42.0)
    # A study that stops short of the reptation branch gets the whole range in (b), on its own scale.
    zoom_lo = max(REPTATION_FROM, n_lo) if n_hi >= REPTATION_FROM + 2 else n_lo
    for ax in (ax_f, ax_d):
        ax.set_xlim(n_lo - 0.8, n_hi + 0.8)
    ax_z.set_xlim(zoom_lo - 0.5, n_hi + 0.8)
    grid = sorted(set(df["n"].astype(int)))
    for engine in order:
        g = df[df["engine"] == engine]
        # The registry's label and (on a line of its own, so the legend stays narrow) every setting of these
        # rows that is not the engine's default.
        st = {**engine_style(engine), "label": run_label(engine, g.get("config", ()), sep="\n",
                                                         scenes=row_scenes(folder, g))}
        # An engine that ran only some of the study's N says so in every label, and its curve breaks at the N
        # it did not run (a line across them would read as measured).
        ran = set(g["n"].astype(int))
        partial = f" (partial: only N = {ns_text(ran)})" if ran < set(grid) else ""
        st["label"] += partial
        missing = [n for n in grid if min(ran) <= n <= max(ran) and n not in ran] if ran else []
        f, om, d = (with_gaps(seed_means(g, q), missing) for q in ("f", "omega_l", "D"))
        for ax, sel in ((ax_f, f["n"] >= n_lo), (ax_z, f["n"] >= zoom_lo)):
            ax.errorbar(f["n"][sel], f["mean"][sel], yerr=f["err"][sel], color=st["color"], marker=st["marker"],
                        ms=4, lw=1.2, capsize=2, label=f"{st['label']}: f")
        for ax, sel in ((ax_f, om["n"] >= n_lo), (ax_z, om["n"] >= zoom_lo)):
            ax.plot(om["n"][sel], om["mean"][sel], color=st["color"], ls="--", lw=0.9, alpha=0.75,
                    label=rf"{st['label']}: $\Omega_L$")
        ax_d.errorbar(d["n"], d["mean"], yerr=d["err"], color=st["color"], marker=st["marker"], ms=4, lw=1.2,
                      capsize=2, label=st["label"])
        nc = _nc_table(folder, engine)
        if nc is not None and "f" in nc.index and np.isfinite(nc.loc["f", "N_c"]):
            # In the N_c strip above (b), one row per engine (the row's height means nothing).
            r, y = nc.loc["f"], -order.index(engine)
            c, lo, hi, note = r["N_c"], r["ci_low"], r["ci_high"], ""
            if int(r.get("sign_changes", 1)) > 1 and np.isfinite(r.get("N_c_last", np.nan)):
                # Several crossings: N_c is the first (the reversal coming from rotation); name the last,
                # which lies where f returns to ~0 in the jammed pack (critical.py).
                note = f"; last crossing {r['N_c_last']:.1f}"
            # A hollow marker under the bar: pymunk's 0.2-wide interval was hidden under its filled square.
            interval_bar(ax_n, c, y, lo, hi, color=st["color"], marker=st["marker"], ms=6, mfc="none", mew=1.1,
                         capsize=3, lw=1.6, label=f"{st['label']}: $N_c$ = {c:.1f} [{lo:.1f}, {hi:.1f}]{note}")
    for ax in (ax_f, ax_z):
        ax.axhline(0.0, color="0.3", lw=0.8)
        ax.set_ylabel(r"cluster angular velocity $f$ [rad/s]")
    paper, marks = paper_marks(folder)
    drawn = mark_paper(ax_f, paper, marks, with_labels=True)
    for ax in (ax_z, ax_d):
        mark_paper(ax, paper, marks, with_labels=False, letters=ax is not ax_z)
    for ax in (ax_f, ax_z, ax_d):
        ax.set_xlabel("number of disks N")
    mark_paper(ax_n, paper, marks, with_labels=False)  # (b)'s L, H letters above its N_c strip
    ax_z.set_ylabel(r"$f$ [rad/s]")
    ax_d.set_ylabel(r"$D$ [cm$^2$/s]  (eq. diffusion, $R_U$ = 3 cm)")
    periods = df["periods"].iloc[0] if len(df) else float("nan")
    seeds = df.groupby(["engine", "n"]).size().max() if len(df) else 0
    ax_f.set_title(rf"(a) rotation to reptation: f and $\Omega_L$ (moment-weighted), {periods:g} measured periods, "
                   f"{seeds} seed(s) per point", fontsize=9, loc="left", pad=14)
    ax_n.set_title(("(b) reptation branch, " if paper else "(b) ") + rf"N $\geq$ {zoom_lo:g}, own f scale; above it "
                   r"each engine's $N_c$" "\n(first + to − crossing of f, coming from rotation) with its 95 % interval",
                   fontsize=9, loc="left", pad=14)
    ax_n.set_ylim(-len(order) + 0.2, 0.8)  # the first and last rows clear of the frame
    ax_n.set_yticks([])
    ax_n.set_ylabel("$N_c$", rotation=0, ha="right", va="center")
    ax_n.tick_params(labelbottom=False)
    ax_d.set_title("(c) D, the paper's diffusion measure", fontsize=9, loc="left", pad=14)
    handles, labels = ax_f.get_legend_handles_labels()
    # f (points) first, then Omega_L (dashed), then the marks
    rank = [0 if ": f" in lab else 1 if "Omega" in lab else 2 for lab in labels]
    pairs = sorted(zip(rank, range(len(labels)), handles, labels, strict=True))
    handles, labels = [h for *_, h, _ in pairs], [lab for *_, lab in pairs]
    if drawn:  # the legend names only marks that are drawn
        handles.append(Line2D([], [], color="0.8", lw=0.9))
        labels.append(marks_label(paper, drawn, folder))
    ax_f.legend(handles, labels, fontsize=7.5, loc="upper left", bbox_to_anchor=(1.01, 1.0), framealpha=0.9,
                title="error bars: error of the seed mean,\nmax(seed spread, block error) / √seeds", title_fontsize=7)
    zh, zl = ax_n.get_legend_handles_labels()
    if zh:
        ax_n.legend(zh, zl, fontsize=7.5, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    else:
        ax_n.set_visible(False)
    # (b)'s own key: which curve is f and which Omega_L (colours as in (a)).
    ax_z.legend([Line2D([], [], color="0.3", marker="o", ms=4, lw=1.2), Line2D([], [], color="0.3", ls="--", lw=0.9)],
                ["f (paper's eq. measure), seed mean ± error", r"$\Omega_L$ (moment-weighted), seed mean"],
                fontsize=7.5, loc="lower left", bbox_to_anchor=(1.01, 0.0), title="colours: engines, as in (a)",
                title_fontsize=7)
    ax_d.legend(fontsize=7.5, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    note = scene_note(folder)
    if note:  # a study run with --scene: the figure says which scene it shows
        fig.suptitle(note, fontsize=9, color="#c0392b")
    fig.tight_layout()
    paths = [out / "fig_reversal.png", out / "fig_reversal.pdf"]
    for p in paths:
        with atomic_path(p) as tmp:
            fig.savefig(tmp, dpi=150, metadata=_STABLE.get(p.suffix))
    plt.close(fig)
    return paths


def _highlight(traj: Trajectory, count: int = 5) -> np.ndarray:
    """Indices of ``count`` disks to paint white: those nearest the wall in the first frame, spread in angle."""
    rel = traj.pos[0] - traj.dish_pos[0]
    rho = np.sqrt((rel * rel).sum(1))
    outer = np.argsort(-rho)[: max(count * 3, count)]
    ang = np.arctan2(rel[outer, 1], rel[outer, 0])
    return outer[np.argsort(ang)][:: max(1, len(outer) // count)][:count]


def _draw_frame(ax, traj: Trajectory, k: int, marked: np.ndarray) -> None:  # noqa: ANN001
    s = traj.scene
    rel = traj.pos[k] - traj.dish_pos[k]
    from matplotlib.patches import Circle

    ax.add_patch(Circle((0, 0), s.dish_radius, fill=False, lw=1.5, color="0.2"))
    for i, (x, y) in enumerate(rel):
        white = i in marked
        ax.add_patch(Circle((x, y), s.disk_radius, facecolor="white" if white else "0.35",
                                edgecolor="0.1", lw=0.6))
    d = traj.dish_pos[k]
    u = d / max(np.hypot(*d), 1e-12)  # inertial force -m a_d = m w^2 x_d points along x_d
    ax.annotate("", xy=(0.8 * s.dish_radius * u[0], 0.8 * s.dish_radius * u[1]), xytext=(0, 0),
                arrowprops={"arrowstyle": "->", "color": "#e67e22", "lw": 2.0})
    lim = s.dish_radius * 1.05
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.axis("off")


def _snapshot_frames(traj: Trajectory, count: int = 6) -> list[int]:
    """Frame indices T/5 apart, starting one period before the end."""
    T = traj.scene.period
    start = traj.t[-1] - T
    return [int(np.argmin(abs(traj.t - (start + j * T / 5)))) for j in range(count)]


def plot_snapshots(folder: Path, n: int, out: Path | None = None) -> list[Path]:
    """The paper's Fig. 1 or 2: six frames of every saved run with ``n`` disks; returns the files written
    (none when no run with ``n`` disks was saved: :func:`snapshot_gap` says why)."""
    plt = use_agg()
    out = figures_dir(folder, out)
    files = sorted((folder / "traj").glob(f"*_N{n}_seed*.npz"))
    trajs = [Trajectory.load(p) for p in files]
    if not trajs:
        return []
    rank = {e: k for k, e in enumerate(engine_order([t.engine for t in trajs]))}
    trajs.sort(key=lambda t: (rank[t.engine], t.seed))
    fig, axes = plt.subplots(len(trajs), 6, figsize=(13.5, 2.2 * len(trajs) + 0.4), squeeze=False)
    for row, traj in enumerate(trajs):
        marked = _highlight(traj)
        for col, k in enumerate(_snapshot_frames(traj)):
            ax = axes[row, col]
            _draw_frame(ax, traj, k, marked)
            if row == 0:
                ax.set_title(f"{'abcdef'[col]})  t = {col}T/5", fontsize=9)
        # axis("off") hides y labels: name the row's engine at its left, and which way its cluster turns at
        # its right (f of the run and the sense, with a large arrow glyph).
        axes[row, 0].text(-0.06, 0.5, row_label(folder, traj), transform=axes[row, 0].transAxes,
                          rotation=90, ha="right", va="center", fontsize=9, multialignment="center")
        value, sense = turning(folder, traj).split(": ") if ": " in turning(folder, traj) else ("", "")
        axes[row, -1].text(1.08, 0.5, f"{value.replace(' (', chr(10) + '(')}\n{sense[:-2]}",
                           transform=axes[row, -1].transAxes, ha="left", va="center", fontsize=8.5)
        axes[row, -1].text(1.08, 0.93, sense[-1:], transform=axes[row, -1].transAxes, ha="left", va="top",
                           fontsize=22, color="#c0392b" if "against" in sense else "#2471a3")
    # The title's regime is the rows' measured sense; the paper's L / H names only in the paper's scene.
    paper = {LOW_N: " (L, the N of the paper's Fig. 1)", HIGH_N: " (H, the N of the paper's Fig. 2)"}
    tag = paper.get(n, "") if not folder_scene(folder) else ""
    note = scene_note(folder)
    fig.suptitle(f"N = {n}{tag}: {regime(folder, trajs)}" + (f"\n{note}" if note else "") + "\n"
                 "dish frame, counterclockwise swirl, frames T/5 apart over the last period; "
                 "white: marked disks (the same ones in every frame); orange arrow: momentary inertial force",
                 fontsize=10)
    fig.tight_layout(rect=(0.02, 0, 0.87, 1))
    paths = [out / f"fig_snapshots_N{n}.png", out / f"fig_snapshots_N{n}.pdf"]
    for p in paths:
        with atomic_path(p) as tmp:
            fig.savefig(tmp, dpi=120, metadata=_STABLE.get(p.suffix))
    plt.close(fig)
    return paths


def animate(folder: Path, out: Path | None = None, fps: int = 20, progress: bool = False) -> list[Path]:
    """One GIF per saved trajectory (25 frames a drive period, 374 x 391 pixels); returns the files written."""
    plt = use_agg()
    from .gif import write_gif

    out = figures_dir(folder, out)
    paths: list[Path] = []
    files = sorted((folder / "traj").glob("*.npz"))
    for file in files:
        traj = Trajectory.load(file)
        marked = _highlight(traj)
        step = max(1, int(round(traj.scene.period / 25 / np.median(np.diff(traj.t)))))  # 25 frames a period
        frames = list(range(0, traj.n_frames, step))
        fig, ax = plt.subplots(figsize=(4.4, 4.6))
        row = run_row(folder, traj)
        label = run_label(traj.engine, row["config"] if row is not None and "config" in row else (), sep="\n",
                          scenes=traj.scene)
        head = f"{label}, N = {traj.n}\n{turning(folder, traj)}"

        path = inside(out, safe_part(f"anim_{traj.engine}_N{traj.n}.gif", f"{file}'s engine"))
        if progress:
            print(f"  GIF {len(paths) + 1}/{len(files)}: {path.name}", file=sys.stderr, flush=True)
        with atomic_path(path) as tmp:  # Ctrl-C mid-GIF leaves no part of a GIF under its name
            write_gif(tmp, fig, ax, traj, frames, marked, head, fps=fps, dpi=85)
        plt.close(fig)
        paths.append(path)
    return paths


def cmd_plot_reversal(args: argparse.Namespace) -> int:
    folder = Path(args.folder)
    if not (folder / "runs.csv").exists():
        raise ValueError(f"{folder} has no runs.csv: run `swirl study reversal --out {folder}` first")
    t0 = [time.perf_counter()]

    def done(paths: list[Path]) -> None:  # progress: each figure as it is written, with the time it took
        for p in paths:
            print(p, flush=True)
        now = time.perf_counter()
        print(f"  ({now - t0[0]:.0f} s)", file=sys.stderr, flush=True)
        t0[0] = now

    def start(what: str) -> None:
        print(what, file=sys.stderr, flush=True)
        t0[0] = time.perf_counter()

    read_runs(folder, study="reversal")  # a table that cannot be drawn is one line, before any progress line
    start("fig_reversal: f, Omega_L and D against N ...")
    done(plot_reversal(folder))
    for n in (LOW_N, HIGH_N):
        why = snapshot_gap(folder, n)
        if why:
            print(why, file=sys.stderr)
            continue
        start(f"fig_snapshots_N{n} ...")
        done(plot_snapshots(folder, n))
    if args.no_gif:
        print("GIFs skipped (--no-gif)", file=sys.stderr)
    elif not any((folder / "traj").glob("*.npz")):
        print(f"no GIFs: {folder / 'traj'} holds no saved run to animate", file=sys.stderr)
    else:
        start("GIFs (the slow part; --no-gif skips them) ...")
        done(animate(folder, progress=True))
    return 0


def register(sub: argparse._SubParsersAction, groups: dict[str, argparse._SubParsersAction]) -> None:
    from .options import add_command

    p = add_command(groups["plot"], "reversal", __doc__, "the paper's Figs. 1-3 and animations from a reversal "
                    "study folder", cmd_plot_reversal)
    p.add_argument("folder", help="a `swirl study reversal` output folder")
    p.add_argument("--no-gif", action="store_true", help="skip the animated GIFs")


def plot_compare(folder: Path, a: str = "dem", b: str = "dem-spring", out: Path | None = None) -> list[Path]:
    """``fig_compare.png``: two engines of one reversal study side by side, N by N. (a) f and Omega_L [rad/s]
    of both with their error bars (the error model of studies.critical), (b) the difference b - a with its
    error, hypot(err_a, err_b), for f and Omega_L, zero line, and each engine's N_c with its interval."""
    plt = use_agg()
    from .critical import compare_curves

    out = figures_dir(folder, out)
    df = read_runs(folder)
    ga, gb = df[df["engine"] == a], df[df["engine"] == b]
    fig, (ax_v, ax_d) = plt.subplots(2, 1, figsize=(8.6, 7.6), sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    for engine, g in ((a, ga), (b, gb)):
        st = {**engine_style(engine), "label": run_label(engine, g.get("config", ()), sep="\n",
                                                         scenes=row_scenes(folder, g))}
        for obs, ls, name in (("f", "-", "f"), ("omega_l", "--", r"$\Omega_L$")):
            m = seed_means(g, obs)
            ax_v.errorbar(m["n"], m["mean"], yerr=m["err"], color=st["color"], marker=st["marker"], ms=4, lw=1.1,
                          ls=ls, capsize=2, mfc="white" if obs == "omega_l" else st["color"],
                          label=f"{st['label']}: {name}")
        nc = _nc_table(folder, engine)
        if nc is not None and np.isfinite(nc.loc["f", "N_c"]):
            r = nc.loc["f"]
            ax_d.axvspan(r["ci_low"], r["ci_high"], color=st["color"], alpha=0.2, lw=0,
                         label=f"{st['label']}: $N_c$ (f) = {r['N_c']:.2f} [{r['ci_low']:.2f}, {r['ci_high']:.2f}]")
    for obs, marker, name in (("f", "o", "f"), ("omega_l", "s", r"$\Omega_L$")):
        c = compare_curves(ga, gb, obs)
        shift = -0.1 if obs == "f" else 0.1  # so the two error bars at one N do not hide each other
        ax_d.errorbar(c["n"] + shift, c["diff"], yerr=c["err"], fmt=marker, ms=4, capsize=2, lw=1.1,
                      color="0.15" if obs == "f" else "0.55", label=f"{name}: {b} − {a} (shifted ±0.1 in N)")
    for ax in (ax_v, ax_d):
        ax.axhline(0.0, color="0.3", lw=0.8)
        ax.axvline(PAPER_NC, color="0.45", ls=":", lw=1.2)
    seeds = int(df.groupby(["engine", "n"]).size().max()) if len(df) else 0
    periods = df["periods"].iloc[0] if len(df) else float("nan")
    ax_v.set_title(f"(a) {a} and {b}: {seeds} seeds per point, {periods:g} measured periods; error bars: "
                   "max(seed spread, block error) / √seeds", fontsize=9, loc="left")
    ax_v.set_ylabel("angular velocity [rad/s]")
    ax_d.set_title(f"(b) difference {b} − {a} ± its error (dotted: paper's $N_c$ = 32)", fontsize=9, loc="left")
    ax_d.set_ylabel("difference [rad/s]")
    ax_d.set_xlabel("number of disks N")
    ax_v.legend(fontsize=7.5, loc="upper right")
    ax_d.legend(fontsize=7.5, loc="lower right")
    fig.tight_layout()
    paths = [out / "fig_compare.png"]
    with atomic_path(paths[0]) as tmp:
        fig.savefig(tmp, dpi=150)
    plt.close(fig)
    return paths

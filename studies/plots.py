"""``swirl plot reversal DIR``: the paper's figures, drawn only from a study's saved tables and trajectories.

1. ``fig_reversal.{png,pdf}``: f (and Omega_L) against N for each engine with error bars, zero line, the
   paper's N_c = 32 and its L = 26 / H = 37 marked (top); D against N (bottom). The paper's Fig. 3.
2. ``fig_snapshots_N26.{png,pdf}``, ``..._N37``: six frames T/5 apart in the comoving (dish) frame, one row
   per engine, a few disks highlighted, an arrow along the momentary inertial force. The paper's Figs. 1-2.
3. ``anim_<engine>_N<n>.gif``: the same runs animated (the paper's WWW animations).

Error bars: with several seeds, the standard error of the seed mean (the spread between seeds includes
each run's own noise); with one seed, the run's block-average standard error.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from reference_dem import Trajectory

from .critical import PAPER_NC, seed_means
from .figures import ENGINE_STYLE, engine_order, engine_style, figures_dir, read_runs, use_agg

LOW_N, HIGH_N = 26, 37

__all__ = ["ENGINE_STYLE", "HIGH_N", "LOW_N", "PAPER_NC", "animate", "plot_reversal", "plot_snapshots", "seed_means"]


def plot_reversal(folder: Path, out: Path | None = None) -> list[Path]:
    """Fig. 3 of the paper from ``folder/runs.csv``; returns the files written."""
    plt = use_agg()
    out = figures_dir(folder, out)
    df = read_runs(folder)
    fig, (ax_f, ax_d) = plt.subplots(2, 1, figsize=(6.4, 7.2), sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    for engine in engine_order(df["engine"]):
        g = df[df["engine"] == engine]
        st = engine_style(engine)
        f = seed_means(g, "f")
        ax_f.errorbar(f["n"], f["mean"], yerr=f["err"], color=st["color"], marker=st["marker"], ms=4, lw=1.2,
                      capsize=2, label=f"{st['label']}: f")
        om = seed_means(g, "omega_l")
        ax_f.plot(om["n"], om["mean"], color=st["color"], ls="--", lw=0.9, alpha=0.7,
                  label=rf"{engine}: $\Omega_L$ (moment-weighted)")
        d = seed_means(g, "D")
        ax_d.errorbar(d["n"], d["mean"], yerr=d["err"], color=st["color"], marker=st["marker"], ms=4, lw=1.2,
                      capsize=2, label=st["label"])
    ax_f.axhline(0.0, color="0.3", lw=0.8)
    for ax in (ax_f, ax_d):
        ax.axvline(PAPER_NC, color="0.5", ls=":", lw=1.0)
        for n in (LOW_N, HIGH_N):
            ax.axvline(n, color="0.8", lw=0.8, zorder=0)
    ymin = ax_f.get_ylim()[0]
    ax_f.text(PAPER_NC + 0.2, 0.0, r"paper $N_c$ = 32", va="bottom", ha="left", fontsize=8, color="0.4",
              rotation=90)
    for n, tag in ((LOW_N, "L"), (HIGH_N, "H")):
        ax_f.text(n, ymin, f"{tag} ", va="bottom", ha="right", fontsize=9, weight="bold")
    ax_f.set_ylabel(r"cluster angular velocity $f$ [rad/s]")
    ax_f.legend(fontsize=7, loc="upper right", framealpha=0.9)
    ax_f.set_xlim(0, max(43, float(df["n"].max()) + 1) if len(df) else 43)
    ax_d.set_ylabel(r"$D$ [cm$^2$/s]  (eq. diffusion, $R_U$ = 3 cm)")
    ax_d.set_xlabel("number of disks N")
    ax_d.legend(fontsize=7, loc="upper left")
    periods = df["periods"].iloc[0] if len(df) else float("nan")
    seeds = df.groupby(["engine", "n"]).size().max() if len(df) else 0
    ax_f.set_title(f"Rotation to reptation: {periods:g} measured periods, {seeds} seed(s) per point", fontsize=10)
    fig.tight_layout()
    paths = [out / "fig_reversal.png", out / "fig_reversal.pdf"]
    for p in paths:
        fig.savefig(p, dpi=150)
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
    """The paper's Fig. 1 or 2: six frames of every saved run with ``n`` disks; returns the files written."""
    plt = use_agg()
    out = figures_dir(folder, out)
    files = sorted((folder / "traj").glob(f"*_N{n}_seed*.npz"))
    trajs = [Trajectory.load(p) for p in files]
    if not trajs:
        return []
    fig, axes = plt.subplots(len(trajs), 6, figsize=(12, 2.2 * len(trajs) + 0.4), squeeze=False)
    for row, traj in enumerate(trajs):
        marked = _highlight(traj)
        for col, k in enumerate(_snapshot_frames(traj)):
            ax = axes[row, col]
            _draw_frame(ax, traj, k, marked)
            if row == 0:
                ax.set_title(f"{'abcdef'[col]})  t = {col}T/5", fontsize=9)
        axes[row, 0].set_ylabel(engine_style(traj.engine)["label"], fontsize=8)
    fig.suptitle(f"N = {n}, dish frame, counterclockwise swirl; arrow: momentary inertial force", fontsize=10)
    fig.tight_layout()
    paths = [out / f"fig_snapshots_N{n}.png", out / f"fig_snapshots_N{n}.pdf"]
    for p in paths:
        fig.savefig(p, dpi=120)
    plt.close(fig)
    return paths


def animate(folder: Path, out: Path | None = None, fps: int = 20) -> list[Path]:
    """One GIF per saved trajectory (25 frames a drive period); returns the files written."""
    plt = use_agg()
    from matplotlib.animation import FuncAnimation, PillowWriter

    out = figures_dir(folder, out)
    paths = []
    for file in sorted((folder / "traj").glob("*.npz")):
        traj = Trajectory.load(file)
        marked = _highlight(traj)
        step = max(1, int(round(traj.scene.period / 25 / np.median(np.diff(traj.t)))))  # 25 frames a period
        frames = list(range(0, traj.n_frames, step))
        fig, ax = plt.subplots(figsize=(3.2, 3.2))

        def draw(k: int, ax=ax, traj=traj, marked=marked) -> None:  # noqa: ANN001
            ax.clear()
            _draw_frame(ax, traj, k, marked)
            ax.set_title(f"{traj.engine}  N = {traj.n}  t = {traj.t[k]:.2f} s", fontsize=8)

        anim = FuncAnimation(fig, draw, frames=frames)
        path = out / f"anim_{traj.engine}_N{traj.n}.gif"
        anim.save(path, writer=PillowWriter(fps=fps), dpi=70)
        plt.close(fig)
        paths.append(path)
    return paths


def cmd_plot_reversal(args: argparse.Namespace) -> int:
    folder = Path(args.folder)
    if not (folder / "runs.csv").exists():
        raise ValueError(f"{folder} has no runs.csv: run `swirl study reversal --out {folder}` first")
    written = plot_reversal(folder)
    for n in (LOW_N, HIGH_N):
        written += plot_snapshots(folder, n)
    if not args.no_gif:
        written += animate(folder)
    for p in written:
        print(p)
    return 0


def register(sub: argparse._SubParsersAction, groups: dict[str, argparse._SubParsersAction]) -> None:
    from .cli import add_command

    p = add_command(groups["plot"], "reversal", __doc__, "the paper's Figs. 1-3 and animations from a reversal "
                    "study folder", cmd_plot_reversal)
    p.add_argument("folder", help="a `swirl study reversal` output folder")
    p.add_argument("--no-gif", action="store_true", help="skip the animated GIFs")

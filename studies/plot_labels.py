"""The labels and marks of the reversal study's figures (``studies.plots``), from each figure's own data and
scene: the paper's N_c = 32 and its L = 26 / H = 37 only in the paper's scene, a snapshot figure's regime from
the measured sign of f, each engine's label with its settings as run (``studies.labels``). CGS units; angular
velocities rad/s, positive counterclockwise."""

from __future__ import annotations

import functools
import math
from pathlib import Path

from reference_dem import Trajectory

from .critical import PAPER_NC
from .figures import folder_scene, read_runs
from .labels import run_label
from .sweep import SNAPSHOT_PERIODS

#: The paper's Figs. 1 and 2 (L and H in its Fig. 3): the N of the snapshot runs.
LOW_N, HIGH_N = 26, 37

__all__ = ["HIGH_N", "LOW_N", "mark_paper", "marks_label", "measured_f", "ns_text", "paper_marks", "regime",
           "row_label", "run_row", "snapshot_gap", "turning", "with_gaps"]


def paper_marks(folder: Path) -> tuple[bool, list[int]]:
    """(whether the folder's scene is the paper's, the N values to mark): in the paper's scene its N_c and its
    Figs. 1-2 (L = 26, H = 37); in another scene no paper reference, only the N of this study's own snapshot
    runs (a figure's labels come from its own data and scene)."""
    paper = not folder_scene(folder)
    return paper, [n for n in (LOW_N, HIGH_N) if paper or not snapshot_gap(folder, n)]


def mark_paper(ax, paper: bool, marks: list[int], with_labels: bool, letters: bool = True) -> list[int]:  # noqa: ANN001
    """The paper's N_c (its scene only) and the ``marks`` as vertical lines, each only inside the axis's N
    range; the L, H letters (the paper's scene only) above the frame, off the data. Returns the marks drawn."""
    lo, hi = ax.get_xlim()
    if paper and lo <= PAPER_NC <= hi:
        ax.axvline(PAPER_NC, color="0.45", ls=":", lw=1.2, label="paper's $N_c$ = 32" if with_labels else None)
    drawn = [n for n in marks if lo <= n <= hi]
    for n in drawn:
        ax.axvline(n, color="0.8", lw=0.9, zorder=0)
    for n in drawn if paper and letters else ():
        ax.text(n, 1.01, {LOW_N: "L", HIGH_N: "H"}[n], transform=ax.get_xaxis_transform(), ha="center",
                va="bottom", fontsize=9, weight="bold", color="0.35")
    return drawn


def marks_label(paper: bool, drawn: list[int], folder: Path) -> str:
    """The legend entry of the drawn marks: the paper's L, H (its Figs. 1, 2), or this study's snapshot runs."""
    ns = ", ".join(str(n) for n in drawn)
    if not paper:
        return f"N = {ns}: this study's snapshot runs\n(fig_snapshots_N{'/'.join(str(n) for n in drawn)})"
    figs = " and ".join(str(1 + (n == HIGH_N)) for n in drawn)
    ours = " (our snapshots)" if all(not snapshot_gap(folder, n) for n in drawn) else ""
    letters = ", ".join({LOW_N: "L", HIGH_N: "H"}[n] for n in drawn)
    return f"{letters}: N = {ns}, the paper's\nFig{'s' if len(drawn) > 1 else ''}. {figs}{ours}"


@functools.lru_cache(maxsize=4)
def _runs(folder: str, stamp: tuple[int, int]):  # noqa: ANN202 - read once per figure, not once per label
    try:
        return read_runs(Path(folder))
    except ValueError:
        return None


def run_row(folder: Path, traj: Trajectory):  # noqa: ANN202 - the runs.csv rows of traj's run
    """The finished rows of ``folder/runs.csv`` of ``traj``'s run (engine, N, seed), or None without a table."""
    path = Path(folder) / "runs.csv"
    try:
        st = path.stat()
    except OSError:
        return None
    runs = _runs(str(folder), (st.st_mtime_ns, st.st_size))
    if runs is None:
        return None
    return runs[(runs["engine"] == traj.engine) & (runs["n"] == traj.n) & (runs["seed"] == traj.seed)]


def measured_f(folder: Path, traj: Trajectory) -> tuple[float, str]:
    """The run's f [rad/s] and where it comes from: the study's runs.csv (the whole measured run), else the
    saved frames ("these frames"); nan when neither defines it."""
    from reference_dem import observables

    row = run_row(folder, traj)
    value = float(row["f"].iloc[0]) if row is not None and len(row) else math.nan
    if math.isfinite(value):
        return value, "measured run"
    return observables.f(traj).value, "these frames"


def turning(folder: Path, traj: Trajectory) -> str:
    """Which way the run's cluster turns, for a snapshot row or a GIF title: its f [rad/s] from the study's
    runs.csv (the whole measured run), else from the saved frames, and the sense relative to the swirl."""
    value, what = measured_f(folder, traj)
    if not math.isfinite(value):
        return "f undefined"
    sense = "turns with the swirl ↺" if value * traj.scene.sense > 0 else "turns against the swirl ↻"
    return f"f = {value:+.2f} rad/s ({what}): {sense}"


def regime(folder: Path, trajs: list[Trajectory]) -> str:
    """What the rows of a snapshot figure show, from the measured sign of their f (never the paper's label)."""
    senses = set()
    for traj in trajs:
        value = measured_f(folder, traj)[0]
        senses.add(0 if not math.isfinite(value) or value == 0 else int(math.copysign(1, value * traj.scene.sense)))
    signs, missing = senses - {0}, " (f not measured for some)" if 0 in senses else ""
    if signs == {1}:
        return f"every run turns with the swirl (rotation){missing}"
    if signs == {-1}:
        return f"every run turns against the swirl (reptation){missing}"
    return "the runs differ in their sense of turning" if signs else "the sense of turning is not measured"


def row_label(folder: Path, traj: Trajectory, width: int = 24) -> str:
    """A snapshot row's name: the engine's label (and its non-default settings), wrapped to fit the row."""
    import textwrap

    row = run_row(folder, traj)
    label = run_label(traj.engine, row["config"] if row is not None and "config" in row else (), sep="\n",
                      scenes=traj.scene)
    return "\n".join(textwrap.fill(part, width) for part in label.split("\n"))


def snapshot_gap(folder: Path, n: int) -> str:
    """Why ``fig_snapshots_N<n>`` cannot be drawn from ``folder`` ("" when it can)."""
    if any((Path(folder) / "traj").glob(f"*_N{n}_seed*.npz")):
        return ""
    return (f"fig_snapshots_N{n} not drawn: {Path(folder) / 'traj'} holds no saved run with N = {n} (a reversal "
            f"study saves the last {SNAPSHOT_PERIODS:g} periods of N = {LOW_N} and {HIGH_N}, first seed, when its "
            "--n includes them)")


def ns_text(ns) -> str:  # noqa: ANN001
    """N values as runs of consecutive ones: [32, 33, 37] -> '32-33, 37'."""
    ns, parts = sorted(int(n) for n in ns), []
    for n in ns:
        if parts and n == parts[-1][1] + 1:
            parts[-1][1] = n
        else:
            parts.append([n, n])
    return ", ".join(f"{a}" if a == b else f"{a}–{b}" for a, b in parts)


def with_gaps(frame, missing):  # noqa: ANN001, ANN202
    """Seed means with NaN rows at the ``missing`` N (run by the study, not by this engine), so that no line is
    drawn across an N the engine did not run."""
    import pandas as pd

    if not missing:
        return frame
    gaps = pd.DataFrame({"n": list(missing)}).reindex(columns=frame.columns)
    return pd.concat([frame, gaps], ignore_index=True).sort_values("n", kind="stable").reset_index(drop=True)

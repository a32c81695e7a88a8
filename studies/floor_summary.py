"""The floor study's derived tables (``swirl study floor``, :mod:`studies.floor`): ``summary.csv`` per (cell,
engine) and ``n1.csv`` for the lone sphere, from a folder's ``runs.csv``; the columns are described in
:mod:`studies.floor`'s docstring (the command's help). Its own module so that the command (:mod:`studies.floor`)
and the figure (:mod:`studies.floor_figure`) both import it without importing each other.

Units: angular velocities rad/s (positive counterclockwise), lengths cm.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from reference_dem import Scene

from .critical import NC_COLUMNS, curve_row, nc_text, seed_means, tag
from .derived import write_derived
from .figures import read_runs
from .floor_grid import cell_name
from .sweep_task import FLOOR_COLUMNS

#: The tag columns of the floor study's rows (runs.csv), besides the reversal study's.
FLOOR_TAGS = ["cell", "mu_floor", "mu_roll"]
def floor_runs(folder: Path) -> pd.DataFrame:
    """A floor study folder's finished runs (``read_runs``), with the floor-contact columns NaN in rows made
    before them (``studies.sweep_task.FLOOR_COLUMNS``)."""
    return read_runs(folder, columns=tuple(FLOOR_TAGS), study="floor", optional=tuple(FLOOR_COLUMNS))


#: N of the plateau and of the paper's two figures (co-rotating at 26, counter-rotating at 37).
PLATEAU_N, PAPER_FIGURE_N = 10, (26, 37)


def _at(means: pd.DataFrame, n: int) -> tuple[float, float]:
    """(seed mean, its error) at N = ``n`` of a :func:`seed_means` table; NaNs where it has none."""
    if means.empty:
        return np.nan, np.nan
    row = means[means["n"] == n]
    return (float(row["mean"].iloc[0]), float(row["err"].iloc[0])) if len(row) else (np.nan, np.nan)


def summary_row(g: pd.DataFrame, mu: float, roll: float, engine: str, n_boot: int = 1000) -> dict[str, Any]:
    """One ``summary.csv`` row (module docstring) of one engine's rows ``g`` (N > 1, the placement start) at floor
    friction ``mu`` and rolling resistance ``roll``: N_c with its interval and crossings, f(10), f(26), f(37)."""
    curve, means = curve_row(g, "f", n_boot), seed_means(g, "f")
    row = {"cell": cell_name(mu, roll), "mu_floor": mu, "mu_roll": roll, "engine": engine,
           **{k: curve[k] for k in (*NC_COLUMNS, "f_min", "f_min_err", "n_at_f_min", "n_min", "f_at_n_min",
                                    "n_max", "f_at_n_max")}}
    for n in (PLATEAU_N, *PAPER_FIGURE_N):
        row[f"f_{n}"], row[f"f_{n}_err"] = _at(means, n)
    return {**row, "seeds": int(g["seed"].nunique()), "runs": len(g)}


def summaries(out: Path, n_boot: int = 1000, write: bool = True) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``summary.csv`` and ``n1.csv`` (module docstring), written (``write``; ``studies.derived``) and returned."""
    df = floor_runs(out)
    locked = df["cell"].astype(str).str.endswith("_locked")
    rows = []
    for (mu, roll, engine), g in df[~locked].groupby(["mu_floor", "mu_roll", "engine"], sort=True):
        g = g[g["n"] > 1]  # f is undefined for a lone sphere: its state is n1.csv's
        if not g.empty:
            rows.append(summary_row(g, mu, roll, engine, n_boot))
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
    """The text table ``swirl study floor`` prints: per (cell, engine) N_c with its interval, f(10), f(26), f(37)."""
    if t.empty:
        return "no floor runs with N > 1"

    def pm(n: int) -> tuple[str, int, Any]:
        return (f"f({n})", 14, lambda r: "" if not np.isfinite(r[f"f_{n}"]) else
                f"{r[f'f_{n}']:+.2f} +- {r[f'f_{n}_err']:.2f}")

    return nc_text(t, [tag("cell", 16), tag("engine", 11)], [pm(PLATEAU_N), *(pm(n) for n in PAPER_FIGURE_N)])

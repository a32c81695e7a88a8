"""The critical number N_c and the seed means behind it: one place for every study's curve statistics.

A study's ``runs.csv`` holds one row per (engine, N, seed) and observable columns such as ``f`` [rad/s]
with their block-average standard errors ``f_err``. Here the rows are combined over seeds at each N
(:func:`seed_groups`, :func:`seed_means`), N_c is the last + to - sign change of the seed-mean curve
(:func:`crossing`) with a 95 % bootstrap interval (:func:`critical_n`), and the N_c tables are printed
(:func:`nc_text`). ``critical_n`` also gives the *first* + to - sign change (``N_c_first`` with
``ci_first_low``, ``ci_first_high``, from the same replicas): the two differ only where the curve crosses
more than once (``sign_changes`` > 1), e.g. when f returns to ~0 in the jammed crystal start near close
packing (N >= 39); the first one is where the rotation coming from small N first reverses.

The interval (``ci_low``, ``ci_high``) is taken over the bootstrap replicas whose curve does cross; the
fraction that does not is ``boot_no_crossing``. A printed table therefore always shows that fraction, and
shows no interval when the seed-mean curve itself does not cross (N_c "none"): the crossings of a few
replicas are then not an interval around anything.

Error bars of a seed mean: with several seeds, the standard error of the mean over seeds (the spread
between seeds includes each run's own noise); with one seed, that run's block-average standard error.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pandas as pd

PAPER_NC = 32


def seed_groups(df: pd.DataFrame, column: str) -> list[tuple[Any, np.ndarray, np.ndarray]]:
    """Per N (sorted): the finite values of ``column`` over seeds and their errors ``column_err`` (NaN if the
    table has none), as ``(n, values, errors)`` with arrays of shape (seeds,)."""
    out = []
    for n, g in df.groupby("n"):
        vals = g[column].to_numpy(float)
        errs = g[column + "_err"].to_numpy(float) if column + "_err" in g else np.full(vals.size, np.nan)
        ok = np.isfinite(vals)
        if ok.any():
            out.append((n, vals[ok], errs[ok]))
    return out


def seed_means(df: pd.DataFrame, column: str) -> pd.DataFrame:
    """Per N: the mean over seeds of ``column`` and its error bar (see the module docstring); columns
    n, mean, err, seeds."""
    rows = []
    for n, vals, errs in seed_groups(df, column):
        err = vals.std(ddof=1) / math.sqrt(vals.size) if vals.size > 1 else errs[0]
        rows.append({"n": n, "mean": vals.mean(), "err": err, "seeds": vals.size})
    return pd.DataFrame(rows)


def crossing(ns: np.ndarray, values: np.ndarray, which: str = "last") -> tuple[float, int]:
    """Last (or, ``which="first"``, first) + to - sign change of ``values`` (sorted by ``ns``), linearly
    interpolated; and the count of sign changes. NaN when the curve never turns negative after being positive."""
    ok = np.isfinite(values)
    ns, values = ns[ok], values[ok]
    sign = values > 0
    idx = np.nonzero(sign[:-1] & ~sign[1:])[0]
    changes = int(np.count_nonzero(sign[:-1] != sign[1:]))
    if idx.size == 0:
        return math.nan, changes
    i = idx[0] if which == "first" else idx[-1]
    v0, v1 = values[i], values[i + 1]
    return float(ns[i] + (ns[i + 1] - ns[i]) * v0 / (v0 - v1)), changes


def critical_n(df: pd.DataFrame, observable: str, n_boot: int = 2000, seed: int = 0) -> dict[str, Any]:
    """N_c from the seed-mean curve of ``observable`` (rows with status "ok") and a 95 % bootstrap interval.

    Each bootstrap replica resamples the seeds at every N with replacement and adds to each run's value
    a normal deviate of its block-average standard error, so both the seed-to-seed spread and the
    within-run noise enter the interval.
    """
    df = df[(df["status"] == "ok") & np.isfinite(df[observable])]
    groups = seed_groups(df, observable)
    if len(groups) < 2:
        return {"observable": observable, "N_c": math.nan, "ci_low": math.nan, "ci_high": math.nan,
                "sign_changes": 0, "boot_no_crossing": math.nan, "n_values": len(groups), "runs": len(df),
                "N_c_first": math.nan, "ci_first_low": math.nan, "ci_first_high": math.nan}
    ns = np.array([g[0] for g in groups], float)
    means = np.array([g[1].mean() for g in groups])
    point, changes = crossing(ns, means)
    first = crossing(ns, means, "first")[0]
    rng = np.random.default_rng(seed)
    boots = np.empty(n_boot)
    boots_first = np.empty(n_boot)
    for b in range(n_boot):
        curve = []
        for _, vals, errs in groups:
            pick = rng.integers(0, vals.size, vals.size)
            noise = rng.normal(size=vals.size) * np.nan_to_num(errs[pick], nan=0.0)
            curve.append((vals[pick] + noise).mean())
        boots[b] = crossing(ns, np.array(curve))[0]
        boots_first[b] = crossing(ns, np.array(curve), "first")[0]
    finite = boots[np.isfinite(boots)]
    lo, hi = (np.percentile(finite, [2.5, 97.5]) if finite.size else (math.nan, math.nan))
    finite_first = boots_first[np.isfinite(boots_first)]
    lo1, hi1 = (np.percentile(finite_first, [2.5, 97.5]) if finite_first.size else (math.nan, math.nan))
    return {
        "observable": observable, "N_c": point, "ci_low": float(lo), "ci_high": float(hi),
        "sign_changes": changes, "boot_no_crossing": float(1 - finite.size / n_boot),
        "n_values": len(groups), "runs": len(df),
        "N_c_first": first, "ci_first_low": float(lo1), "ci_first_high": float(hi1),
    }  # fmt: skip


def curve_row(g: pd.DataFrame, column: str = "f", n_boot: int = 1000) -> dict[str, Any]:
    """One summary row of a study cell's rows ``g`` (status "ok"): N_c from ``column`` with its interval,
    the most negative seed mean (f_min +- f_min_err at n_at_f_min), and the mean at the smallest and
    largest N (n_min, f_at_n_min, n_max, f_at_n_max; named after f whatever ``column`` is), runs."""
    nc = critical_n(g, column, n_boot=n_boot)
    m = seed_means(g, column).set_index("n")
    n_low = int(m["mean"].idxmin())
    by_n = g.groupby("n")[column].mean()
    return {
        "N_c": nc["N_c"], "ci_low": nc["ci_low"], "ci_high": nc["ci_high"], "sign_changes": nc["sign_changes"],
        "boot_no_crossing": nc["boot_no_crossing"], "f_min": m.loc[n_low, "mean"], "f_min_err": m.loc[n_low, "err"],
        "n_at_f_min": n_low, "n_min": int(by_n.index.min()), "f_at_n_min": by_n.iloc[0],
        "n_max": int(by_n.index.max()), "f_at_n_max": by_n.iloc[-1], "runs": len(g),
    }  # fmt: skip


def reversed_branch(f_min: float, f_min_err: float, n_at_f_min: float, f_at_n_max: float, n_max: float) -> bool:
    """Whether a curve's crossing is backed by a reversed branch [f in rad/s, N in disks]: its most negative
    seed mean lies below the largest N and below f at the largest N by more than 2 of its standard errors.

    Without one, the sign change sits in the jammed pack near close packing, where f of every variant is
    ~0 (slightly negative), and is not evidence of a reversal (e.g. mu = 0.1 in studies/results/findings.md).
    A NaN error counts as 0.
    """
    err = 0.0 if not np.isfinite(f_min_err) else f_min_err
    return bool(n_at_f_min < n_max and f_min < f_at_n_max - 2.0 * err)


#: A column of :func:`nc_text`: header, width and how to show a row.
Column = tuple[str, int, Callable[[pd.Series], str]]


def tag(name: str, width: int, fmt: str = "s", header: str | None = None) -> Column:
    """A left-aligned column showing ``row[name]`` with format ``fmt``."""
    return (header or name, width, lambda r: format(r[name], fmt))


def _nc(r: pd.Series) -> str:
    return "none" if not np.isfinite(r["N_c"]) else f"{r['N_c']:.1f}"


def _ci(r: pd.Series) -> str:
    if not (np.isfinite(r["N_c"]) and np.isfinite(r["ci_low"])):
        return ""
    return f"[{r['ci_low']:.1f}, {r['ci_high']:.1f}]"


def _no_crossing(r: pd.Series) -> str:
    frac = r.get("boot_no_crossing", math.nan)
    return "" if not np.isfinite(frac) else f"{100 * frac:.0f} %"


def nc_text(table: pd.DataFrame, lead: Sequence[Column], tail: Sequence[Column] = (), note: str = "") -> str:
    """The N_c table every study prints: the ``lead`` columns, N_c, its 95 % interval (none when N_c is none),
    the percentage of bootstrap replicas without a crossing, the ``tail`` columns."""
    cols = [*lead, ("N_c", -7, _nc), ("95% interval", 16, _ci), ("boot no crossing", -16, _no_crossing), *tail]

    def cell(text: str, width: int) -> str:
        return f"{text:>{-width}s}" if width < 0 else f"{text:{width}s}"

    lines = ["  ".join(cell(h, w) for h, w, _ in cols).rstrip() + (f"   {note}" if note else "")]
    for _, r in table.iterrows():
        lines.append("  ".join(cell(show(r), w) for _, w, show in cols).rstrip())
    return "\n".join(lines)

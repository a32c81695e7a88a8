"""Where the floor study's f at one N changes sign along the floor-friction axis: the boundary, per model, of the
region of mu_floor that keeps the experiment's co-rotation at N = 26 (docs/results/floor.md).

For one engine and one rolling resistance (default none), the cells' seed means f(N) and their errors (the
``f_<N>`` and ``f_<N>_err`` columns of ``summary.csv``, :func:`studies.floor.summaries`) are taken in order of
mu_floor. The boundary is the first + to - change of sign of the seed means, linearly interpolated between the
two cells that bracket it. Its 95 % interval: every f is drawn from a normal law with its seed mean and error
(independent cells), the first + to - crossing found in each draw the same way, and the 2.5 and 97.5
percentiles of the crossings taken; ``p_none`` is the share of draws without one (a boundary the errors cannot
place). With 2 seeds per N the errors are rough (the error of a 2-seed mean), so the interval is too.

    python -m studies.floor_boundary studies/results/floor [N]     prints the boundary per engine

Units: mu_floor dimensionless, f in rad/s.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

#: Draws of the interval (fixed seed: the same table gives the same interval).
DRAWS, SEED = 20000, 0


def _first_crossing(mu: np.ndarray, f: np.ndarray) -> np.ndarray:
    """The first + to - crossing along axis -1 of ``f`` (draws x cells) at the cells' ``mu``; NaN where none."""
    down = (f[..., :-1] > 0) & (f[..., 1:] <= 0)
    has = down.any(axis=-1)
    k = np.where(has, down.argmax(axis=-1), 0)
    f0, f1 = np.take_along_axis(f, k[..., None], -1)[..., 0], np.take_along_axis(f, k[..., None] + 1, -1)[..., 0]
    at = mu[k] + f0 / (f0 - f1) * (mu[k + 1] - mu[k])
    return np.where(has, at, np.nan)


def sign_boundary(t: pd.DataFrame, engine: str, n: int = 26, mu_roll: float = 0.0) -> dict[str, Any]:
    """The boundary (module docstring) of ``engine`` at N = ``n`` from a ``summary.csv`` table ``t``: mu_c (NaN
    without a crossing of the means), its interval ci_low/ci_high, p_none, the bracketing cells' mu_floor
    (below, above), the number of sign changes of the means (sign_changes), and the mu_floor values used."""
    g = t[(t["engine"] == engine) & (t["mu_roll"] == mu_roll)].sort_values("mu_floor")
    g = g[np.isfinite(g[f"f_{n}"]) & np.isfinite(g[f"f_{n}_err"])]
    mu, f, err = (g[c].to_numpy(float) for c in ("mu_floor", f"f_{n}", f"f_{n}_err"))
    out: dict[str, Any] = {"engine": engine, "n": n, "mu_roll": mu_roll, "mu_floors": list(mu)}
    if len(mu) < 2:
        return {**out, "mu_c": np.nan, "ci_low": np.nan, "ci_high": np.nan, "p_none": np.nan, "below": np.nan,
                "above": np.nan, "sign_changes": 0}
    mu_c = float(_first_crossing(mu, f[None])[0])
    k = int(np.argmax((f[:-1] > 0) & (f[1:] <= 0))) if np.isfinite(mu_c) else -1
    draws = np.random.default_rng(SEED).normal(f, err, size=(DRAWS, len(f)))
    at = _first_crossing(mu, draws)
    ok = at[np.isfinite(at)]
    lo, hi = (np.percentile(ok, [2.5, 97.5]) if ok.size else (np.nan, np.nan))
    return {**out, "mu_c": mu_c, "ci_low": float(lo), "ci_high": float(hi), "p_none": float(1 - ok.size / DRAWS),
            "below": float(mu[k]) if k >= 0 else np.nan, "above": float(mu[k + 1]) if k >= 0 else np.nan,
            "sign_changes": int(np.sum(np.sign(f[:-1]) != np.sign(f[1:])))}


def boundaries(t: pd.DataFrame, n: int = 26) -> pd.DataFrame:
    """:func:`sign_boundary` of every engine of ``t`` without rolling resistance, one row each."""
    return pd.DataFrame([sign_boundary(t, e, n) for e in sorted(set(t["engine"]))])


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    # the folder's summary.csv (swirl study floor --summary-only remakes it); not studies.floor: an import cycle
    if (not args or len(args) > 2 or not (Path(args[0]) / "summary.csv").is_file()
            or (len(args) == 2 and not args[1].isdigit())):
        print("usage: python -m studies.floor_boundary FLOOR_FOLDER [N] (a folder with summary.csv; N a whole "
              "number, default 26)", file=sys.stderr)
        return 2
    t = pd.read_csv(Path(args[0]) / "summary.csv")
    print(boundaries(t, int(args[1]) if len(args) == 2 else 26).to_string(index=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

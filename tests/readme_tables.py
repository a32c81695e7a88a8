"""The committed tables under studies/results, read and combined the way the README quotes them (used by
tests/test_readme_numbers.py). Negative numbers are formatted with the typographic minus (−), as in the README.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable
from functools import cache
from pathlib import Path

import numpy as np
import pandas as pd

from studies.critical import crossing, seed_means

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "studies" / "results"
FULL = RESULTS / "full"


def num(x: float, spec: str) -> str:
    """``x`` formatted with ``spec``, with the README's minus sign."""
    return format(x, spec).replace("-", "−")


def span(values: Iterable[float], spec: str) -> str:
    """"a–b" from the smallest to the largest value, or "a" when both format the same."""
    v = [float(x) for x in values]
    lo, hi = num(min(v), spec), num(max(v), spec)
    return lo if lo == hi else f"{lo}–{hi}"


@cache
def full_runs() -> pd.DataFrame:
    df = pd.read_csv(FULL / "runs.csv")
    return df[df["status"] == "ok"]


@cache
def means(engine: str, column: str) -> pd.DataFrame:
    """Seed means of ``column`` per N (index n; columns mean, err, seeds) in the main study."""
    g = full_runs()[full_runs()["engine"] == engine]
    return seed_means(g, column).set_index("n")


def at(engine: str, column: str, n: int) -> float:
    return float(means(engine, column).loc[n, "mean"])


def spread(engine: str, column: str, n: int) -> float:
    """Seed-to-seed standard deviation of ``column`` at N = ``n``."""
    g = full_runs()
    return float(g[(g["engine"] == engine) & (g["n"] == n)][column].std(ddof=1))


def pair_diff(column: str, a: str = "dem", b: str = "pymunk") -> pd.DataFrame:
    """Per N: b's seed mean minus a's, and the difference in combined standard errors (sigma)."""
    ma, mb = means(a, column), means(b, column)
    common = ma.index.intersection(mb.index)
    d = mb.loc[common, "mean"] - ma.loc[common, "mean"]
    sig = d / np.hypot(ma.loc[common, "err"], mb.loc[common, "err"])
    return pd.DataFrame({"diff": d, "sigma": sig})


@cache
def nc(engine: str) -> pd.DataFrame:
    return pd.read_csv(FULL / f"nc_{engine}.csv").set_index("observable")


def nc_engines() -> list[str]:
    return sorted(p.stem[3:] for p in FULL.glob("nc_*.csv"))


def crossing_of(engine: str, column: str) -> float:
    m = means(engine, column)
    return crossing(m.index.to_numpy(float), m["mean"].to_numpy(float))[0]


@cache
def csv(name: str) -> pd.DataFrame:
    return pd.read_csv(RESULTS / name)


def first_invocation() -> dict:
    return json.loads((FULL / "provenance.json").read_text())[0]


def ablation(variant: str, engine: str) -> pd.Series:
    t = csv("ablation/summary.csv")
    return t[(t["variant"] == variant) & (t["engine"] == engine)].iloc[0]


def phase_nc(axis: str) -> pd.Series:
    t = csv("phase/nc_line.csv")
    return t[t["axis"] == axis]["N_c"]


def bench_obs(label: str, n: int, engine: str = "pymunk") -> pd.Series:
    t = csv("bench_accuracy_obs.csv")
    return t[(t["engine"] == engine) & (t["label"] == label) & (t["n"] == n)].iloc[0]


def drive(engine: str) -> dict[str, float]:
    """From the stress drive map (default dt, N = 37): the largest peak acceleration [g] below the first
    non-accurate run, the first inaccurate and the first unstable one (allowed or refused by the guard)."""
    d = csv("stress/drive.csv")
    d = d[d["engine"] == engine].sort_values("peak_accel_g")
    bad = d[d["cls"] != "accurate"]["peak_accel_g"]
    first_bad = float(bad.min())
    return {"accurate": float(d[d["peak_accel_g"] < first_bad]["peak_accel_g"].max()), "inaccurate": first_bad,
            "unstable": float(d[d["cls"] == "unstable"]["peak_accel_g"].min())}


def halving_drift() -> float:
    """pymunk's mean relative change of f at N = 37 per halving of dt, from 1e-3 s to 6.25e-5 s."""
    t = csv("bench_pymunk_dt.csv")
    t = t[t["n"] == 37].set_index("dt")
    coarse, fine = t.loc[1e-3, "f_dt"], t.loc[2.5e-4, "f_dt4"]
    return 100 * ((fine / coarse) ** (1 / math.log2(1e-3 / 6.25e-5)) - 1)


def wall_f(n: int, segments: int) -> pd.Series:
    from studies.bench.pymunk_wall import f_summary

    s = f_summary(csv("bench_pymunk_wall_f.csv"))
    return s[(s["n"] == n) & (s["wall_segments"] == segments)].iloc[0]


def facet(segments: int, theta: float) -> pd.Series:
    from studies.bench.pymunk_wall import facet_summary

    s = facet_summary(csv("bench_pymunk_wall_facets.csv"))
    return s[(s["segments"] == segments) & np.isclose(s["theta_deg"], theta)].iloc[0]


def toi(speed: float) -> pd.DataFrame:
    t = csv("bench_pymunk_wall_toi.csv")
    return t[t["speed"] == speed]

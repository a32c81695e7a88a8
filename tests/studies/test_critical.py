"""The printed N_c tables (studies.critical.nc_text): no interval without a point estimate, and the fraction of
bootstrap replicas without a crossing always shown (issue 14)."""

import numpy as np
import pandas as pd

from studies import critical, reversal


def _runs(f_by_n: dict[int, list[float]], err: float) -> pd.DataFrame:
    rows = [{"engine": "dem", "n": n, "seed": s, "status": "ok", "f": v, "f_err": err}
            for n, vals in f_by_n.items() for s, v in enumerate(vals)]
    return pd.DataFrame(rows)


def test_no_interval_when_the_seed_mean_does_not_cross():
    # The seed mean stays positive, but the noise lets some replicas cross: the old table printed
    # "none [30.9, 33.0]".
    df = _runs({30: [0.5], 31: [0.3], 32: [0.1], 33: [0.05]}, err=0.1)
    nc = critical.critical_n(df, "f", n_boot=400)
    assert not np.isfinite(nc["N_c"]) and 0 < nc["boot_no_crossing"] < 1 and np.isfinite(nc["ci_low"])
    line = reversal.format_nc_table(pd.DataFrame([{"engine": "dem", **nc}])).splitlines()[1]
    assert "none" in line and "[" not in line
    assert f"{100 * nc['boot_no_crossing']:.0f} %" in line


def test_crossing_curve_shows_interval_and_zero_no_crossing_fraction():
    df = _runs({30: [1.0, 1.1], 31: [0.5, 0.6], 32: [-0.5, -0.4], 33: [-1.0, -1.1]}, err=0.01)
    nc = critical.critical_n(df, "f", n_boot=200)
    line = reversal.format_nc_table(pd.DataFrame([{"engine": "dem", **nc}])).splitlines()[1]
    assert f"{nc['N_c']:.1f}" in line and f"[{nc['ci_low']:.1f}, {nc['ci_high']:.1f}]" in line
    assert line.split("]")[1].split()[0:2] == ["0", "%"]


def test_reversed_branch_flags_only_the_jammed_pack_crossings_of_the_phase_study():
    # The committed phase table: mu = 0.1 crosses between N = 38 and 42, where f of the jammed pack is ~0
    # (studies/results/findings.md); every other crossing has a clearly negative branch before N = 42.
    from pathlib import Path

    t = pd.read_csv(Path(__file__).resolve().parents[2] / "studies" / "results" / "phase" / "nc_line.csv")
    real = t.apply(lambda r: critical.reversed_branch(r["f_min"], r["f_min_err"], r["n_at_f_min"], r["f_at_n_max"],
                                                       42), axis=1)
    assert set(t[~real]["axis"] + "=" + t[~real]["value"].astype(str)) == {"mu=0.1"}
    assert critical.reversed_branch(-0.5, float("nan"), 37, -0.01, 42)
    assert not critical.reversed_branch(-0.05, 0.06, 38, -0.03, 42)

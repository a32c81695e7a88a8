"""The results page's first-pass floor paragraph, recomputed from the committed tables: the floor study's
(studies/results/floor/: summary.csv, itself recomputed from runs.csv) and MuJoCo's (studies/results/mujoco_floor/
curves.csv)."""

from __future__ import annotations

import pandas as pd

from reference_dem import Scene
from studies.floor import summaries
from tests.docs.readme_tables import RESULTS, csv
from tests.docs.test_readme_numbers import readme

MUS = (0.0, 0.1, 0.5)


def _signed(v: float, fmt: str = "+.2f") -> str:
    return format(v, fmt).replace("-", "−")


def _claims() -> dict[str, str]:
    s = csv("floor/summary.csv")
    s = s[(s.engine == "dem") & (s.mu_roll == 0)].set_index("mu_floor")
    # 2 seeds as the page says, 4 (at N = 26-37) at mu_floor 0.1 since the fifth pass's seeds 2, 3
    assert set(MUS) <= set(s.index) and set(s.loc[[0.0, 0.5], "seeds"]) == {2} and s.loc[0.1, "seeds"] == 4
    runs = csv("floor/runs.csv")
    assert set(runs.periods) == {20.0} and set(runs.settle) == {10.0} and runs[runs.n > 1].n.nunique() == 8
    out = {}
    for k, mu in enumerate(MUS):
        r = s.loc[mu]
        for n in (26, 37):
            out[f"f{n}_{k}"] = f"{_signed(r[f'f_{n}'])} ± {r[f'f_{n}_err']:.2f}"
        out[f"nc{k}"] = f"{r.N_c:.1f} [{r.ci_low:.1f}, {r.ci_high:.1f}]"
    r = s.loc[0.5]
    assert pd.isna(r.N_c) and r.n_min == 10
    out["f10_2"] = f"{_signed(r.f_10)} ± {r.f_10_err:.2f}"
    out["boot"] = f"{100 * r.boot_no_crossing:.0f}"
    m = csv("mujoco_floor/curves.csv").set_index(["setting", "n"])
    for k, name in enumerate(("mu0", "mu0.1", "mu0.5")):
        for n in (26, 37):
            out[f"m{n}_{k}"] = _signed(m.loc[(name, n), "f"])
    n1 = csv("floor/n1.csv").query("engine == 'dem' and mu_roll == 0").set_index(["mu_floor", "start"])
    out["gap"] = "0.001" if n1.wall_gap.abs().max() < 0.001 else f"{n1.wall_gap.abs().max():.3f}"
    for k, mu in enumerate(MUS):
        for start in ("crystal", "locked"):
            r = n1.loc[(mu, start)]
            out[f"w{k}{start[0]}"] = f"{r.omega_wall:.2f}"
            out[f"p{k}{start[0]}"] = _signed(r.phase_lag)
    out["omega"] = f"{Scene().omega:.2f}"
    return out


PARAGRAPH = (
    "At μ_floor = 0, 0.1 and 0.5: f(26) = {f26_0}, {f26_1} and {f26_2} rad/s, f(37) = {f37_0}, {f37_1} and {f37_2} "
    "rad/s; N_c = {nc0} and {nc1} at μ_floor = 0 and 0.1, and at 0.5 no + to − crossing for N ≥ 10 (f(10) = {f10_2} "
    "rad/s; {boot} % of the bootstrap replicas without one). MuJoCo's floor study at the same μ_floor: f(26) = "
    "{m26_0}, {m26_1} and {m26_2}, f(37) = {m37_0}, {m37_1} and {m37_2} rad/s.")
LONE = (
    "the lone sphere sits at the wall from both starts (its mean distance from the dish centre within {gap} cm of "
    "R − r). On the frictionless floor it goes round with the drive, Ω_wall = {w0c} and {w0l} rad/s from the "
    "placement and the locked start (ω = {omega} rad/s). At μ_floor = 0.1 and 0.5 the placement start ends at "
    "Ω_wall = {w1c} and {w2c} rad/s, opposite the inertial force (phase lag {p1c} and {p2c} rad), and the start "
    "locked to the drive stays locked over the 30 periods run ({w1l} and {w2l} rad/s, phase lag {p1l} and {p2l} "
    "rad)")


def test_the_first_pass_paragraph_quotes_the_tables():
    c = _claims()
    for text in (PARAGRAPH, LONE):
        expected = " ".join(text.format(**c).split())
        assert expected in readme(), f"the results page should say: {expected!r}"
    n1 = csv("floor/n1.csv").query("engine == 'dem' and mu_roll == 0").set_index(["mu_floor", "start"])
    for mu in (0.1, 0.5):  # "opposite the inertial force" and "stays locked"
        assert abs(n1.loc[(mu, "crystal"), "phase_lag"]) > 3.0 and abs(n1.loc[(mu, "locked"), "phase_lag"]) < 0.1
        assert abs(n1.loc[(mu, "locked"), "omega_wall"] - Scene().omega) < 0.2
    # what the paragraph concludes: co-rotation at 26 and counter-rotation at 37 at mu_floor 0 and 0.1 in both
    # models, counter-rotation at both on the rolling floor
    s = csv("floor/summary.csv").query("engine == 'dem' and mu_roll == 0").set_index("mu_floor")
    m = csv("mujoco_floor/curves.csv").set_index(["setting", "n"])["f"]
    for mu, name in ((0.0, "mu0"), (0.1, "mu0.1")):
        assert s.loc[mu, "f_26"] - 2 * s.loc[mu, "f_26_err"] > 0 > s.loc[mu, "f_37"] + 2 * s.loc[mu, "f_37_err"]
        assert m.loc[(name, 26)] > 0 > m.loc[(name, 37)]
    assert s.loc[0.5, "f_26"] + 2 * s.loc[0.5, "f_26_err"] < 0 and m.loc[("mu0.5", 26)] < 0


def test_the_committed_summary_is_the_runs():
    """summary.csv is what the study's own summary makes of runs.csv (same n_boot as recorded)."""
    import io

    table, _ = summaries(RESULTS / "floor", write=False)
    made = pd.read_csv(io.StringIO(table.to_csv(index=False)))  # as written: an empty cell reads as NaN
    pd.testing.assert_frame_equal(made, csv("floor/summary.csv"), check_dtype=False, rtol=1e-9)

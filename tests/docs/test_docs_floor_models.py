"""docs/results/floor.md, "What the floor does, per model": the soft engine's (`dem`, `dem-spring`) and
MuJoCo's cells of the floor study, their lone sphere (n1.csv, runs.csv) and MuJoCo's own floor study
(studies/results/mujoco_floor), recomputed from the committed tables (helpers: tests/docs/floor_page.py)."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from reference_dem import Scene
from reference_dem.dem.floor_config import GRAVITY
from studies.floor_plane import plane_table
from tests.docs.floor_page import MUS, Claim, assert_on_page, ci, key, listing, nc, pm, summary
from tests.docs.readme_tables import RESULTS, csv, num


def _e_dem() -> dict:
    from reference_dem import DemConfig

    z = DemConfig().floor_damping_ratio
    return {"e_dem": num(math.exp(-math.pi * z / math.sqrt(1 - z * z)), ".1e").replace("e−03", "·10⁻³")}


def _dem() -> dict:
    s = summary("dem")
    # 2 seeds, 4 (at N = 26-37) at mu_floor 0.1 and 0.15: the fifth pass's seeds 2, 3 near the crossings
    assert set(s.drop(index=[(0.1, 0.0), (0.15, 0.0)]).seeds) == {2}
    assert s.loc[(0.1, 0.0)].seeds == s.loc[(0.15, 0.0)].seeds == 4
    out = {f"d{n}": listing([pm(s.loc[(m, 0.0)], n) for m in MUS]) for n in (10, 26, 37)}
    for m in (0.0, 0.05, 0.1):
        out[f"nc{m:g}".replace(".", "")] = ci(s.loc[(m, 0.0)])
    for m in (0.2, 0.5):  # no crossing: f <= 0 already at the smallest N run
        r = s.loc[(m, 0.0)]
        assert pd.isna(r.N_c) and r.f_at_n_min <= 0 and r.n_min == 10
    full = csv("full/nc_dem.csv").query("observable == 'f'").iloc[0]
    out["ncp"] = ci(full)
    for m in (0.1, 0.5):
        k = f"{m:g}".replace(".", "")
        out[f"r26_{k}"] = listing([pm(s.loc[(m, roll)], 26) for roll in (0.002, 0.01)])
        out[f"r37_{k}"] = listing([pm(s.loc[(m, roll)], 37) for roll in (0.002, 0.01)])
    out["rnc"] = listing([ci(s.loc[(0.1, roll)]) for roll in (0.002, 0.01)])
    out["thr"] = f"{2 / 7 * Scene().amplitude * Scene().omega ** 2 / GRAVITY:.3f}"
    return out


def _lone(engine: str = "dem") -> dict:
    n1 = csv("floor/n1.csv").query("engine == @engine and mu_roll == 0").set_index(["mu_floor", "start"])
    runs = csv("floor/runs.csv").query("engine == @engine and n == 1")
    scene = Scene(n=1)
    gap = (scene.dish_radius - scene.disk_radius - runs.com_radius).abs().max()
    out = {"gap": f"{math.ceil(gap * 1000) / 1000:.3f}", "omega": f"{scene.omega:.2f}",
           "w0": f"{n1.loc[(0.0, 'crystal'), 'omega_wall']:.2f}"}
    rolling = runs[(runs.start == "crystal") & (runs.mu_floor >= 0.1)]
    assert (rolling.phase_lag.abs() > 2.9).all()  # "opposite the inertial force", every seed
    out |= {"wlo": f"{rolling.omega_wall.min():.2f}", "whi": f"{rolling.omega_wall.max():.2f}",
            "lag": f"{np.pi - rolling.phase_lag.abs().min():.2f}"}
    slid = runs[(runs.start == "crystal") & (runs.mu_floor == 0.05)].sort_values("seed")
    out["w005"] = listing([f"{w:.2f}" for w in slid.omega_wall])
    locked = runs[runs.start == "locked"]
    assert set(locked.mu_floor) == set(MUS)
    out |= {"llo": f"{locked.omega_wall.min():.2f}", "lhi": f"{locked.omega_wall.max():.2f}",
            "llag": f"{locked.phase_lag.abs().max():.2f}"}
    return out


def _mj() -> dict:
    """MuJoCo's cells of the floor study and its own floor study (studies/results/mujoco_floor)."""
    s = summary("mujoco")
    own = csv("mujoco_floor/summary.csv").set_index("setting")
    curves = csv("mujoco_floor/curves.csv").set_index(["setting", "n"])
    out = {}
    for m in s.index.get_level_values(0):
        k = f"{m:g}".replace(".", "")
        r = s.loc[(m, 0.0)]
        out |= {f"m26_{k}": pm(r, 26), f"m37_{k}": pm(r, 37), f"m10_{k}": pm(r, 10), f"mnc_{k}": nc(r)}
    for name in ("mu0", "mu0.03", "mu0.1", "mu0.5"):
        k = name[2:].replace(".", "")
        out |= {f"onc_{k}": ci(own.loc[name]),
                **{f"o{n}_{k}": f"{num(curves.loc[(name, n), 'f'], '+.2f')} ± {curves.loc[(name, n), 'err']:.2f}"
                   for n in (10, 26, 37)}}
    assert set(own.loc[["mu0", "mu0.03", "mu0.1", "mu0.5"], "seeds"]) == {4}
    return out


def _n_text(ns: list[int]) -> str:
    """The N a cell ran at, as the page says it: "every N of the pass" or "N = 20–37 only"."""
    preset = json.loads((RESULTS / "floor" / "settings.json").read_text())["n"]
    if set(ns) >= set(preset) - {1}:
        return "every N of the pass"
    return f"N = {min(ns)}–{max(ns)} only" if ns == [n for n in preset if min(ns) <= n <= max(ns)] else \
        "N = " + listing([str(n) for n in ns]) + " only"


def _mj02() -> dict:
    """MuJoCo's mu0.2 cell and its verdict."""
    t = plane_table([RESULTS / "floor"]).query("engine == 'mujoco' and mu_floor == 0.2 and mu_roll == 0")
    r = t.iloc[0]
    runs = csv("floor/runs.csv").query("engine == 'mujoco' and cell == 'mu0.2' and n > 1")
    assert runs.seed.nunique() == 2
    d = summary("dem").loc[(0.2, 0.0)]
    assert r.verdict == "experiment" and d.f_26 + 2 * d.f_26_err < 0  # where the page says the models part
    return {"m26": pm(r, 26), "m37": pm(r, 37), "mnc": nc(r), "verdict": r.verdict,
            "nrange": _n_text(sorted(runs.n.unique()))}


def _mj_low() -> dict:
    """MuJoCo's cells at mu_floor 0, 0.05 and 0.1 of the floor study, with their verdicts and N run."""
    t = plane_table([RESULTS / "floor"]).query("engine == 'mujoco' and mu_roll == 0").set_index("mu_floor")
    runs = csv("floor/runs.csv").query("engine == 'mujoco' and n > 1")
    out = {}
    for m in (0.0, 0.05, 0.1):
        k = f"{m:g}".replace(".", "")
        r = t.loc[m]
        out |= {f"nc_{k}": nc(r), f"f26_{k}": pm(r, 26), f"f37_{k}": pm(r, 37), f"v_{k}": r.verdict}
    ns = {tuple(sorted(g.n.unique())) for _, g in runs[runs.mu_floor < 0.15].groupby("mu_floor")}
    assert len(ns) == 1  # the three cells ran at the same N
    out["nrange"] = _n_text(sorted(runs[runs.mu_floor == 0.0].n.unique()))
    return out


def _own_verdicts() -> dict:
    """MuJoCo's own floor study judged as the floor study's cells are (studies.floor_plane.verdict)."""
    from studies.floor_plane import verdict

    own = csv("mujoco_floor/summary.csv").set_index("setting")
    curves = csv("mujoco_floor/curves.csv").set_index(["setting", "n"])
    out = {}
    for name in ("mu0", "mu0.03", "mu0.1", "mu0.5"):
        row = {**own.loc[name][["N_c", "ci_low", "ci_high"]].to_dict(),
               **{f"f_{n}": curves.loc[(name, n), "f"] for n in (26, 37)},
               **{f"f_{n}_err": curves.loc[(name, n), "err"] for n in (26, 37)}}
        out[f"v_{name[2:].replace('.', '')}"] = verdict(row)
    return out


def _spring() -> dict:
    """The Cundall-Strack law's cells (dem-spring) on the friction axis and with rolling resistance, beside the
    planar dem-spring of the main study (studies/results/full/nc_dem-spring.csv)."""
    s = summary("dem-spring")
    axis = [s.loc[(m, 0.0)] for m in MUS]
    # every N of the pass, 2 seeds (4 at N = 26-37 at mu_floor 0.1 and 0.15: the fifth pass, near the crossings)
    assert set(s.seeds) <= {2, 4} and all(r.runs in (16, 26) for r in axis)
    out = {f"p{n}": listing([pm(r, n) for r in axis]) for n in (10, 26, 37)}
    for m in (0.0, 0.05, 0.1, 0.5):
        out[f"nc{key(m)}"] = ci(s.loc[(m, 0.0)])
    r = s.loc[(0.2, 0.0)]  # no crossing: f <= 0 already at N = 10, and N = 26 within 2 errors of 0
    assert pd.isna(r.N_c) and r.f_at_n_min <= 0 and r.n_min == 10 and abs(r.f_26) < 2 * r.f_26_err
    out["boot05"] = f"{100 * s.loc[(0.5, 0.0)].boot_no_crossing:.0f}"
    full = csv("full/nc_dem-spring.csv").query("observable == 'f'").iloc[0]
    out["ncp"] = ci(full)
    for m in (0.1, 0.5):
        rolls = [s.loc[(m, roll)] for roll in (0.002, 0.01)]
        out[f"r26_{key(m)}"] = listing([pm(x, 26) for x in rolls])
        out[f"r37_{key(m)}"] = listing([pm(x, 37) for x in rolls])
    out["rnc_01"] = listing([ci(s.loc[(0.1, roll)]) for roll in (0.002, 0.01)])
    r = s.loc[(0.5, 0.002)]  # no crossing: f <= 0 already at N = 10
    assert pd.isna(r.N_c) and r.f_at_n_min <= 0 and r.n_min == 10
    r = s.loc[(0.5, 0.01)]
    out |= {"rnc_05": ci(r), "rboot_05": f"{100 * r.boot_no_crossing:.0f}"}
    r = s.loc[(0.5, 0.0)]  # its crossing rests on f(10) within 2 errors of 0
    assert r.f_10 < 2 * r.f_10_err
    return out


def _spring_lone() -> dict:
    """The Cundall-Strack law's lone sphere (runs.csv, N = 1): at the wall but for one seed at mu_floor 0.05."""
    runs = csv("floor/runs.csv").query("engine == 'dem-spring' and n == 1")
    assert len(runs) == 2 * 2 * len(MUS)
    scene = Scene(n=1)
    gap = scene.dish_radius - scene.disk_radius - runs.com_radius
    off = runs[gap.abs() > 0.001]
    assert len(off) == 1 and off.mu_floor.iloc[0] == 0.05 and off.start.iloc[0] == "crystal"
    slid = runs[(runs.start == "crystal") & (runs.mu_floor == 0.05)].sort_values("seed")
    rolling = runs[(runs.start == "crystal") & (runs.mu_floor >= 0.1)]
    assert (rolling.phase_lag.abs() > 2.9).all()
    locked = runs[runs.start == "locked"]
    w0 = runs[(runs.start == "crystal") & (runs.mu_floor == 0.0)].omega_wall
    return {"gap": f"{math.ceil(gap.drop(off.index).abs().max() * 1000) / 1000:.3f}",
            "off": f"{gap[off.index].iloc[0]:.3f}", "woff": f"{off.omega_wall.iloc[0]:.2f}",
            "w005": listing([f"{w:.2f}" for w in slid.omega_wall]), "w0": listing([f"{w:.2f}" for w in w0]),
            "wlo": f"{rolling.omega_wall.min():.2f}", "whi": f"{rolling.omega_wall.max():.2f}",
            "lag": f"{np.pi - rolling.phase_lag.abs().min():.2f}", "llo": f"{locked.omega_wall.min():.2f}",
            "lhi": f"{locked.omega_wall.max():.2f}", "llag": f"{locked.phase_lag.abs().max():.2f}"}


SENTENCES: list[Claim] = [
    ("floor restitution {e_dem}); rolling resistance", _e_dem),
    ("Without rolling resistance f(10) = {d10} rad/s and f(26) = {d26} rad/s at μ_floor = 0, 0.05, 0.1, 0.2 and "
     "0.5, while the dense pack counter-rotates faster on the rolling floor than on the frictionless one (not step "
     "by step on the full grid, its section above): f(37) = {d37} rad/s", _dem),
    ("N_c = {nc0} on the frictionless floor (planar disks in the main study: {ncp}), {nc005} at μ_floor = 0.05 "
     "and {nc01} at 0.1", _dem),
    ("At μ_floor = 0.1, μ_roll = 0.002 and 0.01 give N_c = {rnc} and f(26) = {r26_01} rad/s; at 0.5, f(26) = "
     "{r26_05} rad/s", _dem),
    ("f(37) = {r37_01} rad/s at μ_floor = 0.1 and {r37_05} at 0.5", _dem),
    ("the rolling threshold (2/7) A ω²/g = {thr}", _dem),
    ("the lone sphere sits at the wall from both starts at every μ_floor (its mean distance from the dish centre "
     "within {gap} cm of R − r)", _lone),
    ("From the placement start it goes round with the drive on the frictionless floor (Ω_wall = {w0} rad/s, ω = "
     "{omega} rad/s); at μ_floor ≥ 0.1 it ends opposite the inertial force, Ω_wall = {wlo}–{whi} rad/s (phase lag "
     "within {lag} rad of ±π, every seed); at 0.05 its two seeds end at {w005} rad/s. The start locked to the "
     "drive stays locked at every μ_floor (Ω_wall = {llo}–{lhi} rad/s, phase lag within {llag} rad of 0)", _lone),
    ("At μ_floor = 0.5 MuJoCo's floor counter-rotates at N = 26 as well: f(26) = {m26_05} and f(37) = {m37_05} "
     "rad/s, N_c = {mnc_05}, while its loose pack still co-rotates, f(10) = {m10_05} rad/s", _mj),
    ("At μ_floor = 0.2 ({nrange}) MuJoCo gives f(26) = {m26} and f(37) = {m37} rad/s, N_c = {mnc}: "
     "\"{verdict}\"", _mj02),
    ("At μ_floor = 0, 0.05 and 0.1 ({nrange}) MuJoCo reverses at N_c = {nc_0}, {nc_005} and {nc_01}, with f(26) = "
     "{f26_0}, {f26_005} and {f26_01} and f(37) = {f37_0}, {f37_005} and {f37_01} rad/s: {v_0}, {v_005} and "
     "{v_01}", _mj_low),
    ("MuJoCo's lone sphere does the same (`n1.csv`, 2 seeds): at the wall from both starts (within {gap} cm of "
     "R − r), going round with the drive on the frictionless floor (Ω_wall = {w0} rad/s) and opposite the inertial "
     "force at μ_floor ≥ 0.1 (Ω_wall = {wlo}–{whi} rad/s, phase lag within {lag} rad of ±π, every seed); at 0.05 "
     "its two seeds end at {w005} rad/s; the locked start stays locked at every μ_floor (Ω_wall = {llo}–{lhi} "
     "rad/s, phase lag within {llag} rad of 0)", lambda: _lone("mujoco")),
    ("its own floor study gives f(26) = {o26_05} and f(37) = {o37_05} rad/s there, N_c = {onc_05}", _mj),
    ("own floor study, at its other dt and run length, reverses at N_c = {onc_0}, {onc_003} and {onc_01} at "
     "μ_floor = 0, 0.03 and 0.1, with "
     "f(26) = {o26_0}, {o26_003} and {o26_01} rad/s", _mj),
    ("judged as the cells above: {v_0}, {v_003}, {v_01} and {v_05} at μ_floor = 0, 0.03, 0.1 and 0.5",
     _own_verdicts),
    ("The Cundall–Strack law on the same floor gives f(10) = {p10}, f(26) = {p26} and f(37) = {p37} rad/s at "
     "μ_floor = 0, 0.05, 0.1, 0.2 and 0.5", _spring),
    ("It reverses at N_c = {nc0} on the frictionless floor (planar `dem-spring` disks in the main study: {ncp}), "
     "{nc005} at μ_floor = 0.05 and {nc01} at 0.1", _spring),
    ("at 0.5 N_c = {nc05}, below N = 26 ({boot05} % of the bootstrap replicas without a crossing", _spring),
    ("With rolling resistance, at μ_floor = 0.1 μ_roll = 0.002 and 0.01 give N_c = {rnc_01} and f(26) = {r26_01} "
     "rad/s, f(37) = {r37_01}; at 0.5 μ_roll = 0.002 has no + to − crossing (f ≤ 0 from N = 10) and 0.01 gives "
     "N_c = {rnc_05} ({rboot_05} % of the replicas without one), f(26) = {r26_05} and f(37) = {r37_05} rad/s",
     _spring),
    ("Its lone sphere (`n1.csv`, `runs.csv`) sits at the wall (within {gap} cm of R − r) from both starts at every "
     "μ_floor but in one run: at μ_floor = 0.05 one seed of the placement start ends {off} cm inside the wall at "
     "Ω_wall = {woff} rad/s (the two seeds: {w005} rad/s)", _spring_lone),
    ("From the placement start it goes round with the drive on the frictionless floor (Ω_wall = {w0} rad/s) and "
     "opposite the inertial force at μ_floor ≥ 0.1 (Ω_wall = {wlo}–{whi} rad/s, phase lag within {lag} rad of ±π, "
     "every seed); the locked start stays locked at every μ_floor (Ω_wall = {llo}–{lhi} rad/s, phase lag within "
     "{llag} rad of 0)", _spring_lone),
]


def test_the_soft_floor_counter_rotates_faster_with_more_floor_friction():
    """What beyond.md says of the soft engine's dense pack: f(37) falls with mu_floor (no rolling resistance)."""
    every = summary("dem").xs(0.0, level="mu_roll").sort_index()
    s = every.loc[list(MUS)]  # the grid's cells: the claim's
    assert (np.diff(s.f_37.to_numpy()) <= 0.01).all() and s.f_37.iloc[-1] + 2 * s.f_37_err.iloc[-1] < s.f_37.iloc[0]
    # the cells off the grid (0.125-0.175) step up by at most 2 combined errors of neighbouring cells: no contrary trend
    f, e = every.f_37.to_numpy(), every.f_37_err.to_numpy()
    assert (np.diff(f) <= 2 * np.hypot(e[:-1], e[1:])).all()


@pytest.mark.parametrize("phrase, compute", SENTENCES, ids=[p[:40] for p, _ in SENTENCES])
def test_the_page_quotes_the_tables(phrase, compute):
    assert_on_page(phrase, compute)

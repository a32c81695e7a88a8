"""The floor results page (docs/results/floor.md) and the README's measured sensitivities, recomputed from the
committed tables: the floor study's summary.csv (itself recomputed from runs.csv by
tests/docs/test_docs_floor_study.py), n1.csv and runs.csv, and those of every sibling floor folder
(studies/results/floor_*, e.g. floor_bullet) that holds rows; studies/results/spring_dt, bench/mujoco,
mujoco_friction and full for the README sentence."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from reference_dem import Scene
from reference_dem.dem.floor_config import GRAVITY
from studies.floor_plane import model_folders, plane_table
from tests.docs.readme_tables import RESULTS, csv, num
from tests.docs.test_readme_numbers import readme

PAGE = RESULTS.parent.parent / "docs" / "results" / "floor.md"


def _page() -> str:
    return " ".join(PAGE.read_text().split())


def test_readme_quotes_the_measured_sensitivities():
    dt = csv("spring_dt/dt_convergence.csv").query("observable == 'f'")
    assert sorted(dt.n) == [20, 33, 37] and set(dt.dt_a) == {2e-5}
    wp = csv("bench/mujoco/bench_mujoco_dt.csv").query("engine == 'mujoco'")
    assert sorted(wp.n.unique()) == [26, 37] and wp.dt.min() == 5e-5 and wp.dt.max() == 3e-4
    full = csv("full/runs.csv").query("status == 'ok' and engine == 'dem'").groupby("n").f.mean()
    slope = full.loc[32] - full.loc[33]
    shift = max(dt["diff"].abs().max(), wp.f_minus_ref.abs().max()) / slope
    scan = csv("mujoco_friction/summary.csv").set_index("friction_damping")
    text = (f"moves f near the reversal by at most {dt['diff'].abs().max():.3f} rad/s in `dem-spring` (dt/2.5 at "
            f"N = 20, 33, 37; `studies/results/spring_dt/`) and by at most {wp.f_minus_ref.abs().max():.2f} rad/s in "
            f"`mujoco` (dt = 5·10⁻⁵ to 3·10⁻⁴ s at N = 26, 37; `studies/results/bench/mujoco/bench_mujoco_dt.md`), "
            f"where f falls by {slope:.2f} rad/s per disk (`dem`, N = 32 to 33): up to {shift:.1f} disks of N_c. "
            f"MuJoCo's friction regularisation moves more: the damping of its friction rows moves its N_c from "
            f"{scan.loc['default (= normal b)', 'N_c']:.1f} to {scan.loc['300', 'N_c']:.1f} (300 s⁻¹) or "
            f"{scan.loc['3000', 'N_c']:.1f} (3000 s⁻¹)")
    assert " ".join(text.split()) in readme(), f"README should say: {text!r}"


# ---- the page's table: one row per (model, cell), formatted from the summary rows -------------------------------

HEADER = ("| model (folder) | μ_floor | μ_roll | N_c [95 % interval] | f(10) [rad/s] | f(26) [rad/s] | f(37) [rad/s] | "
          "against the experiment |")


def _pm(r: pd.Series, n: int) -> str:
    v, e = r[f"f_{n}"], r[f"f_{n}_err"]
    return "—" if pd.isna(v) else f"{num(v, '+.2f')} ± {e:.2f}"


def _nc(r: pd.Series) -> str:
    if not pd.isna(r["N_c"]):
        return f"{r['N_c']:.1f} [{r['ci_low']:.1f}, {r['ci_high']:.1f}]"
    if r["f_at_n_min"] <= 0:
        return f"none: f ≤ 0 from N = {r['n_min']:g}"
    return f"none: f > 0 up to N = {r['n_max']:g}"


def table_rows() -> list[str]:
    """The page's table rows, from the summary rows of the floor folder and its siblings (studies.floor_plane)."""
    t = plane_table(model_folders(RESULTS / "floor"))
    t = t.sort_values(["folder", "engine", "mu_roll", "mu_floor"], kind="stable")
    return [f"| `{r.engine}` ({r.folder}/) | {r.mu_floor:g} | {r.mu_roll:g} | {_nc(r)} | {_pm(r, 10)} | "
            f"{_pm(r, 26)} | {_pm(r, 37)} | {r.verdict} |" for _, r in t.iterrows()]


def test_the_page_tables_every_model_and_cell():
    page = _page()
    assert HEADER in page
    missing = [row for row in table_rows() if " ".join(row.split()) not in page]
    assert not missing, f"docs/results/floor.md should have the rows {missing}"


# ---- the page's sentences: templates with {fields} recomputed from the tables ------------------------------------

MUS = (0.0, 0.05, 0.1, 0.2, 0.5)


def _summary(engine: str) -> pd.DataFrame:
    return csv("floor/summary.csv").query("engine == @engine").set_index(["mu_floor", "mu_roll"])


def _list(values: list[str]) -> str:
    return ", ".join(values[:-1]) + f" and {values[-1]}"


def _ci(r: pd.Series) -> str:
    return f"{r['N_c']:.1f} [{r['ci_low']:.1f}, {r['ci_high']:.1f}]"


def _dem() -> dict:
    s = _summary("dem")
    assert set(s.seeds) == {2}
    out = {f"d{n}": _list([_pm(s.loc[(m, 0.0)], n) for m in MUS]) for n in (10, 26, 37)}
    for m in (0.0, 0.05, 0.1):
        out[f"nc{m:g}".replace(".", "")] = _ci(s.loc[(m, 0.0)])
    for m in (0.2, 0.5):  # no crossing: f <= 0 already at the smallest N run
        r = s.loc[(m, 0.0)]
        assert pd.isna(r.N_c) and r.f_at_n_min <= 0 and r.n_min == 10
    full = csv("full/nc_dem.csv").query("observable == 'f'").iloc[0]
    out["ncp"] = _ci(full)
    for m in (0.1, 0.5):
        k = f"{m:g}".replace(".", "")
        out[f"r26_{k}"] = _list([_pm(s.loc[(m, roll)], 26) for roll in (0.002, 0.01)])
        out[f"r37_{k}"] = _list([_pm(s.loc[(m, roll)], 37) for roll in (0.002, 0.01)])
    out["rnc"] = _list([_ci(s.loc[(0.1, roll)]) for roll in (0.002, 0.01)])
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
    out["w005"] = _list([f"{w:.2f}" for w in slid.omega_wall])
    locked = runs[runs.start == "locked"]
    assert set(locked.mu_floor) == set(MUS)
    out |= {"llo": f"{locked.omega_wall.min():.2f}", "lhi": f"{locked.omega_wall.max():.2f}",
            "llag": f"{locked.phase_lag.abs().max():.2f}"}
    return out


def _bounce() -> dict:
    b = csv("dem_floor_bounce/summary.csv").set_index("mu_floor")
    s = _summary("dem")
    zeta = json.loads((RESULTS / "dem_floor_bounce" / "settings.json").read_text())["configs"]["dem"][
        "floor_damping_ratio"]
    e = math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
    air = pd.read_json(RESULTS / "dem_floor_bounce" / "airborne.jsonl", lines=True).set_index(
        ["floor_damping_ratio", "n"])
    mj = csv("mujoco_floor_sensitivity/airborne.csv").query("setting == 'default' and mu_floor == 0.5").set_index("n")
    return {"zeta": f"{zeta:g}", "e": f"{e:.3f}",
            **{f"b{n}_{k}": _pm(b.loc[m], n) for n in (26, 37) for k, m in (("01", 0.1), ("05", 0.5))},
            **{f"s{n}_{k}": _pm(s.loc[(m, 0.0)], n) for n in (26, 37) for k, m in (("01", 0.1), ("05", 0.5))},
            **{f"a{n}_{z}": f"{100 * air.loc[(zeta_, n), 'airborne_fraction']:.0f}" for n in (26, 37)
               for z, zeta_ in (("d", 0.9), ("b", zeta))},
            **{f"m{n}": f"{100 * mj.loc[n, 'airborne_fraction']:.0f}" for n in (26, 37)}}


def _e_dem() -> dict:
    from reference_dem import DemConfig

    z = DemConfig().floor_damping_ratio
    return {"e_dem": num(math.exp(-math.pi * z / math.sqrt(1 - z * z)), ".1e").replace("e−03", "·10⁻³")}


def _mj() -> dict:
    """MuJoCo's cells of the floor study and its own floor study (studies/results/mujoco_floor)."""
    s = _summary("mujoco")
    own = csv("mujoco_floor/summary.csv").set_index("setting")
    curves = csv("mujoco_floor/curves.csv").set_index(["setting", "n"])
    out = {}
    for m in s.index.get_level_values(0):
        k = f"{m:g}".replace(".", "")
        r = s.loc[(m, 0.0)]
        out |= {f"m26_{k}": _pm(r, 26), f"m37_{k}": _pm(r, 37), f"m10_{k}": _pm(r, 10), f"mnc_{k}": _nc(r)}
    for name in ("mu0", "mu0.03", "mu0.1", "mu0.5"):
        k = name[2:].replace(".", "")
        out |= {f"onc_{k}": _ci(own.loc[name]),
                **{f"o{n}_{k}": f"{num(curves.loc[(name, n), 'f'], '+.2f')} ± {curves.loc[(name, n), 'err']:.2f}"
                   for n in (10, 26, 37)}}
    assert set(own.loc[["mu0", "mu0.03", "mu0.1", "mu0.5"], "seeds"]) == {4}
    return out


def _sens() -> dict:
    """MuJoCo's floor-contact scan at mu_floor 0.5, N = 26 (studies/results/mujoco_floor_sensitivity)."""
    t = csv("mujoco_floor_sensitivity/summary.csv").query("mu_floor == 0.5 and n == 26").set_index("setting")
    order = t.loc[["damping x3", "default", "damping x0.3"]]
    assert order.airborne_fraction.is_monotonic_increasing and order.f.is_monotonic_increasing
    soft = t.loc["stiffness x0.1"]  # fewer spheres off the floor than damping x3, yet f(26) near the default's
    assert soft.airborne_fraction < order.airborne_fraction.iloc[0] and soft.f > order.f.iloc[0]
    return {f"{k}{i}": v for i, (_, r) in enumerate(order.iterrows())
            for k, v in (("air", f"{100 * r.airborne_fraction:.0f}"), ("f", num(r.f, "+.2f")))} | {
        "airs": f"{100 * soft.airborne_fraction:.0f}", "fs": num(soft.f, "+.2f")}


def _n_text(ns: list[int]) -> str:
    """The N a cell ran at, as the page says it: "every N of the pass" or "N = 20–37 only"."""
    preset = json.loads((RESULTS / "floor" / "settings.json").read_text())["n"]
    if set(ns) >= set(preset) - {1}:
        return "every N of the pass"
    return f"N = {min(ns)}–{max(ns)} only" if ns == [n for n in preset if min(ns) <= n <= max(ns)] else \
        "N = " + _list([str(n) for n in ns]) + " only"


def _mj02() -> dict:
    """MuJoCo's mu0.2 cell and its verdict."""
    t = plane_table([RESULTS / "floor"]).query("engine == 'mujoco' and mu_floor == 0.2 and mu_roll == 0")
    r = t.iloc[0]
    runs = csv("floor/runs.csv").query("engine == 'mujoco' and cell == 'mu0.2' and n > 1")
    assert runs.seed.nunique() == 2
    d = _summary("dem").loc[(0.2, 0.0)]
    assert r.verdict == "experiment" and d.f_26 + 2 * d.f_26_err < 0  # where the page says the models part
    return {"m26": _pm(r, 26), "m37": _pm(r, 37), "mnc": _nc(r), "verdict": r.verdict,
            "nrange": _n_text(sorted(runs.n.unique()))}


def _mj_low() -> dict:
    """MuJoCo's cells at mu_floor 0, 0.05 and 0.1 of the floor study, with their verdicts and N run."""
    t = plane_table([RESULTS / "floor"]).query("engine == 'mujoco' and mu_roll == 0").set_index("mu_floor")
    runs = csv("floor/runs.csv").query("engine == 'mujoco' and n > 1")
    out = {}
    for m in (0.0, 0.05, 0.1):
        k = f"{m:g}".replace(".", "")
        r = t.loc[m]
        out |= {f"nc_{k}": _nc(r), f"f26_{k}": _pm(r, 26), f"f37_{k}": _pm(r, 37), f"v_{k}": r.verdict}
    ns = {tuple(sorted(g.n.unique())) for _, g in runs[runs.mu_floor < 0.15].groupby("mu_floor")}
    assert len(ns) == 1  # the three cells ran at the same N
    out["nrange"] = _n_text(sorted(runs[runs.mu_floor == 0.0].n.unique()))
    return out


def _sibling(folder: str, engine: str = "mujoco") -> pd.Series:
    t = csv(f"{folder}/summary.csv").query("engine == @engine and mu_floor == 0.2 and mu_roll == 0")
    assert len(t) == 1 and t.seeds.iloc[0] == 2
    return t.iloc[0]


def _air(folder: str) -> pd.DataFrame:
    return csv(f"{folder}/airborne.csv").query("cell == 'mu0.2'").set_index("n")


def _controlled() -> dict:
    """The controlled tests at mu_floor = 0.2 (N = 26, 37): MuJoCo with impratio 10 and with floor damping 4000 1/s
    (sibling folders), the soft engine's Cundall-Strack law, and how often MuJoCo's spheres touch the floor."""
    m = _summary("mujoco").loc[(0.2, 0.0)]
    d = _summary("dem").loc[(0.2, 0.0)]
    p = _summary("dem-spring").loc[(0.2, 0.0)]
    imp, damp = _sibling("floor_mujoco_impratio10"), _sibling("floor_mujoco_floordamping4000")
    settings = json.loads((RESULTS / "floor_mujoco_floordamping4000" / "settings.json").read_text())["configs"]
    b_f, dt = settings["mujoco"]["floor_damping"], settings["mujoco"]["dt"]
    ip = json.loads((RESULTS / "floor_mujoco_impratio10" / "settings.json").read_text())["configs"]["mujoco"]
    assert ip["impratio"] == 10 and ip["floor_damping"] is None and settings["mujoco"]["impratio"] == 1
    b0 = csv("floor/airborne.csv").config.map(json.loads)  # the default floor's damping is fitted at run time
    assert all(c["floor_damping"] is None for c in b0)
    # within 2 errors: impratio does not move f; the floor damping and the spring law do
    assert abs(imp.f_26 - m.f_26) < 2 * math.hypot(imp.f_26_err, m.f_26_err)
    assert damp.f_26 + 2 * damp.f_26_err < m.f_26 - 2 * m.f_26_err and damp.f_26 - 2 * damp.f_26_err > 0
    assert p.f_26 - 2 * p.f_26_err > d.f_26 and abs(p.f_26) < 2 * p.f_26_err
    air = {k: _air(f) for k, f in (("", "floor"), ("h", "floor_mujoco_floordamping4000"),
                                   ("i", "floor_mujoco_impratio10"))}
    return {"i26": _pm(imp, 26), "i37": _pm(imp, 37), "m26": _pm(m, 26), "m37": _pm(m, 37),
            "h26": _pm(damp, 26), "h37": _pm(damp, 37), "bf": f"{b_f:g}", "bdt": f"{b_f * dt:.1f}",
            "hshift": f"{m.f_26 - damp.f_26:.2f}", "p26": _pm(p, 26), "p37": _pm(p, 37), "v26": _pm(d, 26),
            "v37": _pm(d, 37), "pshift": f"{p.f_26 - d.f_26:.2f}", "gap": f"{m.f_26 - d.f_26:.2f}",
            **{f"{k}a{n}": f"{100 * a.loc[n, 'airborne_fraction']:.0f}" for k, a in air.items() for n in (26, 37)},
            "hmean": _sci(air[""].loc[26, "mean_height"]), "hp99": f"{air[''].loc[26, 'height_p99']:.3f}"}


def _experiment_cells() -> dict:
    """Per model of the floor folder and floor_bullet (no rolling resistance): the mu_floor whose verdict is
    "experiment"."""
    t = plane_table([RESULTS / "floor", RESULTS / "floor_bullet"]).query("mu_roll == 0 and verdict == 'experiment'")
    mus = {e: [f"{m:g}" for m in sorted(t[t.engine == e].mu_floor)] for e in ("dem", "bullet", "mujoco")}
    assert all(mus.values())
    return {e: _list(m) if len(m) > 1 else m[0] for e, m in mus.items()}


def _bullet() -> dict:
    """Bullet's floor cells (studies/results/floor_bullet) beside the soft engine's."""
    bt = csv("floor_bullet/summary.csv").set_index(["mu_floor", "mu_roll"])
    d = _summary("dem")
    assert set(bt.index) >= {(0.0, 0.0), (0.1, 0.0), (0.5, 0.0)}
    out = {f"b26_{k}": _pm(bt.loc[(m, 0.0)], 26) for k, m in (("0", 0.0), ("01", 0.1), ("05", 0.5))}
    out |= {f"d26_{k}": _pm(d.loc[(m, 0.0)], 26) for k, m in (("0", 0.0), ("01", 0.1), ("05", 0.5))}
    out |= {"bnc01": _ci(bt.loc[(0.1, 0.0)]), "dnc01": _ci(d.loc[(0.1, 0.0)]), "bnc0": _ci(bt.loc[(0.0, 0.0)]),
            "dnc0": _ci(d.loc[(0.0, 0.0)])}
    return out


def _spring() -> dict:
    r = _summary("dem-spring").loc[(0.5, 0.0)]
    d = _summary("dem").loc[(0.5, 0.0)]
    return {"p26": _pm(r, 26), "p37": _pm(r, 37), "p10": _pm(r, 10), "v26": _pm(d, 26), "v37": _pm(d, 37),
            "v10": _pm(d, 10)}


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


def _sci(x: float) -> str:
    """2.0e-06 -> "2·10⁻⁶" (one significant digit, the page's notation)."""
    mant, exp = f"{x:.0e}".split("e")
    sup = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")
    return f"{mant}·10{str(int(exp)).translate(sup)}"


def _compare() -> dict:
    """The page's comparison of the models: the cells quoted side by side, recomputed."""
    d, m, b = _summary("dem"), _summary("mujoco"), csv("dem_floor_bounce/summary.csv").set_index("mu_floor")
    own = csv("mujoco_floor/summary.csv").set_index("setting")
    d05, m05 = d.loc[(0.5, 0.0)], m.loc[(0.5, 0.0)]
    ratio = m05.f_26 / d05.f_26
    assert 0.25 < ratio < 0.42  # "a third"
    scene = Scene(n=1)
    lone = [csv("floor/runs.csv").query("engine == 'dem' and n == 1 and start == 'crystal' and mu_floor in (0.1, 0.5)")]
    lone += [csv(f"mujoco_floor/{k}/runs.csv").query("n == 1") for k in ("mu0.1", "mu0.5")]
    w = pd.concat(lone).omega_wall
    assert (pd.concat(lone).com_radius > scene.dish_radius - scene.disk_radius - 0.01).all()
    air = pd.read_json(RESULTS / "dem_floor_bounce" / "airborne.jsonl", lines=True)
    pen = csv("mujoco_floor_sensitivity/runs.csv").query("setting == 'default'").resting_penetration
    assert pen.nunique() == 1 and air.resting_penetration.nunique() == 1
    return {"d_nc01": f"{d.loc[(0.1, 0.0)].N_c:.1f}", "o_nc01": f"{own.loc['mu0.1'].N_c:.1f}",
            "m_nc01": f"{m.loc[(0.1, 0.0)].N_c:.1f}", "m_nc0": f"{m.loc[(0.0, 0.0)].N_c:.1f}",
            "later": f"{m.loc[(0.0, 0.0)].N_c - d.loc[(0.0, 0.0)].N_c:.1f}",
            "o_nc0": f"{own.loc['mu0'].N_c:.1f}", "d_nc0": f"{d.loc[(0.0, 0.0)].N_c:.1f}",
            "wlo": f"{math.floor(w.min() * 10) / 10:.1f}", "whi": f"{math.ceil(w.max() * 10) / 10:.1f}",
            "m10": num(m05.f_10, "+.2f"), "d10": num(d05.f_10, "+.2f"), "m26": num(m05.f_26, "+.2f"),
            "d26": num(d05.f_26, "+.2f"), "m26e": _pm(m05, 26), "d26_02": _pm(d.loc[(0.2, 0.0)], 26),
            "mjp": f"{csv('full/nc_mujoco.csv').query('observable == ' + repr('f')).N_c.iloc[0]:.1f}",
            "shift": f"{b.loc[0.5].f_26 - d05.f_26:.1f}", "gap": f"{m05.f_26 - d05.f_26:.1f}",
            "mjpen": _sci(pen.iloc[0]), "dpen": _sci(air.resting_penetration.iloc[0])}


SENTENCES = [
    ("floor restitution {e_dem}); rolling resistance", _e_dem),
    ("Without rolling resistance f(10) = {d10} rad/s and f(26) = {d26} rad/s at μ_floor = 0, 0.05, 0.1, 0.2 and "
     "0.5, while the dense pack counter-rotates the faster the more floor friction: f(37) = {d37} rad/s", _dem),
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
    ("the floor's damping ratio {zeta} (restitution {e})", _bounce),
    ("f(26) = {b26_01} and {b26_05} rad/s at μ_floor = 0.1 and 0.5 (default floor: {s26_01} and {s26_05}), f(37) = "
     "{b37_01} and {b37_05} (default: {s37_01} and {s37_05})", _bounce),
    ("{a26_d} % and {a37_d} % of the sphere-steps without a floor contact at N = 26 and 37 (μ_floor = 0.5), "
     "{a26_b} % and {a37_b} % on the bouncier floor, against {m26} % and {m37} % in MuJoCo", _bounce),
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
    ("`impratio` = 10 (`studies/results/floor_mujoco_impratio10/`) f(26) = {i26} and f(37) = {i37} rad/s, "
     "against {m26} and {m37} at MuJoCo's default impratio 1", _controlled),
    ("The floor contact's damping raised to b_f = {bf} s⁻¹ (b_f dt = {bdt}; "
     "`studies/results/floor_mujoco_floordamping4000/`) gives f(26) = {h26} and f(37) = {h37} rad/s: {hshift} "
     "rad/s towards the soft engine, still co-rotating", _controlled),
    ("the Cundall–Strack law (`dem-spring`) at μ_floor = 0.2 gives f(26) = {p26} and f(37) = {p37} rad/s against "
     "{v26} and {v37} for the viscous law: {pshift} rad/s towards MuJoCo", _controlled),
    ("of the gap of {gap} rad/s at N = 26", _controlled),
    ("{a26} % and {a37} % of the sphere-samples without a floor contact at N = 26 and 37 on the default floor, "
     "{ha26} % and {ha37} % with b_f = {bf} s⁻¹, {ia26} % and {ia37} % with impratio 10; the mean height above "
     "touching is {hmean} cm (99th percentile {hp99} cm) at N = 26", _controlled),
    ("its own floor study gives f(26) = {o26_05} and f(37) = {o37_05} rad/s there, N_c = {onc_05}", _mj),
    ("own floor study, at its other dt and run length, reverses at N_c = {onc_0}, {onc_003} and {onc_01} at "
     "μ_floor = 0, 0.03 and 0.1, with "
     "f(26) = {o26_0}, {o26_003} and {o26_01} rad/s", _mj),
    ("judged as the cells above: {v_0}, {v_003}, {v_01} and {v_05} at μ_floor = 0, 0.03, 0.1 and 0.5",
     _own_verdicts),
    ("f(26) = {b26_0}, {b26_01} and {b26_05} rad/s at μ_floor = 0, 0.1 and 0.5 against the soft engine's {d26_0}, "
     "{d26_01} and {d26_05}, N_c = {bnc0} and {bnc01} at 0 and 0.1 against {dnc0} and {dnc01}", _bullet),
    ("the Cundall–Strack law at μ_floor = 0.5 gives f(26) = {p26} rad/s against {v26} for the viscous law, and "
     "f(37) = {p37} against {v37}", _spring),
    ("(μ_floor = 0.1: soft engine N_c = {d_nc01}, MuJoCo {m_nc01}, MuJoCo's own study {o_nc01})", _compare),
    ("going round at Ω_wall ≈ {wlo}–{whi} rad/s opposite the inertial force at μ_floor = 0.1 and 0.5 in both models",
     _compare),
    ("(f(10) = {m10} against {d10} rad/s for the soft engine) and its N = 26 counter-rotates at a third of the soft "
     "engine's rate ({m26} against {d26} rad/s)", _compare),
    ("(its planar N_c is {mjp} in the main study", _compare),
    ("on the frictionless floor MuJoCo reverses at N_c = {m_nc0} against the soft engine's {d_nc0}, {later} spheres "
     "later", _compare),
    ("That moves the soft engine's N = 26 by {shift} rad/s towards MuJoCo's, against a gap of {gap}", _compare),
    ("the soft engine at μ_floor = 0.2 gives f(26) = {d26_02} rad/s, near MuJoCo's {m26e} at 0.5", _compare),
    ("(resting penetration {mjpen} cm against the soft floor's {dpen} cm)", _compare),
    ("its counterpart is the frictionless floor (soft engine N_c = {d_nc0})", _compare),
    ("At μ_floor = 0.2 MuJoCo still gives the experiment's picture (f(26) = {m26} rad/s) where the soft engine's "
     "N = 26 already counter-rotates ({d26})", lambda: _mj02() | {"d26": _pm(_summary("dem").loc[(0.2, 0.0)], 26)}),
    ("With N_c near 32 as well (the verdict \"experiment\"): the soft engine at μ_floor = {dem}, Bullet at {bullet}, "
     "MuJoCo at {mujoco}", _experiment_cells),
    ("MuJoCo's loose pack co-rotates at every μ_floor, f(10) = {m10} rad/s at μ_floor = 0, 0.05, 0.1, 0.2 and 0.5, "
     "against the soft engine's {d10}", lambda: {
         "m10": _list([_pm(_summary("mujoco").loc[(m, 0.0)], 10) for m in MUS]),
         "d10": _list([_pm(_summary("dem").loc[(m, 0.0)], 10) for m in MUS])}),
    ("one model (MuJoCo, μ_floor = 0.2: N_c = {nc}) gives the experiment's picture",
     lambda: {"nc": f"{_summary('mujoco').loc[(0.2, 0.0)].N_c:.1f}"}),
    ("its damping ×3 ({air0} % of sphere-samples off the floor at N = 26, μ_floor = 0.5) gives f(26) = {f0} rad/s, "
     "the default ({air1} %) {f1}, damping ×0.3 ({air2} %) {f2}", _sens),
    ("nor for the stiffness scan at 0.5 (stiffness ×0.1: {airs} % off the floor, f(26) = {fs} rad/s)", _sens),
]


def _mj_lone() -> dict:
    """MuJoCo's own floor study at N = 1 (studies/results/mujoco_floor/mu0.1, mu0.5: 4 seeds each)."""
    scene = Scene(n=1)
    out = {}
    gaps = []
    for k, name in (("1", "mu0.1"), ("5", "mu0.5")):
        r = csv(f"mujoco_floor/{name}/runs.csv").query("n == 1")
        assert len(r) == 4 and (r.phase_lag.abs() > 2.9).all()  # every seed, opposite the inertial force
        gaps.append((scene.dish_radius - scene.disk_radius - r.com_radius).abs().max())
        out[f"w{k}"] = f"{r.omega_wall.mean():.2f}"
    out["gap"] = f"{math.ceil(max(gaps) * 1000) / 1000:.3f}"
    return out | _e_dem()


#: The rewritten floor claims of docs/results/beyond.md (MuJoCo's paragraph), checked in every user page.
BEYOND = [
    ("at N = 1 the study's runs at μ_floor = 0.1 and 0.5 sit at the wall in all 4 seeds (mean distance from the "
     "dish centre within {gap} cm of R − r), going round at Ω_wall = {w1} and {w5} rad/s, opposite the inertial "
     "force", _mj_lone),
    ("the soft engine's floor (restitution {e_dem}) counter-rotates the faster the more floor friction", _mj_lone),
]


@pytest.mark.parametrize("phrase, compute", BEYOND, ids=[p[:40] for p, _ in BEYOND])
def test_beyond_quotes_the_tables(phrase, compute):
    expected = " ".join(phrase.format(**compute()).split())
    assert expected in readme(), f"the docs should say: {expected!r}"


def test_the_soft_floor_counter_rotates_faster_with_more_floor_friction():
    """What beyond.md says of the soft engine's dense pack: f(37) falls with mu_floor (no rolling resistance)."""
    s = _summary("dem").xs(0.0, level="mu_roll").sort_index()
    assert list(s.index) == list(MUS)
    assert (np.diff(s.f_37.to_numpy()) <= 0.01).all() and s.f_37.iloc[-1] + 2 * s.f_37_err.iloc[-1] < s.f_37.iloc[0]


@pytest.mark.parametrize("phrase, compute", SENTENCES, ids=[p[:40] for p, _ in SENTENCES])
def test_the_page_quotes_the_tables(phrase, compute):
    expected = " ".join(phrase.format(**compute()).split())
    assert expected in _page(), f"docs/results/floor.md should say: {expected!r}"


if __name__ == "__main__":  # print the table to paste into the page
    print(HEADER)
    print("|" + " --- |" * HEADER.count(" | ") + " --- |")
    print("\n".join(table_rows()))
    for phrase, compute in SENTENCES:
        print("\n" + phrase.format(**compute()))

"""docs/results/floor.md, "Where the models agree, where they disagree, and why" and "What this says about the
experiment": the cells of the models side by side (the floor study, floor_bullet), the controlled tests (the
bouncier soft floor, MuJoCo's floor-contact scan, impratio 10 and floor damping 4000 1/s, the Cundall-Strack law)
and the verdicts, recomputed from the committed tables (helpers: tests/docs/floor_page.py)."""

from __future__ import annotations

import json
import math

import pandas as pd
import pytest

from reference_dem import Scene
from studies.floor_plane import plane_table
from tests.docs.floor_page import MUS, Claim, assert_on_page, ci, listing, pm, sci, summary
from tests.docs.readme_tables import RESULTS, csv, num
from tests.docs.test_docs_floor_models import _mj02


def _bounce() -> dict:
    b = csv("dem_floor_bounce/summary.csv").set_index("mu_floor")
    s = summary("dem")
    zeta = json.loads((RESULTS / "dem_floor_bounce" / "settings.json").read_text())["configs"]["dem"][
        "floor_damping_ratio"]
    e = math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
    air = pd.read_json(RESULTS / "dem_floor_bounce" / "airborne.jsonl", lines=True).set_index(
        ["floor_damping_ratio", "n"])
    mj = csv("mujoco_floor_sensitivity/airborne.csv").query("setting == 'default' and mu_floor == 0.5").set_index("n")
    return {"zeta": f"{zeta:g}", "e": f"{e:.3f}",
            **{f"b{n}_{k}": pm(b.loc[m], n) for n in (26, 37) for k, m in (("01", 0.1), ("05", 0.5))},
            **{f"s{n}_{k}": pm(s.loc[(m, 0.0)], n) for n in (26, 37) for k, m in (("01", 0.1), ("05", 0.5))},
            **{f"a{n}_{z}": f"{100 * air.loc[(zeta_, n), 'airborne_fraction']:.0f}" for n in (26, 37)
               for z, zeta_ in (("d", 0.9), ("b", zeta))},
            **{f"m{n}": f"{100 * mj.loc[n, 'airborne_fraction']:.0f}" for n in (26, 37)}}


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


def _sibling(folder: str, engine: str = "mujoco") -> pd.Series:
    t = csv(f"{folder}/summary.csv").query("engine == @engine and mu_floor == 0.2 and mu_roll == 0")
    assert len(t) == 1 and t.seeds.iloc[0] == 2
    return t.iloc[0]


def _air(folder: str) -> pd.DataFrame:
    return csv(f"{folder}/airborne.csv").query("cell == 'mu0.2'").set_index("n")


def _controlled() -> dict:
    """The controlled tests at mu_floor = 0.2 (N = 26, 37): MuJoCo with impratio 10 and with floor damping 4000 1/s
    (sibling folders), the soft engine's Cundall-Strack law, and how often MuJoCo's spheres touch the floor."""
    m = summary("mujoco").loc[(0.2, 0.0)]
    d = summary("dem").loc[(0.2, 0.0)]
    p = summary("dem-spring").loc[(0.2, 0.0)]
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
    return {"i26": pm(imp, 26), "i37": pm(imp, 37), "m26": pm(m, 26), "m37": pm(m, 37),
            "h26": pm(damp, 26), "h37": pm(damp, 37), "bf": f"{b_f:g}", "bdt": f"{b_f * dt:.1f}",
            "hshift": f"{m.f_26 - damp.f_26:.2f}", "p26": pm(p, 26), "p37": pm(p, 37), "v26": pm(d, 26),
            "v37": pm(d, 37), "pshift": f"{p.f_26 - d.f_26:.2f}", "gap": f"{m.f_26 - d.f_26:.2f}",
            **{f"{k}a{n}": f"{100 * a.loc[n, 'airborne_fraction']:.0f}" for k, a in air.items() for n in (26, 37)},
            "hmean": sci(air[""].loc[26, "mean_height"]), "hp99": f"{air[''].loc[26, 'height_p99']:.3f}"}


def _experiment_cells() -> dict:
    """Per model of the floor folder and floor_bullet (no rolling resistance): the mu_floor whose verdict is
    "experiment"."""
    t = plane_table([RESULTS / "floor", RESULTS / "floor_bullet"]).query("mu_roll == 0 and verdict == 'experiment'")
    mus = {e: [f"{m:g}" for m in sorted(t[t.engine == e].mu_floor)] for e in ("dem", "dem-spring", "bullet", "mujoco")}
    assert all(mus.values())
    return {e.replace("-", "_"): listing(m) if len(m) > 1 else m[0] for e, m in mus.items()}


def _bullet() -> dict:
    """Bullet's floor cells (studies/results/floor_bullet) beside the soft engine's."""
    bt = csv("floor_bullet/summary.csv").set_index(["mu_floor", "mu_roll"])
    d = summary("dem")
    assert set(bt.index) >= {(0.0, 0.0), (0.1, 0.0), (0.5, 0.0)}
    out = {f"b26_{k}": pm(bt.loc[(m, 0.0)], 26) for k, m in (("0", 0.0), ("01", 0.1), ("05", 0.5))}
    out |= {f"d26_{k}": pm(d.loc[(m, 0.0)], 26) for k, m in (("0", 0.0), ("01", 0.1), ("05", 0.5))}
    out |= {"bnc01": ci(bt.loc[(0.1, 0.0)]), "dnc01": ci(d.loc[(0.1, 0.0)]), "bnc0": ci(bt.loc[(0.0, 0.0)]),
            "dnc0": ci(d.loc[(0.0, 0.0)])}
    # at 0.2 both counter-rotate at N = 26 by more than 2 errors, within 2 combined errors of each other
    b2, d2 = bt.loc[(0.2, 0.0)], d.loc[(0.2, 0.0)]
    assert b2.f_26 + 2 * b2.f_26_err < 0 and d2.f_26 + 2 * d2.f_26_err < 0
    assert abs(b2.f_26 - d2.f_26) < 2 * math.hypot(b2.f_26_err, d2.f_26_err)
    return out | {"b26_02": pm(b2, 26), "d26_02": pm(d2, 26), "b26_03": pm(bt.loc[(0.3, 0.0)], 26)}


def _spring05() -> dict:
    r = summary("dem-spring").loc[(0.5, 0.0)]
    d = summary("dem").loc[(0.5, 0.0)]
    return {"p26": pm(r, 26), "p37": pm(r, 37), "p10": pm(r, 10), "v26": pm(d, 26), "v37": pm(d, 37),
            "v10": pm(d, 10)}


def _compare() -> dict:
    """The page's comparison of the models: the cells quoted side by side, recomputed."""
    d, m, b = summary("dem"), summary("mujoco"), csv("dem_floor_bounce/summary.csv").set_index("mu_floor")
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
            "d26": num(d05.f_26, "+.2f"), "m26e": pm(m05, 26), "d26_02": pm(d.loc[(0.2, 0.0)], 26),
            "mjp": f"{csv('full/nc_mujoco.csv').query('observable == ' + repr('f')).N_c.iloc[0]:.1f}",
            "shift": f"{b.loc[0.5].f_26 - d05.f_26:.1f}", "gap": f"{m05.f_26 - d05.f_26:.1f}",
            "mjpen": sci(pen.iloc[0]), "dpen": sci(air.resting_penetration.iloc[0])}


def _overlap(a: pd.Series, b: pd.Series) -> bool:
    """The 95 % intervals of N_c of two summary rows overlap."""
    return a.ci_low <= b.ci_high and b.ci_low <= a.ci_high


def _soft_laws() -> dict:
    """The soft engine's two tangential laws side by side on the friction axis (no rolling resistance), with
    Bullet and MuJoCo where they crossed."""
    d, p, m = summary("dem"), summary("dem-spring"), summary("mujoco")
    bt = csv("floor_bullet/summary.csv").set_index(["mu_floor", "mu_roll"])
    low = (0.0, 0.05, 0.1)
    assert all(_overlap(d.loc[(x, 0.0)], p.loc[(x, 0.0)]) for x in low)  # "each pair's intervals overlapping"
    assert all(_overlap(bt.loc[(x, 0.0)], p.loc[(x, 0.0)]) for x in (0.0, 0.5))
    # at 0.1 (4 seeds of dem-spring at N = 26-37) Bullet's interval lies below the spring law's, within the viscous's
    assert bt.loc[(0.1, 0.0)].ci_high < p.loc[(0.1, 0.0)].ci_low and _overlap(bt.loc[(0.1, 0.0)], d.loc[(0.1, 0.0)])
    assert all(m.loc[(x, 0.0)].ci_low > max(d.loc[(x, 0.0)].ci_high, p.loc[(x, 0.0)].ci_high) for x in low)
    # the rates: the spring law's loose pack co-rotates slower up to 0.1, its dense pack counter-rotates slower
    assert all(p.loc[(x, 0.0)].f_10 < d.loc[(x, 0.0)].f_10 for x in low)
    assert all(p.loc[(x, 0.0)].f_37 > d.loc[(x, 0.0)].f_37 for x in MUS)
    gap01 = p.loc[(0.1, 0.0)].ci_low - bt.loc[(0.1, 0.0)].ci_high
    df = max(abs(p.loc[(x, 0.0)][f"f_{n}"] - d.loc[(x, 0.0)][f"f_{n}"]) for x in MUS for n in (10, 26, 37))
    dnc = max(abs(p.loc[(x, 0.0)].N_c - d.loc[(x, 0.0)].N_c) for x in low)
    # each shift of N_c is smaller than both intervals' widths at 0 and 0.05; at 0.1 (4 seeds of both laws at
    # N = 26-37) it is smaller than the spring law's width but not the viscous law's: the page says so, with numbers
    def width(t: pd.DataFrame, x: float) -> float:
        return t.loc[(x, 0.0)].ci_high - t.loc[(x, 0.0)].ci_low

    shift = {x: abs(p.loc[(x, 0.0)].N_c - d.loc[(x, 0.0)].N_c) for x in low}
    assert all(shift[x] < min(width(p, x), width(d, x)) for x in (0.0, 0.05))
    assert width(d, 0.1) <= shift[0.1] < width(p, 0.1)
    later = [m.loc[(x, 0.0)].N_c - max(d.loc[(x, 0.0)].N_c, p.loc[(x, 0.0)].N_c) for x in low]
    return {"pnc": listing([ci(p.loc[(x, 0.0)]) for x in low]), "dnc": listing([ci(d.loc[(x, 0.0)]) for x in low]),
            "mnc": listing([f"{m.loc[(x, 0.0)].N_c:.1f}" for x in low]),
            "later": f"{math.floor(min(later) * 10) / 10:.1f}–{math.ceil(max(later) * 10) / 10:.1f}",
            **{f"{k}10": listing([pm(t.loc[(x, 0.0)], 10) for x in low]) for k, t in (("p", p), ("d", d))},
            **{f"{k}37": listing([pm(t.loc[(x, 0.0)], 37) for x in MUS]) for k, t in (("p", p), ("d", d))},
            "p26_02": pm(p.loc[(0.2, 0.0)], 26), "d26_02": pm(d.loc[(0.2, 0.0)], 26),
            "pnc05": ci(p.loc[(0.5, 0.0)]), "bnc05": ci(bt.loc[(0.5, 0.0)]), "pnc0": ci(p.loc[(0.0, 0.0)]),
            "pnc01": ci(p.loc[(0.1, 0.0)]), "bnc0": ci(bt.loc[(0.0, 0.0)]), "bnc01": ci(bt.loc[(0.1, 0.0)]),
            "gap01": f"{math.ceil(gap01 * 10) / 10:.1f}", "dnc01": ci(d.loc[(0.1, 0.0)]),
            "df": f"{math.ceil(df * 10) / 10:.1f}",
            "dncmax": f"{math.ceil(dnc * 10) / 10:.1f}", "s01": f"{shift[0.1]:.2f}",
            "wd01": f"{width(d, 0.1):.2f}", "wp01": f"{width(p, 0.1):.2f}"}


SENTENCES: list[Claim] = [
    ("the floor's damping ratio {zeta} (restitution {e})", _bounce),
    ("f(26) = {b26_01} and {b26_05} rad/s at μ_floor = 0.1 and 0.5 (default floor: {s26_01} and {s26_05}), f(37) = "
     "{b37_01} and {b37_05} (default: {s37_01} and {s37_05})", _bounce),
    ("{a26_d} % and {a37_d} % of the sphere-steps without a floor contact at N = 26 and 37 (μ_floor = 0.5), "
     "{a26_b} % and {a37_b} % on the bouncier floor, against {m26} % and {m37} % in MuJoCo", _bounce),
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
    ("f(26) = {b26_0}, {b26_01} and {b26_05} rad/s at μ_floor = 0, 0.1 and 0.5 against the soft engine's {d26_0}, "
     "{d26_01} and {d26_05}, N_c = {bnc0} and {bnc01} at 0 and 0.1 against {dnc0} and {dnc01}", _bullet),
    ("At μ_floor = 0.2 Bullet's N = 26 counter-rotates as the viscous law's does, f(26) = {b26_02} against {d26_02} "
     "rad/s, and faster at 0.3 ({b26_03})", _bullet),
    ("the Cundall–Strack law at μ_floor = 0.5 gives f(26) = {p26} rad/s against {v26} for the viscous law, and "
     "f(37) = {p37} against {v37}", _spring05),
    ("(μ_floor = 0.1: soft engine N_c = {d_nc01}, MuJoCo {m_nc01}, MuJoCo's own study {o_nc01})", _compare),
    ("The soft engine's two tangential laws agree on the reversal wherever it is: N_c = {pnc} with the "
     "Cundall–Strack law against {dnc} with the viscous law at μ_floor = 0, 0.05 and 0.1, each pair's intervals "
     "overlapping", _soft_laws),
    ("at μ_floor = 0.2 both have no crossing above N = 10, N = 26 counter-rotating with the viscous law ({d26_02} "
     "rad/s) and within 2 errors of 0 with the Cundall–Strack law ({p26_02})", _soft_laws),
    ("MuJoCo reverses {later} spheres later than either soft law at μ_floor = 0, 0.05 and 0.1 (N_c = {mnc})",
     _soft_laws),
    ("So a second soft law, a stuck contact held by a spring instead of a viscous slip, moves f at N = 10, 26 and 37 "
     "by up to {df} rad/s and N_c by at most {dncmax} spheres, less than the width of either interval at μ_floor = 0 "
     "and 0.05; at 0.1 the shift, {s01}, lies between the widths of the viscous law's interval ({wd01}) and the "
     "Cundall–Strack law's ({wp01})",
     _soft_laws),
    ("What the law changes is the rate: the Cundall–Strack loose pack co-rotates more slowly at μ_floor = 0, 0.05 and "
     "0.1 (f(10) = {p10} against {d10} rad/s), and its dense pack counter-rotates more slowly at every μ_floor "
     "(f(37) = {p37} against {d37} rad/s at μ_floor = 0, 0.05, 0.1, 0.2 and 0.5)", _soft_laws),
    ("Bullet's N_c agrees with the Cundall–Strack law's at μ_floor = 0 and 0.5: {bnc0} and {bnc05} against {pnc0} "
     "and {pnc05}, the intervals overlapping; at 0.1 Bullet's {bnc01} lies less than {gap01} sphere below the "
     "Cundall–Strack law's {pnc01} (4 seeds at N = 26–37 there) and within the viscous law's {dnc01}", _soft_laws),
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
     "N = 26 already counter-rotates ({d26})", lambda: _mj02() | {"d26": pm(summary("dem").loc[(0.2, 0.0)], 26)}),
    ("With N_c near 32 as well (the verdict \"experiment\"): the soft engine at μ_floor = {dem} with the viscous law "
     "and at {dem_spring} with the Cundall–Strack law, Bullet at {bullet}, MuJoCo at {mujoco}", _experiment_cells),
    ("MuJoCo's loose pack co-rotates at every μ_floor, f(10) = {m10} rad/s at μ_floor = 0, 0.05, 0.1, 0.2 and 0.5, "
     "against the soft engine's {d10}", lambda: {
         "m10": listing([pm(summary("mujoco").loc[(m, 0.0)], 10) for m in MUS]),
         "d10": listing([pm(summary("dem").loc[(m, 0.0)], 10) for m in MUS])}),
    ("one model (MuJoCo, μ_floor = 0.2: N_c = {nc}) gives the experiment's picture",
     lambda: {"nc": f"{summary('mujoco').loc[(0.2, 0.0)].N_c:.1f}"}),
    ("its damping ×3 ({air0} % of sphere-samples off the floor at N = 26, μ_floor = 0.5) gives f(26) = {f0} rad/s, "
     "the default ({air1} %) {f1}, damping ×0.3 ({air2} %) {f2}", _sens),
    ("nor for the stiffness scan at 0.5 (stiffness ×0.1: {airs} % off the floor, f(26) = {fs} rad/s)", _sens),
]


@pytest.mark.parametrize("phrase, compute", SENTENCES, ids=[p[:40] for p, _ in SENTENCES])
def test_the_page_quotes_the_tables(phrase, compute):
    assert_on_page(phrase, compute)


def test_where_the_models_put_the_boundary():
    """"Three of the four floor models agree on it": the soft engine's two laws give the experiment's picture up to
    mu_floor = 0.1 and not at 0.2, Bullet gives the viscous law's verdict at every mu_floor both ran (the
    Cundall-Strack law's but at 0.2), MuJoCo alone still gives it at 0.2 and not at 0.3; at 0.5 every model
    counter-rotates at N = 26 (no rolling resistance); rolling resistance
    leaves both laws' verdicts at 0.1 and 0.5 as they are."""
    t = plane_table([RESULTS / "floor", RESULTS / "floor_bullet"]).query("mu_roll == 0")
    v = t.set_index(["engine", "mu_floor"]).verdict
    for law in ("dem", "dem-spring"):
        assert all(v[(law, m)] == "experiment" for m in (0.0, 0.05, 0.1)) and v[(law, 0.2)] != "experiment"
    bullet = sorted(t[t.engine == "bullet"].mu_floor)
    # Bullet's verdict is the viscous law's at every mu_floor both ran, the Cundall-Strack law's but at 0.2 (where
    # that law's N = 26 is within 2 errors of 0: "undecided")
    assert bullet == [0.0, 0.1, 0.2, 0.3, 0.5] and all(v[("bullet", m)] == v[("dem", m)] for m in set(bullet) - {0.3})
    assert all(v[("bullet", m)] == v[("dem-spring", m)] for m in (0.0, 0.1, 0.5))
    assert v[("dem-spring", 0.2)] == "undecided"
    assert v[("bullet", 0.2)] == v[("bullet", 0.3)] == "counter at 26"
    assert v[("mujoco", 0.2)] == "experiment" and v[("mujoco", 0.3)] != "experiment"
    assert {v[(e, 0.5)] for e in ("dem", "dem-spring", "mujoco", "bullet")} == {"counter at 26"}
    # "rolling resistance up to 0.01 does not move that boundary in the soft engine with either tangential law"
    rolled = plane_table([RESULTS / "floor"]).query("engine in ('dem', 'dem-spring') and mu_roll > 0")
    assert len(rolled) == 8 and set(rolled.mu_roll) == {0.002, 0.01}
    assert all(r.verdict == {0.1: "experiment", 0.5: "counter at 26"}[r.mu_floor] for _, r in rolled.iterrows())

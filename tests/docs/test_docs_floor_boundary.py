"""docs/results/floor.md, where f(26) changes sign along mu_floor: the soft engine's cells between the grid's 0.1 and
0.2 (0.125, 0.15, 0.175, both tangential laws), the boundary per law and model (studies.floor_boundary) and where
the literature's coefficients fall relative to it, recomputed from the committed summary.csv files (itself
recomputed from runs.csv by test_docs_floor_study.py; helpers: tests/docs/floor_page.py)."""

from __future__ import annotations

import pytest

from studies.floor_boundary import sign_boundary
from studies.floor_plane import LITERATURE
from tests.docs.floor_page import Claim, assert_on_page, listing, pm, summary
from tests.docs.readme_tables import csv

#: The friction axis between the grid's 0.1 and 0.2, both ends included.
FINE = (0.1, 0.125, 0.15, 0.175, 0.2)
LAWS = (("d", "dem"), ("p", "dem-spring"))


def _boundary(engine: str, folder: str = "floor") -> dict:
    return sign_boundary(csv(f"{folder}/summary.csv"), engine)


def _where(x: float, b: dict) -> str:
    return "below" if x < b["ci_low"] else "above" if x > b["ci_high"] else "within the interval of"


def _fine() -> dict:
    out = {}
    for k, engine in LAWS:
        s, b = summary(engine), _boundary(engine)
        out |= {f"{k}26": listing([pm(s.loc[(m, 0.0)], 26) for m in FINE]), f"{k}c": f"{b['mu_c']:.3f}",
                f"{k}ci": f"[{b['ci_low']:.3f}, {b['ci_high']:.3f}]", f"{k}br": f"{b['below']:g} and {b['above']:g}",
                f"{k}37": listing([pm(s.loc[(m, 0.0)], 37) for m in FINE])}
    for k, engine, folder in (("m", "mujoco", "floor"), ("b", "bullet", "floor_bullet")):
        b = _boundary(engine, folder)
        out |= {f"{k}c": f"{b['mu_c']:.2f}", f"{k}br": f"{b['below']:g} and {b['above']:g}"}
    return out


def _window() -> dict:
    """The fine cells' last crossing (summary.csv's N_c_last) and f(20) at mu_floor 0.15 (seed means of runs.csv)."""
    from studies.critical import seed_means

    runs = csv("floor/runs.csv")
    out = {}
    for k, engine in LAWS:
        s = summary(engine)
        out[f"{k}last"] = listing([f"{s.loc[(m, 0.0)].N_c_last:.1f}" for m in FINE[1:-1]])
        g = runs[(runs.engine == engine) & (runs.cell == "mu0.15") & (runs.n == 20)]
        m = seed_means(g, "f").iloc[0]
        assert m["mean"] < 0
        out[f"{k}20"] = f"{m['mean']:+.2f} ± {m['err']:.2f}".replace("-", "−")
        out[f"{k}sig"] = f"{-m['mean'] / m['err']:.1f}"
    return out


def _at015() -> dict:
    d, p = summary("dem").loc[(0.15, 0.0)], summary("dem-spring").loc[(0.15, 0.0)]
    return {"d15": f"{d.N_c_last:.1f}", "p15": f"{p.N_c_last:.1f}", "dn15": f"{d.N_c:.1f}", "pn15": f"{p.N_c:.1f}"}


def _literature() -> dict:
    lo = LITERATURE["mu_floor"][0]
    d, p = _boundary("dem"), _boundary("dem-spring")
    return {"lit": f"{lo:g}", "wd": _where(lo, d), "wp": _where(lo, p), "dc": f"{d['mu_c']:.3f}",
            "pc": f"{p['mu_c']:.3f}", "mc": f"{_boundary('mujoco')['mu_c']:.2f}",
            "shift": f"{round(abs(p['mu_c'] - d['mu_c']), 2):g}", "overlap": _overlaps(d, p)}


def _overlaps(a: dict, b: dict) -> bool:
    assert a["ci_low"] <= b["ci_high"] and b["ci_low"] <= a["ci_high"]  # "the two laws' boundaries overlap"
    return True


def _verdicts() -> dict:
    from studies.floor_plane import plane_table
    from tests.docs.readme_tables import RESULTS

    t = plane_table([RESULTS / "floor"]).query("mu_roll == 0").set_index(["engine", "mu_floor"])
    return {f"{k}v": listing([f"{t.loc[(e, m), 'verdict']}" for m in FINE[1:-1]]) for k, e in LAWS} | {
        f"{k}nc": listing([f"{t.loc[(e, m), 'N_c']:.1f}" for m in FINE[1:-1]]) for k, e in LAWS}


SENTENCES: list[Claim] = [
    ("f(26) = {d26} with the viscous law and {p26} with the Cundall–Strack law at μ_floor = 0.1, 0.125, 0.15, 0.175 "
     "and 0.2", _fine),
    ("it changes sign at μ_floor = {dc} {dci} with the viscous law (between the cells {dbr}) and at {pc} {pci} with "
     "the Cundall–Strack law (between {pbr})", _fine),
    ("MuJoCo, run at 0.2 and 0.5 in that range, puts it between its cells {mbr} (linear interpolation: {mc}); Bullet, "
     "run at 0.1 and 0.5, between {bbr} (linear interpolation over that wide bracket: {bc})", _fine),
    ("the last + to − crossing of f(N) lies at N = {dlast} with the viscous law and {plast} with the Cundall–Strack "
     "law at μ_floor = 0.125, 0.15 and 0.175, while at 0.15 the seed mean of f(20) is already negative: f(20) = {d20} "
     "and {p20} ({dsig} and {psig} errors below 0)",
     _window),
    ("f(37) = {d37} (viscous law) and {p37} (Cundall–Strack law) at the same μ_floor", _fine),
    ("their verdicts at 0.125, 0.15 and 0.175 are {dv} with the viscous law (N_c = {dnc}) and {pv} with the "
     "Cundall–Strack law (N_c = {pnc})", _verdicts),
    ("The measured {lit} (glass beads on glass) lies {wd} the viscous law's boundary ({dc}) and {wp} the "
     "Cundall–Strack law's ({pc})", _literature),
    ("MuJoCo's boundary, near {mc}, leaves all of 0.16–0.3 on its co-rotating side", _literature),
    ("between μ_floor = 0.1 and 0.2 (f(26) changes sign at {dc} and {pc}, the section above)", _literature),
    ("the soft engine sits just below its boundary of f(26)'s sign ({dc} and {pc} for the two laws", _literature),
    ("its last crossing at N = {d15} and {p15} (\"both states\" at 0.15)", _at015),
    ("(the cells at 0.15: \"both states\", N_c of the first crossing {dn15} and {pn15})", _at015),
    ("The two laws' boundaries overlap: the tangential law moves it by about {shift}", _literature),
]


@pytest.mark.parametrize("phrase, compute", SENTENCES, ids=[p[:40] for p, _ in SENTENCES])
def test_the_page_quotes_the_boundary(phrase, compute):
    assert_on_page(phrase, compute)


def test_the_boundary_is_inside_the_fine_cells():
    """Each soft law's f(26) changes sign once along mu_floor, inside 0.1..0.2, where the fine cells are; so the
    boundary is an interpolation over 0.025, not over the grid's 0.1 (what the page says)."""
    for _, engine in LAWS:
        b = _boundary(engine)
        assert b["sign_changes"] == 1 and b["p_none"] == 0.0
        assert 0.1 <= b["below"] < b["above"] <= 0.2 and b["above"] - b["below"] == pytest.approx(0.025)
        assert b["below"] - 0.025 <= b["ci_low"] and b["ci_high"] <= b["above"] + 0.025  # within a cell of it

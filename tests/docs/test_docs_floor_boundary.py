"""docs/results/floor.md, where f(26) changes sign along mu_floor: the soft engine's cells between the grid's 0.1 and
0.2 (0.125, 0.15, 0.175, both tangential laws), the boundary per law and model (studies.floor_boundary) and where
the literature's coefficients fall relative to it, recomputed from the committed summary.csv files (itself
recomputed from runs.csv by test_docs_floor_study.py; helpers: tests/docs/floor_page.py)."""

from __future__ import annotations

import pandas as pd
import pytest

from studies.floor_boundary import sign_boundary
from studies.floor_plane import LITERATURE
from tests.docs.floor_page import Claim, assert_on_page, listing, pm, summary
from tests.docs.readme_tables import csv

#: The friction axis between the grid's 0.1 and 0.2, both ends included.
FINE = (0.1, 0.125, 0.15, 0.175, 0.2)
LAWS = (("d", "dem"), ("p", "dem-spring"))
#: The other models' (field key, engine, folder).
OTHERS = (("m", "mujoco", "floor"), ("b", "bullet", "floor_bullet"))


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
    for k, engine, folder in OTHERS:
        b = _boundary(engine, folder)
        out |= {f"{k}c": f"{b['mu_c']:.2f}", f"{k}ci": f"[{b['ci_low']:.2f}, {b['ci_high']:.2f}]",
                f"{k}br": f"{b['below']:g} and {b['above']:g}", f"{k}mus": listing([f"{m:g}" for m in b["mu_floors"]]),
                f"{k}26": listing([pm(r, 26) for _, r in _axis(engine, folder).iterrows()])}
    return out


def _axis(engine: str, folder: str) -> pd.DataFrame:
    """The summary rows of ``engine`` in ``folder`` without rolling resistance, in order of mu_floor."""
    t = csv(f"{folder}/summary.csv")
    return t[(t.engine == engine) & (t.mu_roll == 0)].sort_values("mu_floor")


def _models() -> dict:
    """The four models' boundaries side by side: Bullet's overlaps both soft laws', MuJoCo's lies above them all."""
    d, p = _boundary("dem"), _boundary("dem-spring")
    m, b = _boundary("mujoco"), _boundary("bullet", "floor_bullet")
    assert _overlaps(b, d) and _overlaps(b, p)  # "within reach of both soft laws' intervals"
    assert m["ci_low"] > max(d["ci_high"], p["ci_high"], b["ci_high"]) and m["below"] >= 0.2  # "above 0.2"
    return {"bc": f"{b['mu_c']:.2f}", "bci": f"[{b['ci_low']:.2f}, {b['ci_high']:.2f}]", "mc": f"{m['mu_c']:.2f}",
            "mci": f"[{m['ci_low']:.2f}, {m['ci_high']:.2f}]",
            "bmus": listing([f"{x:g}" for x in b["mu_floors"]])}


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
            "pc": f"{p['mu_c']:.3f}",
            "shift": f"{round(abs(p['mu_c'] - d['mu_c']), 2):g}", "overlap": _overlaps(d, p)}


#: The literature's coefficients the page places against each model's boundary: (column header, low, high).
RANGES = (("glass beads on glass, measured (0.16)", 0.16, 0.16), ("alumina, zirconia, tabulated (0.2–0.3)", 0.2, 0.3),
          ("glass and the dish plastics, tabulated (0.4–0.8)", 0.4, 0.8))
#: Each model of the page's table of where the literature falls: (its name on the page, engine, folder).
MODELS = (("`dem` (viscous law)", "dem", "floor"), ("`dem-spring` (Cundall–Strack law)", "dem-spring", "floor"),
          ("`bullet`", "bullet", "floor_bullet"), ("`mujoco`", "mujoco", "floor"))


def side(x: float, b: dict) -> str:
    """Where mu_floor ``x`` lies against the boundary ``b`` of f(26)'s sign (one sign change along the cells run):
    below its 95 % interval N = 26 co-rotates, above it counter-rotates; beyond the largest cell run nothing is
    measured."""
    if x > max(b["mu_floors"]):
        return f"beyond the cells run (≤ {max(b['mu_floors']):g})"
    return "co-rotates" if x < b["ci_low"] else "counter-rotates" if x > b["ci_high"] else "within the interval"


def side_of_range(lo: float, hi: float, b: dict) -> str:
    """:func:`side` of both ends of a range, once where they agree."""
    a, z = side(lo, b), side(hi, b)
    return a if a == z else f"{lo:g}: {a}; {hi:g}: {z}"


def literature_rows() -> list[str]:
    """The page's table rows: per model, its boundary and where each literature range falls against it."""
    rows = []
    for name, engine, folder in MODELS:
        b = _boundary(engine, folder)
        assert b["sign_changes"] == 1 and b["p_none"] < 0.05  # one boundary, placed by the errors
        cells = " | ".join(side_of_range(lo, hi, b) for _, lo, hi in RANGES)
        rows.append(f"| {name} ({folder}/) | {b['mu_c']:.3f} [{b['ci_low']:.3f}, {b['ci_high']:.3f}] | "
                    f"{b['below']:g} and {b['above']:g} | {cells} |")
    return rows


LITERATURE_HEADER = ("| model (folder) | f(26) changes sign at μ_floor [95 %] | between the cells | "
                     + " | ".join(h for h, _, _ in RANGES) + " |")


def test_the_page_places_the_literature_against_each_models_boundary():
    from tests.docs.floor_page import page

    text = page()
    assert " ".join(LITERATURE_HEADER.split()) in text
    missing = [r for r in literature_rows() if " ".join(r.split()) not in text]
    assert not missing, f"docs/results/floor.md should have the rows {missing}"


def test_the_sides_are_read_against_the_interval():
    """The classification can say each thing: below, within, above the interval and beyond the cells run."""
    b = {"ci_low": 0.17, "ci_high": 0.19, "mu_floors": [0.0, 0.1, 0.2, 0.5]}
    assert [side(x, b) for x in (0.16, 0.18, 0.3, 0.8)] == ["co-rotates", "within the interval", "counter-rotates",
                                                           "beyond the cells run (≤ 0.5)"]
    assert side_of_range(0.2, 0.3, b) == "counter-rotates"
    assert side_of_range(0.16, 0.3, b) == "0.16: co-rotates; 0.3: counter-rotates"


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
    ("MuJoCo, run at μ_floor = {mmus} (N = 26), changes sign at {mc} {mci}, between its cells {mbr}; Bullet, run at "
     "{bmus}, at {bc} {bci}, between {bbr}", _fine),
    ("the last + to − crossing of f(N) lies at N = {dlast} with the viscous law and {plast} with the Cundall–Strack "
     "law at μ_floor = 0.125, 0.15 and 0.175, while at 0.15 the seed mean of f(20) is already negative: f(20) = {d20} "
     "and {p20} ({dsig} and {psig} errors below 0)",
     _window),
    ("f(37) = {d37} (viscous law) and {p37} (Cundall–Strack law) at the same μ_floor", _fine),
    ("their verdicts at 0.125, 0.15 and 0.175 are {dv} with the viscous law (N_c = {dnc}) and {pv} with the "
     "Cundall–Strack law (N_c = {pnc})", _verdicts),
    ("The measured {lit} (glass beads on glass) lies {wd} the viscous law's boundary ({dc}) and {wp} the "
     "Cundall–Strack law's ({pc})", _literature),
    ("between μ_floor = 0.1 and 0.2 (f(26) changes sign at {dc} and {pc}, the section above)", _literature),
    ("the soft engine sits just below its boundary of f(26)'s sign ({dc} and {pc} for the two laws", _literature),
    ("its last crossing at N = {d15} and {p15} (\"both states\" at 0.15)", _at015),
    ("(the cells at 0.15: \"both states\", N_c of the first crossing {dn15} and {pn15})", _at015),
    ("The two laws' boundaries overlap: the tangential law moves it by about {shift}", _literature),
    ("MuJoCo's f(26) = {m26} rad/s and Bullet's {b26} at those μ_floor", _fine),
    ("and Bullet, run at {bmus}, puts it there too: at {bc} {bci}, its interval overlapping both soft laws'; MuJoCo "
     "alone puts it above 0.2, at {mc} {mci}", _models),
]


@pytest.mark.parametrize("phrase, compute", SENTENCES, ids=[p[:40] for p, _ in SENTENCES])
def test_the_page_quotes_the_boundary(phrase, compute):
    assert_on_page(phrase, compute)


def test_the_other_models_boundaries_are_pinned():
    """MuJoCo's and Bullet's f(26) change sign once along their cells, between two cells 0.1 apart (MuJoCo 0.2 and
    0.3 or 0.3 and 0.4, Bullet 0.1 and 0.2 or 0.2 and 0.3: the cells run to pin it), with an interval the errors
    place (fewer than 5 % of the draws without a crossing)."""
    for _, engine, folder in OTHERS:
        b = _boundary(engine, folder)
        assert b["sign_changes"] == 1 and b["p_none"] < 0.05
        assert b["above"] - b["below"] == pytest.approx(0.1) and b["ci_low"] <= b["mu_c"] <= b["ci_high"]


def test_the_boundary_is_inside_the_fine_cells():
    """Each soft law's f(26) changes sign once along mu_floor, inside 0.1..0.2, where the fine cells are; so the
    boundary is an interpolation over 0.025, not over the grid's 0.1 (what the page says)."""
    for _, engine in LAWS:
        b = _boundary(engine)
        assert b["sign_changes"] == 1 and b["p_none"] == 0.0
        assert 0.1 <= b["below"] < b["above"] <= 0.2 and b["above"] - b["below"] == pytest.approx(0.025)
        assert b["below"] - 0.025 <= b["ci_low"] and b["ci_high"] <= b["above"] + 0.025  # within a cell of it

"""docs/results/floor.md, "The full grid: the soft engines at every N", its update of "What this says about the
experiment", and the floor claims of docs/results/beyond.md and README.md that the full grid bears on, recomputed
from the committed tables of studies/results/floor_full (and the reduced pass's, studies/results/floor, where the
two are compared; helpers: tests/docs/floor_full.py, tests/docs/floor_page.py). The page's table rows of the
full grid are checked with every other folder's by test_docs_floor_page.py (floor_full is a sibling floor folder
of floor, studies.floor_plane.model_folders)."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from studies.floor_boundary import sign_boundary
from studies.floor_plane import LITERATURE, plane_table
from tests.docs import floor_full as ff
from tests.docs.floor_page import PAGE, Claim, assert_on_page, listing, pm
from tests.docs.readme_tables import RESULTS, csv
from tests.docs.test_docs_floor_models import _e_dem


def _axis() -> dict:
    """f(26) and f(37) of both laws along mu_floor without rolling resistance."""
    t = ff.full_summary()
    mus = (0.0, 0.05, 0.1, 0.2, 0.5)
    for e in ff.LAWS:  # "takes the co-rotation away first and changes the dense pack's counter-rotation less"
        f = t.xs(e, level="engine").xs(0.0, level="mu_roll")
        assert np.ptp(f.f_26) > 3 * np.ptp(f.f_37)
    return {f"{k}{n}": listing([pm(t.loc[(e, m, 0.0)], n) for m in mus])
            for e, k in zip(ff.LAWS, ("d", "p"), strict=True) for n in (26, 37)}


def _fine() -> dict:
    """The reduced pass's cells between 0.1 and 0.2: the first crossing's interval at 0.125 already reaches into
    the loose pack (its N lack 11-19, where the full grid's dip lies)."""
    s = csv("floor/summary.csv").set_index(["engine", "mu_floor", "mu_roll"])
    lows = [s.loc[(e, 0.125, 0.0)].ci_low for e in ff.LAWS]
    assert all(x < 20 for x in lows) and all(s.loc[(e, 0.125, 0.0)].N_c > 30 for e in ff.LAWS)
    v = plane_table([RESULTS / "floor"]).set_index(["engine", "mu_floor", "mu_roll"]).verdict
    assert all(v[(e, 0.125, 0.0)] == "experiment" for e in ff.LAWS)  # "the cell whose verdict is experiment"
    lit = LITERATURE["mu_floor"][0]
    assert 0.1 < lit < min(sign_boundary(csv(f"{f}/summary.csv"), e)["mu_c"] for e in ff.LAWS
                           for f in ("floor", "floor_full"))  # "between: above 0.1 ... below the boundary"
    return {"fine": listing([f"{x:.1f}" for x in lows]), "lit": f"{lit:g}"}


def _f37() -> dict:
    """The dense pack's counter-rotation against floor friction: faster on the rolling floor than on the
    frictionless one with either law, not step by step along mu_floor (the reduced pass's "the faster the more
    floor friction" held for its 2 seeds only)."""
    t = ff.full_summary()
    out = {}
    for e, k in zip(ff.LAWS, ("d", "p"), strict=True):
        a, b = t.loc[(e, 0.0, 0.0)], t.loc[(e, 0.5, 0.0)]
        assert b.f_37 + 2 * math.hypot(a.f_37_err, b.f_37_err) < a.f_37  # faster, by more than 2 errors
        out |= {f"{k}0": pm(a, 37), f"{k}5": pm(b, 37)}
    d = t.loc[("dem", 0.05, 0.0)].f_37 - t.loc[("dem", 0.0, 0.0)].f_37
    p = t.loc[("dem-spring", 0.1, 0.0)].f_37 - t.loc[("dem-spring", 0.05, 0.0)].f_37
    assert d > 0 and p > 0  # a step that slows it: not monotonic
    return out | _e_dem() | {"dstep": pm(t.loc[("dem", 0.05, 0.0)], 37),
                             "pstep": pm(t.loc[("dem-spring", 0.1, 0.0)], 37),
                             "pprev": pm(t.loc[("dem-spring", 0.05, 0.0)], 37)}


SENTENCES: list[Claim] = [
    ("on every cell of the grid (μ_floor = 0, 0.05, 0.1, 0.2 and 0.5, μ_roll = 0, 0.002 and 0.01; the rolling cells "
     "at 0.05 and 0.2 included, which the reduced pass lacks) at every N = 1–42 with 4 seeds, 10 + 20 periods: "
     "{runs} runs at git {rev}", ff.grid),
    ("The {shared} runs it shares with the reduced pass (same cell, engine, N and seed) are that pass's rows to the "
     "last digit", ff.shared),
    ("At μ_floor = 0 and 0.05, with every μ_roll and either law, f(N) has one + to − crossing below N = 39: N_c = "
     "{dnc0} (viscous law) and {pnc0} (Cundall–Strack law) on the frictionless floor, {dnc005} (viscous) and "
     "{pnc005} (Cundall–Strack) at μ_floor = 0.05 with μ_roll = 0, 0.002 and 0.01", ff.low),
    ("Without rolling resistance f(26) = {d26} with the viscous law and {p26} with the Cundall–Strack law at "
     "μ_floor = 0, 0.05, 0.1, 0.2 and 0.5, f(37) = {d37} and {p37}", _axis),
    ("At μ_floor = 0.1 the signs hold (f(26) = {f26}, f(37) = {f37} rad/s in the six cells) and the reversal, the "
     "last crossing, lies at N = {last}, but the loose pack's f dips: at N = {dat} its seed mean falls to {dlo} "
     "rad/s, then rises to {hump} at N = 20–25", ff.dip),
    ("the Cundall–Strack law's seed mean crosses zero in the dip (first crossing N = {pnc}), and the viscous law's "
     "first crossing, at {dnc}, has a 95 % interval reaching down to N = {dci}", ff.dip),
    ("From μ_floor = 0.2 on N = 26 counter-rotates in every cell, with either law and every μ_roll: f(26) = {f26_02} "
     "rad/s at 0.2 and {f26_05} at 0.5", ff.high),
    ("Rolling resistance up to μ_roll = 0.01 moves f(26) by at most {df26} rad/s and changes no verdict", ff.rolling),
    ("linear between those cells at μ_floor = {df} (viscous law) and {pf} (Cundall–Strack law), within the reduced "
     "pass's boundaries from its finer steps, {dr} and {pr}", ff.boundary),
    ("in the {pairs} (cell, engine) pairs both folders ran, f(10), f(26) and f(37) differ by at most {z10}, {z26} and "
     "{z37} combined errors", ff.compare),
    ("the Cundall–Strack law at μ_floor = 0.2 moves from \"{v_r}\" (f(26) = {p26_r} rad/s) to \"{v_f}\" ({p26_f})",
     ff.compare),
    ("where the reduced pass has no + to − crossing for N ≥ 10 ({nnone} pairs), the full grid crosses at N = "
     "{none_nc} (it runs N = 2–9 and 11–19, where the reduced pass has only 10)", ff.compare),
    ("at μ_floor = 0.1 the reduced pass's N_c, {r01}, is the full grid's last crossing, {f01}", ff.compare),
    ("And the controlled test below, the Cundall–Strack law at μ_floor = 0.2, reads on the full grid: f(26) = {p26_f} "
     "against {v26_f} rad/s for the viscous law, {pshift_f} rad/s towards MuJoCo, still counter-rotating", ff.compare),
    ("The start locked to the drive stays locked in every cell (Ω_wall = {llo}–{lhi} rad/s, phase lag within {llag} "
     "rad of 0)", ff.lone),
    ("at μ_floor ≥ 0.1 with μ_roll ≤ 0.002 it ends at the wall opposite the inertial force in every run (Ω_wall = "
     "{wr0} and {wr2} rad/s without and with μ_roll = 0.002); with μ_roll = 0.01 at {ws} rad/s, off the wall part of "
     "the time ({soff} of {ns} runs more than 0.01 cm inside R − r on average)", ff.lone),
    ("at μ_floor = 0.05 it ends in either state or between them (Ω_wall = {wm} rad/s)", ff.lone),
    ("co-rotation at N = 26, counter-rotation at N = 37 and one reversal near 32 on floors of μ_floor ≤ 0.05 with "
     "every μ_roll run (N_c = {nclo}–{nchi})", ff.low),
    ("at 0.1 the signs at 26 and 37 hold and the reversal lies at N = {last}, but f comes within {near} rad/s of zero "
     "at N = {dat}", ff.dip),
    ("the full grid puts that sign change at {df} and {pf}, between its cells 0.1 and 0.2", ff.boundary),
    ("in the reduced pass's finer steps the first crossing's interval already reaches down to N = {fine} at 0.125",
     _fine),
    ("The lowest measured sliding friction found, {lit} (the literature's section above), lies between: above 0.1",
     _fine),
    ("below the boundary of f(26)'s sign ({drc} and {prc} for the two laws, from its finer steps)", ff.boundary),
]


#: The page's word on the same-physics check (studies/results/floor_full/code_check), by what it found.
CHECK = ("Rerun with today's code (its engine fingerprint {newcode}, the rows' {oldcode}), {nrun} of its runs in the "
         "cells {cells} (N = {ns}, seed 0; the README's \"Same physics\")")
SAME = "are the committed rows to the last digit"
DIFFERENT = "differ from the committed rows"


def test_the_page_says_what_the_check_found():
    c = ff.check()
    assert_on_page(CHECK + " " + (SAME if c["same"] else DIFFERENT), lambda: c)
    assert (DIFFERENT if c["same"] else SAME) not in " ".join(PAGE.read_text().split())


@pytest.mark.parametrize("phrase, compute", SENTENCES, ids=[p[:40] for p, _ in SENTENCES])
def test_the_page_quotes_the_full_grid(phrase, compute):
    assert_on_page(phrase, compute)


def _first_pass() -> dict:
    """beyond.md's first-pass paragraph (dem, mu_floor 0, 0.1, 0.5) read on the full grid."""
    t = ff.full_summary()
    z, o, h = (t.loc[("dem", m, 0.0)] for m in (0.0, 0.1, 0.5))
    r = csv("floor/summary.csv").set_index(["engine", "mu_floor", "mu_roll"])
    rz = r.loc[("dem", 0.0, 0.0)]
    assert rz.ci_low <= z.ci_high and z.ci_low <= rz.ci_high  # "agrees": the intervals overlap
    assert pd.isna(r.loc[("dem", 0.5, 0.0)].N_c) and h.N_c < 12 and h.ci_low < 10  # a crossing the reduced missed
    return {"nc0": ff.ci(z), "lo01": f"{o.ci_low:.1f}", "last01": ff.last(o), "nc05": ff.ci(h),
            **{k: ff.dip()[k] for k in ("near", "dat")}}


#: The full grid's corrections of docs/results/beyond.md and README.md: (phrase, fields, the pages that say it).
BEYOND, ROOT_README = PAGE.parent / "beyond.md", PAGE.parents[2] / "README.md"
ELSEWHERE: list[tuple[str, Callable[[], dict], tuple[Path, ...]]] = [
    ("the soft engine's floor (restitution {e_dem}) counter-rotates faster on the rolling floor than on the "
     "frictionless one (its full grid: f(37) = {d0} against {d5} rad/s with the viscous law, {p0} against {p5} with "
     "the Cundall–Strack law, at μ_floor = 0 and 0.5), though not step by step ({dstep} at 0.05 with the viscous "
     "law, {pstep} at 0.1 against {pprev} at 0.05 with the Cundall–Strack law", _f37, (BEYOND,)),
    ("the full grid of both soft laws in `studies/results/floor_full/` (N = 1–42, 4 seeds, every cell of the "
     "grid; {runs} runs)", ff.grid, (BEYOND, ROOT_README)),
    ("The full grid (N = 1–42, 4 seeds; docs/results/floor.md) agrees at μ_floor = 0 (N_c = {nc0}) and reads 0.1 "
     "and 0.5 otherwise: at 0.1 the loose pack's f comes within {near} rad/s of zero at N = {dat}, so the first "
     "crossing's interval reaches down to N = {lo01} (the reversal, its last crossing, at {last01}); at 0.5 it finds "
     "the crossing the first pass's N missed, at {nc05}", _first_pass, (BEYOND,)),
    ("the soft engines' headline result: there the experiment's single reversal near 32 holds at μ_floor = 0 and "
     "0.05, not from 0.1 on", lambda: {**ff.low(), **ff.dip(), **ff.high()}, (BEYOND,)),
]


@pytest.mark.parametrize("phrase, compute, pages", ELSEWHERE, ids=[p[:40] for p, _, _ in ELSEWHERE])
def test_the_user_pages_quote_the_full_grid(phrase, compute, pages):
    expected = " ".join(phrase.format(**compute()).split())
    for path in pages:
        assert expected in " ".join(path.read_text().split()), f"{path.name} should say: {expected!r}"


def test_the_locked_and_the_rolling_cells_are_all_there():
    """The full grid's rows cover every (mu_floor, mu_roll) of the grid for both laws (the page says so)."""
    t = ff.full_summary()
    want = {(e, m, r) for e in ff.LAWS for m in (0.0, 0.05, 0.1, 0.2, 0.5) for r in ff.ROLLS if not (r and m == 0)}
    assert set(t.index) == want and set(t.seeds) == {4} and set(t.runs) == {41 * 4}


if __name__ == "__main__":  # print the sentences to paste into the page
    for phrase, compute in [*SENTENCES, *((p, c) for p, c, _ in ELSEWHERE)]:
        print("\n" + phrase.format(**compute()))

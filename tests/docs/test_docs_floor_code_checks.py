"""docs/results/floor.md and the folders' READMEs on the engine code of the rows that pin MuJoCo's and Bullet's
boundary of f(26)'s sign: before those rows were added with ``--allow-mixed-physics``, one committed run of each
engine was rerun with today's code (``studies/results/floor/code_check_mujoco/``,
``studies/results/floor_bullet/code_check/``). MuJoCo's rerun is the committed row to the last digit; Bullet's is
not (its ring of wall boxes turned since), which the page says. So Bullet's cells were rerun on one code into
``studies/results/floor_bullet_ring/``: every row there is that code's, and the rows floor_bullet and the check
already had of it come back to the last digit (Bullet repeats a run). Recomputed from the committed rows."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from tests.docs.floor_page import BULLET, assert_on_page
from tests.docs.readme_tables import csv, num

#: The columns a run's physics decides (wall_s, git_rev and the physics column's code part are the run's own).
PHYSICS = ("f", "D", "omega_l", "omega_wall", "max_overlap", "steps", "dt", "config")
#: (engine, the committed folder, its check folder).
CHECKS = (("mujoco", "floor", "floor/code_check_mujoco"), ("bullet", "floor_bullet", "floor_bullet/code_check"))


def _pair(engine: str, folder: str, check: str) -> tuple:
    """The check's one row and the committed row of the same cell, N and seed."""
    new = csv(f"{check}/runs.csv")
    assert len(new) == 1 and new.engine.iloc[0] == engine
    r = new.iloc[0]
    old = csv(f"{folder}/runs.csv").query("engine == @engine and cell == @r.cell and n == @r.n and seed == @r.seed")
    assert len(old) == 1
    return r, old.iloc[0]


def _code(row) -> str:  # noqa: ANN001
    return dict(p.split("=", 1) for p in row["physics"].split(";"))["code"]


def test_mujocos_rerun_is_the_committed_row():
    new, old = _pair(*CHECKS[0])
    assert _code(new) != _code(old)  # another code fingerprint ...
    assert all(new[c] == old[c] for c in PHYSICS)  # ... and the same row


def test_bullets_rerun_is_not_the_committed_row():
    new, old = _pair(*CHECKS[1])
    assert _code(new) != _code(old) and new.config == old.config
    assert new.f != old.f and new.D != old.D  # the physics moved: the page must not call it the same


def test_bullets_one_code_folder_repeats_that_codes_rows():
    """floor_bullet_ring's rows are all one code's, the code of floor_bullet's 0.2 and 0.3 rows and of the check;
    each of those rows is floor_bullet_ring's row of the same cell, N and seed in every column a run's physics
    decides."""
    ring = csv(f"{BULLET}/runs.csv")
    codes = set(ring.apply(_code, axis=1))
    assert len(codes) == 1
    old = pd.concat([csv("floor_bullet/runs.csv"), csv("floor_bullet/code_check/runs.csv")])
    same = old[old.apply(_code, axis=1) == codes.pop()]
    assert set(same.cell) == {"mu0.1", "mu0.2", "mu0.3"} and len(same) == 9
    for _, r in same.iterrows():
        new = ring.query("cell == @r.cell and n == @r.n and seed == @r.seed")
        assert len(new) == 1 and all(new.iloc[0][c] == r[c] for c in PHYSICS), (r.cell, r.n, r.seed)
    first = csv("floor_bullet/runs.csv").query("cell in ('mu0', 'mu0.1', 'mu0.5')")
    assert (first.apply(_code, axis=1) != _code(ring.iloc[0])).all()  # the first ring's rows: the other code


@pytest.mark.parametrize("phrase", [
    "a rerun of the committed cell 0.1 at N = 26, seed 0, gave f = {bf} against {bo} rad/s and D = {bd} against {bdo} "
    "(`studies/results/floor_bullet/code_check/`) (within that cell's error of its seed mean, {be}, but not the same "
    "row)",
    "a rerun of its committed cell 0.1 at N = 26, seed 0, gave the committed row to the last digit (f = {mf} rad/s)",
])
def test_the_page_quotes_the_checks(phrase):
    def compute() -> dict:
        m, _ = _pair(*CHECKS[0])
        b, bo = _pair(*CHECKS[1])
        cell = csv("floor_bullet/summary.csv").query("engine == 'bullet' and cell == @b.cell").iloc[0]
        assert abs(b.f - bo.f) < cell.f_26_err  # the rerun's difference is "within that cell's error"
        return {"mf": num(m.f, "+.4f"), "bf": num(b.f, "+.3f"), "bo": num(bo.f, "+.3f"), "bd": f"{b.D:.0f}",
                "bdo": f"{bo.D:.0f}", "be": f"{cell.f_26_err:.2f}"}

    assert_on_page(phrase, compute)


def test_the_page_says_what_the_turned_ring_moved():
    """The cells both rings ran (floor_bullet's first ring, floor_bullet_ring's turned one): the largest change of
    f at N = 10, 26 and 37 in combined errors of the two seed means, and every N_c interval overlapping."""
    def compute() -> dict:
        a = csv("floor_bullet/summary.csv").set_index("cell")
        b = csv(f"{BULLET}/summary.csv").set_index("cell")
        cells = [c for c in a.index if c in b.index and _code(csv("floor_bullet/runs.csv").query("cell == @c").iloc[0])
                 != _code(csv(f"{BULLET}/runs.csv").iloc[0])]
        assert sorted(cells) == ["mu0", "mu0.1", "mu0.5", "mu0.5_roll0.01"]

        def z(c: str, n: int) -> float:
            x, y = a.loc[c], b.loc[c]
            return abs(x[f"f_{n}"] - y[f"f_{n}"]) / math.hypot(x[f"f_{n}_err"], y[f"f_{n}_err"])

        assert all(a.loc[c, "ci_low"] <= b.loc[c, "ci_high"] and b.loc[c, "ci_low"] <= a.loc[c, "ci_high"]
                   for c in cells)
        worst = max(z(c, n) for c in cells for n in (10, 26, 37))
        return {"z": f"{math.ceil(worst * 10) / 10:.1f}"}

    assert_on_page("the turned ring moves f(10), f(26) and f(37) of the cells both rings ran by at most {z} combined "
                   "errors of their seed means, and each N_c's interval overlaps the first pass's", compute)

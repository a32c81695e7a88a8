"""docs/results/floor.md and the folders' READMEs on the engine code of the rows that pin MuJoCo's and Bullet's
boundary of f(26)'s sign: before those rows were added with ``--allow-mixed-physics``, one committed run of each
engine was rerun with today's code (``studies/results/floor/code_check_mujoco/``,
``studies/results/floor_bullet/code_check/``). MuJoCo's rerun is the committed row to the last digit; Bullet's is
not (its ring of wall boxes turned since), which the page says. Recomputed from the committed rows."""

from __future__ import annotations

import pytest

from tests.docs.floor_page import assert_on_page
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

"""The documentation's numbers about the Box2D engine, recomputed from its committed tables (bench_box2d_*.csv,
the main study's box2d rows), the way tests/docs/test_readme_numbers.py does for the rest: each phrase with its
``{fields}`` must appear in the README or the docs pages (a failing phrase names what they should say)."""

from __future__ import annotations

import re

import pytest

from tests.docs.readme_tables import csv, num
from tests.docs.test_readme_numbers import readme


def _wall() -> dict:
    w = csv("bench_box2d_wall.csv").set_index(["wall", "wall_segments"])
    return {"kick_chain": num(w.loc[("chain", 96), "max_abs_kick"], ".3f"),
            "kick_edges": num(w.loc[("edges", 96), "max_abs_kick"], ".3f"),
            "kick_bound": num(w.loc[("chain", 96), "kick_bound_sin_pi_M_1_e"], ".3f"),
            "lag_edges384": num(w.loc[("edges", 384), "rolling_lag"], ".3f"),
            "lag_chain384": num(w.loc[("chain", 384), "rolling_lag"], ".3f"),
            "lag_chain96": num(w.loc[("chain", 96), "rolling_lag"], ".3f")}


def _cost() -> dict:
    c = csv("bench_box2d_cost.csv").query("engine == 'box2d'").set_index(["n", "config"])
    return {"one_circle": num(100 * (1 / c.loc[(37, "one circle a disk"), "ratio_to_default"] - 1), ".0f"),
            "mm_ratio": num(c.loc[(37, "length_unit=0.1 (mm)"), "ratio_to_default"], ".2f"),
            "r10": num(c.loc[(10, "default"), "ratio_to_pymunk"], ".2f"),
            "r37": num(c.loc[(37, "default"), "ratio_to_pymunk"], ".2f"),
            "r300": num(c.loc[(300, "default"), "ratio_to_pymunk"], ".2f"),
            "cont": num(100 * (c.loc[(37, "continuous=True"), "ratio_to_default"] - 1), ".0f")}


def _unit() -> dict:
    u = csv("bench_box2d_unit.csv")
    above = u[u.v_approach > u.velocity_threshold_cm_s]
    below = u[u.v_approach < u.velocity_threshold_cm_s]
    assert (below.e_measured.abs() < 1e-6).all()  # no bounce below the threshold, in both units
    err = ((above.e_measured - above.e_scene).abs() / above.e_scene).max()
    return {"e_err": f"{err:.0e}"}


CLAIMS: list[tuple[str, object]] = [
    ("the largest sideways kick is {kick_chain} of the impact speed with the chain against {kick_edges} with edges "
     "at M = 96 (the facet tilt alone allows sin(π/M)(1 + e) = {kick_bound})", _wall),
    ("(trailing angle {lag_edges384} rad against {lag_chain384} with the chain)", _wall),
    ("A rolling disk trails the drive by ≈ 4/M rad as in pymunk ({lag_chain96} at M = 96)", _wall),
    ("The second circle makes a step {one_circle} % dearer at N = 37 than one circle", _cost),
    ("a step costs {mm_ratio}× as much at N = 37", _cost),
    ("relative error at most {e_err} in the unit table above the threshold", _unit),
    ("{r10}× pymunk's at N = 10, {r37}× at N = 37, {r300}× at N = 300", _cost),
    ("would add {cont} % at N = 37", _cost),
]


@pytest.mark.parametrize("phrase, compute", CLAIMS, ids=[re.sub(r"\W+", "_", p[:40]) for p, _ in CLAIMS])
def test_docs_quote_the_box2d_tables(phrase, compute):
    expected = " ".join(phrase.format(**compute()).split())
    assert expected in readme(), f"the docs should say: {expected!r}"


def fill(text: str) -> str:
    """``text`` with every claim's ``{fields}`` filled in (used once to write the numbers into the docs)."""
    values: dict = {}
    for _, compute in CLAIMS:
        values.update(compute())
    return re.sub(r"\{(\w+)\}", lambda m: values.get(m.group(1), m.group(0)), text)

"""Shared helpers of the floor results page's tests (docs/results/floor.md): the page's text, the committed
floor tables read per engine, and the page's number formats. The tests are split by topic:
tests/docs/test_docs_floor_page.py (the table, the README's sensitivities, beyond.md's floor claims),
test_docs_floor_models.py (what the floor does, per model) and test_docs_floor_compare.py (where the models agree
and disagree, the controlled tests, what it says about the experiment)."""

from __future__ import annotations

from collections.abc import Callable

import pandas as pd

from tests.docs.readme_tables import RESULTS, csv, num

PAGE = RESULTS.parent.parent / "docs" / "results" / "floor.md"

#: The floor friction axis of the study's cells (no rolling resistance).
MUS = (0.0, 0.05, 0.1, 0.2, 0.5)
#: Bullet's floor cells the page quotes: the folder whose rows are all one code's (its ring of wall boxes as
#: today's; studies/results/floor_bullet's first pass mixes two rings, its README).
BULLET = "floor_bullet_ring"

#: A page claim: a phrase with {fields} and the function that recomputes its fields from the tables.
Claim = tuple[str, Callable[[], dict]]


def page() -> str:
    """docs/results/floor.md, whitespace-normalised."""
    return " ".join(PAGE.read_text().split())


def assert_on_page(phrase: str, compute: Callable[[], dict]) -> None:
    """The phrase with its recomputed fields is on the page."""
    expected = " ".join(phrase.format(**compute()).split())
    assert expected in page(), f"docs/results/floor.md should say: {expected!r}"


def pm(r: pd.Series, n: int) -> str:
    """f(n) ± its error [rad/s] of a summary row, "—" where that N did not run."""
    v, e = r[f"f_{n}"], r[f"f_{n}_err"]
    return "—" if pd.isna(v) else f"{num(v, '+.2f')} ± {e:.2f}"


def nc(r: pd.Series) -> str:
    """N_c [95 % interval] of a summary row, or why there is none."""
    if not pd.isna(r["N_c"]):
        return f"{r['N_c']:.1f} [{r['ci_low']:.1f}, {r['ci_high']:.1f}]"
    if r["f_at_n_min"] <= 0:
        return f"none: f ≤ 0 from N = {r['n_min']:g}"
    return f"none: f > 0 up to N = {r['n_max']:g}"


def ci(r: pd.Series) -> str:
    """N_c [95 % interval] of a row that has a crossing."""
    return f"{r['N_c']:.1f} [{r['ci_low']:.1f}, {r['ci_high']:.1f}]"


def summary(engine: str) -> pd.DataFrame:
    """The floor study's summary rows of ``engine``, indexed by (mu_floor, mu_roll)."""
    return csv("floor/summary.csv").query("engine == @engine").set_index(["mu_floor", "mu_roll"])


def listing(values: list[str]) -> str:
    """"a, b and c"."""
    return ", ".join(values[:-1]) + f" and {values[-1]}"


def sci(x: float) -> str:
    """2.0e-06 -> "2·10⁻⁶" (one significant digit, the page's notation)."""
    mant, exp = f"{x:.0e}".split("e")
    sup = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")
    return f"{mant}·10{str(int(exp)).translate(sup)}"


def key(m: float) -> str:
    """A field-name suffix for mu_floor m: 0.05 -> "005"."""
    return f"{m:g}".replace(".", "")

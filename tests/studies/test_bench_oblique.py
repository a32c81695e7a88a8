"""studies/bench/oblique.py: the committed oblique-impact tables are what the code computes."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from studies.bench import oblique
from studies.bench.common import RESULTS


@pytest.mark.parametrize("kind", ["wall", "disk"])
def test_committed_coulomb_table_row_recomputes(kind):
    """v_t = v_n, both rules: the committed oblique_coulomb.csv row is today's phase-averaged impact; the
    total rule throws the slip back more than the spring-only rule, near the sticking closed form."""
    table = pd.read_csv(RESULTS / "oblique_coulomb.csv")
    rows = table[(table.kind == kind) & (table.vt_over_vn == 1.0)].set_index("rule")
    base = oblique.engines.get("dem-spring").default_config()
    for rule in ("total", "spring_only"):
        runs = [oblique.impact("dem-spring", kind, 1.0, phase=p, config=base.replace(tangential_coulomb=rule))
                for p in oblique.PHASES]
        assert np.mean([r["slip_ratio"] for r in runs]) == pytest.approx(rows.loc[rule, "slip_ratio"], rel=1e-5)
    assert rows.loc["total", "slip_ratio"] < rows.loc["spring_only", "slip_ratio"] - 0.05
    assert abs(rows.loc["total", "slip_ratio"] - rows.loc["total", "sticking_slip_ratio"]) < 0.02

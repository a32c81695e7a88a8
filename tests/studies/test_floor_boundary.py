"""studies.floor_boundary: the first + to - sign change of f(26) along mu_floor, interpolated, with its interval
from the seed errors, against closed forms on made-up tables."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from studies.floor_boundary import boundaries, main, sign_boundary


def _table(mus, f, err, engine="dem", roll=0.0):
    return pd.DataFrame({"engine": engine, "mu_roll": roll, "mu_floor": mus, "f_26": f, "f_26_err": err})


def test_the_crossing_is_the_linear_interpolation_and_its_interval_the_propagated_error():
    t = _table([0.0, 0.1, 0.2, 0.5], [3.0, 1.0, -1.0, -2.0], [0.05, 0.05, 0.05, 0.05])
    b = sign_boundary(t, "dem")
    assert b["mu_c"] == pytest.approx(0.15) and (b["below"], b["above"]) == (0.1, 0.2)
    assert b["sign_changes"] == 1 and b["p_none"] == 0.0
    # d mu_c = dmu / (f1 - f2)^2 * sqrt(f2^2 e1^2 + f1^2 e2^2) = 0.1 / 4 * 0.05 * sqrt(2): the 95 % half width
    half = 1.96 * 0.1 / 4 * 0.05 * np.sqrt(2)
    assert b["ci_low"] == pytest.approx(0.15 - half, rel=0.02)
    assert b["ci_high"] == pytest.approx(0.15 + half, rel=0.02)


def test_the_first_crossing_counts_and_a_flat_row_has_none():
    t = pd.concat([_table([0.0, 0.1, 0.2, 0.3], [1.0, -1.0, 1.0, -1.0], 0.01),
                   _table([0.0, 0.1], [1.0, 2.0], 0.01, engine="flat"),
                   _table([0.0, 0.1], [-1.0, 1.0], 0.01, roll=0.01)])  # another series: not mixed in
    b = sign_boundary(t, "dem")
    assert b["mu_c"] == pytest.approx(0.05) and b["sign_changes"] == 3
    flat = sign_boundary(t, "flat")
    assert np.isnan(flat["mu_c"]) and flat["p_none"] == 1.0 and np.isnan(flat["ci_low"])
    assert list(boundaries(t)["engine"]) == ["dem", "flat"]
    # within the errors of 0 at both ends: the draws often have no crossing
    assert sign_boundary(_table([0.0, 0.1], [0.01, -0.01], 1.0), "dem")["p_none"] > 0.3


def test_the_command_line_refuses_bad_arguments_in_one_line(tmp_path, capsys):
    assert main([]) == 2 and main([str(tmp_path / "none")]) == 2 and main([str(tmp_path), "x"]) == 2
    assert capsys.readouterr().err.count("usage:") == 3


@pytest.mark.parametrize(("mus", "drawn"), [([0.0, 0.1, 0.2, 0.3, 0.5], True), ([0.0, 0.1, 0.2, 0.5], False)])
def test_the_f_panel_bands_a_boundary_placed_by_cells_a_grid_step_apart(mus, drawn):
    """fig_floor_plane.png's f panel: a band where the bracketing cells are at most 0.1 apart (MuJoCo's 0.2-0.3,
    Bullet's 0.1-0.2), none over a wider bracket (MuJoCo's 0.2-0.5 alone is no measurement)."""
    from matplotlib.figure import Figure

    from studies.floor_plane import _boundary

    f = {0.0: 3.0, 0.1: 2.0, 0.2: 1.0, 0.3: -0.5, 0.5: -1.0}
    ax = Figure().add_subplot()
    _boundary(ax, _table(mus, [f[m] for m in mus], 0.05), "dem")
    assert (len(ax.patches) == 1) is drawn

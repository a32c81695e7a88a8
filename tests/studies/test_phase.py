"""swirl study phase: the grid (paper point run once, shared by every axis), a tiny run, the N_c line, plots."""

from __future__ import annotations

import pandas as pd
import pytest

from studies import cli
from studies.phase import AXES, load_runs, phase_cells
from tests.helpers import assert_labelled, capture_figures


def test_cells_share_one_paper_point():
    cells = phase_cells()
    names = [c.tags["cell"] for c in cells]
    assert names.count("paper") == 1 and len(names) == len(set(names))
    for c in cells:
        axis = c.tags["axis"]
        if axis == "paper":
            assert c.scene == {}
            continue
        assert c.tags["value"] != AXES[axis]["paper"]
        assert set(c.scene) == set(AXES[axis]["fields"])
    mu = [c for c in cells if c.tags["axis"] == "mu"]
    assert all(c.scene["mu_disk"] == c.scene["mu_wall"] for c in mu)


@pytest.mark.slow
def test_tiny_phase_run_line_and_plot(tmp_path, monkeypatch):
    out = tmp_path / "phase"
    argv = ["study", "phase", "--n", "2,3", "--periods", "1", "--settle", "0", "--seeds", "1",
            "--seeds-pymunk", "1", "--only", "paper,amplitude=0.8,frequency=4", "--engines", "pymunk",
            "--jobs", "1", "--n-boot", "20", "--out", str(out)]
    assert cli.main(argv) == 0
    runs = pd.read_csv(out / "runs.csv")
    assert len(runs) == 6 and (runs["status"] == "ok").all()
    merged = load_runs(out)
    # the paper rows appear once per axis, at the paper's value
    for axis, spec in AXES.items():
        assert len(merged[(merged["axis"] == axis) & (merged["value"] == spec["paper"])]) == 2
    line = pd.read_csv(out / "nc_line.csv")
    assert {"axis", "value", "engine", "N_c", "ci_low", "ci_high", "peak_acceleration"} <= set(line.columns)
    amp = line[(line["axis"] == "amplitude") & (line["value"] == 0.8)]
    assert abs(amp["peak_acceleration"].iloc[0] - 0.8 * (2 * 3.141592653589793 * 2.5) ** 2) < 1e-6
    figs = capture_figures(monkeypatch)
    assert cli.main(["plot", "phase", str(out)]) == 0
    assert_labelled(figs["fig_phase.png"], legend=("paper (N_c=32)",), units=False)

"""swirl study stiffness: the cells, a tiny resumable run, nc_line.csv, the figure, bad options refused."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from studies import cli
from studies.stiffness import dependence, stiffness_cells
from tests.helpers import assert_labelled, capture_figures


def test_cells_vary_only_the_spring_of_dem_spring():
    cells = stiffness_cells()
    assert [c.tags["cell"] for c in cells] == ["kt=1/7", "kt=2/7", "kt=1/2", "kt=1"]
    for c in cells:
        assert c.engines == ("dem-spring",) and c.scene == {}
        assert c.config == {"dem-spring": {"tangential_stiffness_ratio": c.tags["kt_ratio"]}}
    assert math.isclose(cells[1].tags["kt_ratio"], 2 / 7)


def test_dependence_of_a_constant_and_of_a_step():
    rows = [{"observable": "f", "kt_ratio": k, "N_c": nc, "ci_low": nc - 0.392, "ci_high": nc + 0.392}
            for k, nc in ((0.25, 32.0), (0.5, 32.0), (1.0, 33.0))]  # sigma = 0.2 each
    d = dependence(pd.DataFrame(rows))
    assert d["dof"] == 2 and math.isclose(d["mean"], 32 + 1 / 3)
    assert math.isclose(d["max_sigma"], 1 / math.hypot(0.2, 0.2)) and d["pair_high"] == 1.0
    assert math.isclose(d["chi2"], (2 * (1 / 3) ** 2 + (2 / 3) ** 2) / 0.04)
    # log2 k = -2, -1, 0 with N_c 32, 32, 33, equal weights: least-squares slope 1/2 disk per doubling
    assert math.isclose(d["slope"], 0.5) and math.isclose(d["slope_err"], 0.2 / math.sqrt(2))


@pytest.mark.slow
def test_tiny_stiffness_study_runs_resumes_and_plots(tmp_path, capsys, monkeypatch):
    out = tmp_path / "stiff"
    argv = ["study", "stiffness", "--quick", "--only", "kt=1/7,kt=1", "--periods", "1", "--settle", "0",
            "--jobs", "1", "--n-boot", "20", "--out", str(out)]
    assert cli.main(argv) == 0
    runs = pd.read_csv(out / "runs.csv")
    assert len(runs) == 8 and (runs["status"] == "ok").all()  # 2 cells x N = 30, 34 x 2 seeds
    assert set(runs["engine"]) == {"dem-spring"} and set(runs["cell"]) == {"kt=1/7", "kt=1"}
    for cell, ratio in (("kt=1/7", 1 / 7), ("kt=1", 1.0)):
        assert f'"tangential_stiffness_ratio": {ratio!r}' in runs[runs["cell"] == cell]["config"].iloc[0]
    line = pd.read_csv(out / "nc_line.csv")
    assert len(line) == 4 and set(line["observable"]) == {"f", "omega_l"}
    assert {"N_c", "ci_low", "ci_high", "boot_no_crossing", "seeds"} <= set(line.columns)
    assert "constant in k_t/Y?" in capsys.readouterr().out
    assert cli.main(argv) == 0  # resume: nothing left to do
    assert "0 runs to do" in capsys.readouterr().err
    more = [a if a != "kt=1/7,kt=1" else "kt=1/7,kt=1,kt=1/2" for a in argv]  # another cell adds rows
    assert cli.main(more) == 0
    assert "4 runs to do" in capsys.readouterr().err
    assert len(pd.read_csv(out / "runs.csv")) == 12
    figs = capture_figures(monkeypatch)
    assert cli.main(["plot", "stiffness", str(out)]) == 0
    assert_labelled(figs["fig_stiffness.png"], legend=("k_t/Y = 1/7", "k_t/Y = 1/2", "k_t/Y = 1"), min_series=3)


@pytest.mark.parametrize(("extra", "needle"), [
    (["--engines", "dem"], "--engines"),
    (["--set-dem-spring", "tangential_stiffness_ratio=0.5"], "--set-dem-spring tangential_stiffness_ratio"),
    (["--set-dem-spring", "tangential=viscous"], "--set-dem-spring tangential=viscous"),
    (["--only", "kt=3"], "--only"),
    (["--n", "30,0"], "--n"),
])
def test_bad_options_are_one_line_before_any_work(extra, needle, tmp_path, capsys):
    out = tmp_path / "stiff"
    assert cli.main(["study", "stiffness", "--quick", "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("swirl: error:") and needle in err[0], err
    assert not (out / "runs.csv").exists()

"""swirl study ablation: variant definitions, restitution through gamma_N, a tiny resumable run, the summary."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from reference_dem import Scene
from studies import cli
from studies.ablation import ablation_cells, gamma_for_restitution, paired_change
from tests.helpers import assert_labelled, capture_figures


@pytest.mark.parametrize("e", [0.1, 0.4, 0.664, 0.95])
def test_gamma_for_restitution_round_trip(e):
    g = gamma_for_restitution(e)
    assert math.isclose(Scene(gamma_n=g).restitution_disk, e, rel_tol=1e-9)


def test_gamma_for_paper_restitution_is_paper_gamma():
    paper = Scene()
    assert math.isclose(gamma_for_restitution(paper.restitution_disk), paper.gamma_n, rel_tol=1e-9)


def test_cells_are_valid_scenes_and_unique():
    cells = ablation_cells()
    names = [c.tags["variant"] for c in cells]
    assert len(names) == len(set(names))
    assert {"baseline", "no_wall_friction", "no_disk_friction", "no_friction", "sphere_inertia"} <= set(names)
    for c in cells:
        Scene(n=40, **c.scene)  # fits and is not overdamped
    clip = next(c for c in cells if c.tags["variant"] == "clipped_force")
    assert clip.engines == ("dem",) and clip.config == {"dem": {"clip_attraction": True}}
    assert not clip.runs_on("pymunk") and all(c.runs_on("pymunk") for c in cells if c is not clip)
    no_wall = next(c for c in cells if c.tags["variant"] == "no_wall_friction")
    assert no_wall.scene == {"mu_wall": 0.0}


def test_paired_change():
    a = pd.DataFrame({"n": [1, 2, 3], "seed": [0, 0, 0], "f": [1.0, 2.0, 4.0]})
    b = pd.DataFrame({"n": [1, 2, 4], "seed": [0, 0, 0], "f": [0.5, 1.0, 9.0]})
    d, err, count = paired_change(a, b)
    assert count == 2 and math.isclose(d, 0.75) and math.isclose(err, 0.25)


@pytest.mark.slow
def test_tiny_ablation_runs_resumes_and_summarises(tmp_path, capsys, monkeypatch):
    out = tmp_path / "abl"
    argv = ["study", "ablation", "--n", "2,3", "--periods", "1", "--settle", "0", "--seeds", "1",
            "--seeds-pymunk", "1", "--only", "baseline,no_wall_friction,clipped_force", "--jobs", "1",
            "--n-boot", "20", "--out", str(out)]
    assert cli.main(argv) == 0
    runs = pd.read_csv(out / "runs.csv")
    # baseline and no_wall_friction on both engines, clipped_force on dem only: 5 cells x 2 N
    assert len(runs) == 10 and (runs["status"] == "ok").all()
    assert set(runs[runs["variant"] == "clipped_force"]["engine"]) == {"dem"}
    assert '"clip_attraction": true' in runs[runs["variant"] == "clipped_force"]["config"].iloc[0]
    summary = pd.read_csv(out / "summary.csv")
    base = summary[summary["variant"] == "baseline"]
    assert (base["df_vs_baseline"] == 0).all()
    capsys.readouterr()
    assert cli.main(argv) == 0  # resume: nothing left to do
    assert "0 runs to do" in capsys.readouterr().err
    assert len(pd.read_csv(out / "runs.csv")) == 10
    longer = list(argv)
    longer[argv.index("--periods") + 1] = "2"  # another run length: another study, refused
    assert cli.main(longer) == 2
    assert "other settings" in capsys.readouterr().err
    more = [a if a != "2,3" else "2,3,4" for a in argv]  # more N values only add rows to the same table
    assert cli.main(more) == 0
    assert "5 runs to do" in capsys.readouterr().err
    assert len(pd.read_csv(out / "runs.csv")) == 15
    figs = capture_figures(monkeypatch)
    assert cli.main(["plot", "ablation", str(out)]) == 0
    assert_labelled(figs["fig_ablation_f.png"], legend=("paper: μ = 0.5", "no wall friction"), min_series=3)
    assert_labelled(figs["fig_ablation_nc.png"], legend=("paper N_c = 32",), units=False)
    bad = [a if a != "baseline,no_wall_friction,clipped_force" else "nonsense" for a in argv]
    assert cli.main(bad) == 2  # unknown variant names are refused before any work
    assert "unknown cell(s) ['nonsense']" in capsys.readouterr().err

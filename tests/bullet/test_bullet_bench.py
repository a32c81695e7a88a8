"""``swirl bench bullet``'s f sections on a tiny plan (the constants cut to a few dozen steps): every run is a row,
the summary compares each setting with the section's reference and the page names the command. Each run's row is
written as the run ends and a rerun resumes: an interrupted bench keeps its finished runs and does not redo them,
and the committed folder resumes with nothing to do."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest

pytest.importorskip("pybullet")

from studies.bench import bullet_bench as bb  # noqa: E402
from studies.cli import main  # noqa: E402


def test_the_iterations_and_dt_sections_write_their_runs_and_summaries(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(bb, "SETTLE", 0.0)
    monkeypatch.setattr(bb, "PERIODS", 0.02)  # 40 steps at the default dt
    monkeypatch.setattr(bb, "ITERATIONS", (5, 50))
    monkeypatch.setattr(bb, "DTS", (2e-4, 5e-4))
    out = tmp_path / "bench"
    assert main(["bench", "bullet", "--only", "iterations,dt", "--seeds", "2", "--out", str(out)]) == 0
    for section, key, ref in (("iterations", "iterations", 50), ("dt", "dt", 2e-4)):
        runs = pd.read_csv(out / f"bench_bullet_{section}_runs.csv")
        assert len(runs) == 4 and (runs.status == "ok").all() and runs.f.notna().all()
        summary = pd.read_csv(out / f"bench_bullet_{section}.csv").set_index(key)
        assert list(summary.seeds) == [2, 2] and summary.loc[ref, "f_minus_ref"] == 0.0
        other = [k for k in summary.index if k != ref][0]
        assert summary.loc[other, "f_minus_ref"] == pytest.approx(summary.loc[other, "f"] - summary.loc[ref, "f"])
    assert {"overlap_mean_cm", "overlap_max_cm"} <= set(pd.read_csv(out / "bench_bullet_iterations.csv").columns)
    page = (out / "bench_bullet_dt_iterations.md").read_text()
    assert "`swirl bench bullet --only dt,iterations --jobs 1 --seeds 2`" in page and "## f against iterations" in page


def _tiny(monkeypatch) -> None:
    monkeypatch.setattr(bb, "SETTLE", 0.0)
    monkeypatch.setattr(bb, "PERIODS", 0.01)  # 20 steps at the default dt
    monkeypatch.setattr(bb, "DTS", (2e-4, 5e-4))


def test_an_interrupted_bench_keeps_its_finished_runs_and_a_rerun_does_not_redo_them(monkeypatch, tmp_path, capsys):
    _tiny(monkeypatch)
    worker, ran = bb._worker, []

    def interrupted_after_the_first(task, progress):
        if ran:
            raise KeyboardInterrupt  # Ctrl-C during the second run
        ran.append(task)
        return worker(task, progress)

    out = tmp_path / "bench"
    argv = ["bench", "bullet", "--only", "dt", "--seeds", "2", "--out", str(out)]
    monkeypatch.setattr(bb, "_worker", interrupted_after_the_first)
    assert main(argv) == 130
    path = out / "bench_bullet_dt_runs.csv"
    first = pd.read_csv(path)
    assert len(first) == 1 and first.status.iloc[0] == "ok" and first.git_rev.notna().all()
    (entry,) = json.loads((out / "provenance.json").read_text())
    assert entry["finished_runs"] == 1 and "interrupted" in entry
    redone = []
    monkeypatch.setattr(bb, "_worker", lambda task, progress: redone.append(task) or worker(task, progress))
    assert main(argv) == 0
    assert ran[0] not in redone and len(redone) == 3  # the other three of 2 dt x 2 seeds
    runs = pd.read_csv(path)
    assert len(runs) == 4 and runs.iloc[0].equals(first.iloc[0])  # the first row kept, as written
    assert list(pd.read_csv(out / "bench_bullet_dt.csv").seeds) == [2, 2]
    assert "dt: 1 of 4 runs already in bench_bullet_dt_runs.csv; running 3" in capsys.readouterr().err


def test_the_committed_folder_resumes_with_nothing_to_do(monkeypatch, tmp_path, capsys):
    """Its runs tables (made before the rows were keyed by erp, settle and periods, which they ran at 0, 10 and 20)
    resume: no run, the same seed means, provenance.json not written."""
    committed = Path(bb.__file__).resolve().parents[1] / "results" / "bench" / "bullet"
    out = tmp_path / "bullet"
    shutil.copytree(committed, out)
    monkeypatch.setattr(bb, "_worker", lambda task, progress: pytest.fail(f"ran {task}"))
    for only, seeds in (("dt", "4"), ("iterations", "2")):
        before = (out / f"bench_bullet_{only}_runs.csv").read_bytes()
        assert main(["bench", "bullet", "--only", only, "--seeds", seeds, "--out", str(out)]) == 0
        assert (out / f"bench_bullet_{only}_runs.csv").read_bytes() == before
        pd.testing.assert_frame_equal(pd.read_csv(out / f"bench_bullet_{only}.csv"),
                                      pd.read_csv(committed / f"bench_bullet_{only}.csv"))
    assert not (out / "provenance.json").exists()
    assert "runs already in" in capsys.readouterr().err


def test_the_stability_solver_and_elastic_sections_resume_too(monkeypatch, tmp_path, capsys):
    _tiny(monkeypatch)
    for name, value in (("STABILITY_DTS", (2e-4,)), ("STABILITY_SEEDS", (0,)), ("STABILITY_SETTLE", 0.0),
                        ("STABILITY_PERIODS", 0.01), ("SOLVER", ((2e-4, 50, 0.0), (2e-4, 10, 0.2))),
                        ("ELASTIC_E", (0.664, 1.0)), ("ELASTIC_DRIVEN_E", (0.664,)), ("ELASTIC_UNDRIVEN_S", 0.004),
                        ("ELASTIC_DRIVEN_PERIODS", 0.01)):
        monkeypatch.setattr(bb, name, value)
    out = tmp_path / "bench"
    argv = ["bench", "bullet", "--only", "stability,solver,elastic", "--seeds", "1", "--out", str(out)]
    assert main(argv) == 0
    lengths = {sec: len(pd.read_csv(out / f"bench_bullet_{sec}_runs.csv"))
               for sec in ("stability", "solver", "elastic")}
    assert lengths == {"stability": 1, "solver": 2, "elastic": 10}  # elastic: 2 erp x 2 mu x 2 e + 2 engines driven
    assert list(pd.read_csv(out / "bench_bullet_stability.csv").columns) == ["dt", "seed", "guard", "status",
                                                                                "reason", "f"]
    elastic = pd.read_csv(out / "bench_bullet_elastic.csv")
    assert set(elastic.engine) == {"bullet", "pymunk"} and (elastic.status == "ok").all()
    assert len(pd.read_csv(out / "bench_bullet_solver.csv")) == 2
    before = {p.name: p.read_bytes() for p in out.glob("*_runs.csv")}
    capsys.readouterr()
    monkeypatch.setattr(bb, "_worker", lambda task, progress: pytest.fail(f"ran {task}"))
    monkeypatch.setattr(bb, "_elastic_worker", lambda task, progress: pytest.fail(f"ran {task}"))
    assert main(argv) == 0
    assert {p.name: p.read_bytes() for p in out.glob("*_runs.csv")} == before
    assert "elastic: 10 of 10 runs already in" in capsys.readouterr().err

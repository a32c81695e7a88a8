"""``swirl study NAME --estimate``: the plan and the cost estimate, and nothing run or written (no folder,
settings.json, provenance entry, table or lock), in a new folder and in one that holds runs."""

from __future__ import annotations

import csv
import io
import shutil
from pathlib import Path

from studies.cli import main

ROOT = Path(__file__).resolve().parents[2]

#: The smallest reversal study: one dem run of N = 5 (a second or two).
TINY = ["study", "reversal", "--engines", "dem", "--n", "5", "--seeds", "1", "--periods", "1", "--settle", "0",
        "--jobs", "1", "--n-boot", "10"]


def _files(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (relative path -> bytes)."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_reversal_estimate_in_a_new_folder_prints_it_and_creates_nothing(tmp_path, capsys):
    assert main([*TINY, "--n", "5,6", "--estimate", "--out", str(tmp_path / "x")]) == 0
    err = capsys.readouterr().err
    assert "reversal study in" in err and "2 runs to do, 0 already done" in err
    assert "reversal study: estimated ~" in err and "memory about" in err
    assert list(tmp_path.iterdir()) == []  # no folder, no lock


def test_reversal_estimate_of_a_finished_study_counts_its_runs_and_changes_no_byte(tmp_path, capsys):
    out = tmp_path / "s"
    assert main([*TINY, "--out", str(out)]) == 0
    before = _files(out)
    assert {"runs.csv", "settings.json", "provenance.json"} <= set(before)
    capsys.readouterr()
    # More N: one run to plan, none made; the same command: nothing to do (and no summary rewritten).
    assert main([*TINY, "--n", "5,6", "--estimate", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "1 runs to do, 1 already done" in err and "reversal study: estimated ~" in err
    # The N grow in settings.json only when runs start: an estimate must not say the file was "extended".
    assert "settings.json: grows (n now [5, 6]); written when the runs start" in err and "extended" not in err
    assert main([*TINY, "--estimate", "--out", str(out)]) == 0
    assert "0 runs to do, 1 already done" in capsys.readouterr().err
    assert _files(out) == before


def test_an_estimate_of_a_folder_with_a_torn_row_warns_and_changes_no_byte(tmp_path, capsys):
    """A torn last row (a run killed mid-write) is dropped with its warning, but only a run (under the lock)
    rewrites the file: an estimate takes no lock, and a write there would race the study that owns the folder."""
    out = tmp_path / "s"
    assert main([*TINY, "--out", str(out)]) == 0
    runs = out / "runs.csv"
    runs.write_text(runs.read_text() + runs.read_text().splitlines()[1][:40])  # half a second row, no newline
    before = _files(out)
    capsys.readouterr()
    assert main([*TINY, "--n", "5,6", "--estimate", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "runs.csv" in err and "line 3" in err and "1 runs to do, 1 already done" in err
    assert _files(out) == before
    # The run that follows rewrites the table without the torn row before it appends its own.
    assert main([*TINY, "--n", "5,6", "--out", str(out)]) == 0
    rows = list(csv.DictReader(io.StringIO(runs.read_text())))
    assert sorted(r["n"] for r in rows) == ["5", "6"] and all(None not in r and r["status"] for r in rows)


def test_floor_estimate_in_a_new_folder_prints_it_and_creates_nothing(tmp_path, capsys):
    assert main(["study", "floor", "--engines", "dem", "--only", "mu0", "--n", "10", "--estimate",
                 "--out", str(tmp_path / "f")]) == 0
    err = capsys.readouterr().err
    assert "floor study in" in err and "runs to do, 0 already done" in err and "floor study: estimated ~" in err
    assert list(tmp_path.iterdir()) == []


def test_floor_estimate_of_the_committed_folder_reports_its_runs_and_changes_no_byte(tmp_path, capsys):
    out = tmp_path / "floor"
    out.mkdir()
    for name in ("settings.json", "runs.csv"):
        shutil.copy(ROOT / "studies/results/floor" / name, out / name)
    before = _files(out)
    # The committed folder's first command (its README), asked for more N (one more run per cell and seed).
    args = ["study", "floor", "--reduced", "--engines", "dem", "--set-dem", "backend=numba", "--only",
            "mu0,mu0.1,mu0.5", "--out", str(out), "--estimate"]
    assert main(args) == 0
    err = capsys.readouterr().err
    assert "floor study in" in err and " 0 runs to do, " in err and "already done" in err
    # (Its rows may be older engine code's: new rows beside them need --allow-mixed-physics, estimate or run.)
    assert main([*args, "--n", "10,20,26,30,32,34,37,40,41", "--allow-mixed-physics"]) == 0
    err = capsys.readouterr().err
    assert " 6 runs to do, " in err and "floor study: estimated ~" in err
    assert _files(out) == before


def test_estimate_checks_the_options_first(tmp_path, capsys):
    assert main([*TINY, "--n", "0", "--estimate", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--n" in err[0] and "estimated" not in err[0]
    # --summary-only writes the summary: it cannot go with an estimate, which writes nothing.
    assert main(["study", "floor", "--estimate", "--summary-only", "--out", str(tmp_path / "f")]) == 2
    assert "--summary-only: not allowed with argument --estimate" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_dense_estimate_in_a_new_folder_prints_it_and_creates_nothing(tmp_path, capsys):
    assert main(["study", "dense", "--engines", "dem", "--estimate", "--out", str(tmp_path / "d")]) == 0
    err = capsys.readouterr().err
    assert "dense study in" in err and "runs to do" in err and "dense study: estimated ~" in err
    assert list(tmp_path.iterdir()) == []


def test_every_study_sharing_the_run_options_documents_estimate(capsys):
    for study in ("reversal", "floor", "ablation", "phase", "stiffness", "dense"):
        assert main(["study", study, "--help"]) == 0
        assert "--estimate" in capsys.readouterr().out, study

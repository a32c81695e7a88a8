"""``swirl bench bullet``'s f sections on a tiny plan (the constants cut to a few dozen steps): every run is a row,
the summary compares each setting with the section's reference and the page names the command. The bench writes
its tables only at its end, so a crash in the summary would lose the whole measured run."""

from __future__ import annotations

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

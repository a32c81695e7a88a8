"""`swirl run` end to end at N = 2000 without all-pairs work: placement, the engine's set-up and guard, and the
run statistics. At N = 2000 all pairs are 1 999 000 a frame; an index array of them is 32 MB, a distance matrix
32 MB. The per-stage tests (tests/core/test_relax.py, test_observables.py, the engines' guard tests) count each
stage; this one runs the whole command. CGS units."""

from __future__ import annotations

import json
import math
import sys
import tracemalloc

import pytest

from reference_dem import cells
from studies import cli, engines
from tests.helpers import count_cell_pairs

N = 2000
#: A dish holding N paper disks at the packing fraction of N = 32 in the paper's dish [cm].
DISH = 0.6115 * math.sqrt(N / 0.591)
#: Peak of the run's tracked (Python and numpy) allocations [B] for a run of 3 frames: half of one all-pairs
#: float64 array at N = 2000 (32 MB); measured 6-9 MB (the frames' observables, the engine's set-up).
PEAK_MAX = 16e6
#: Candidate pairs the cell lists may return per call [-]: tens per disk within the cut-offs (all pairs: 1 999 000).
PAIRS_PER_CALL_MAX = 100 * N


def _engines() -> list[str]:
    # MuJoCo's own broad phase sizes an arena of ~4 ngeom^2 bytes (its design, not this package's code; measured
    # in bench_scaling_engines), so it is not an all-pairs-free engine to test here.
    return [e for e in engines.names() if e != "mujoco"]


@pytest.mark.parametrize("engine", _engines())
def test_swirl_run_at_2000_disks_builds_no_all_pairs_array(engine, monkeypatch, capsys):
    calls = count_cell_pairs(monkeypatch, *(m for m in list(sys.modules.values())
                                            if getattr(m, "cell_pairs", None) is cells.cell_pairs))

    def run(n: int, dish: float) -> int:
        # 0.04 periods: 3 frames at every engine's default dt (--sample-every = steps / 2).
        steps = round(0.04 * 0.4 / engines.get(engine).default_config().dt)
        return cli.main(["run", "--engine", engine, "--n", str(n), "--dish-radius", f"{dish:.6f}", "--periods",
                         "0.04", "--settle", "0", "--sample-every", str(steps // 2), "--json"])

    assert run(60, 6.5) == 0  # compiles (or loads) the engine's kernels outside the measurement
    capsys.readouterr()
    calls.clear()
    tracemalloc.start()
    try:
        code = run(N, DISH)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    out = capsys.readouterr().out
    assert code == 0, out
    row = json.loads(out)
    assert row["n"] == N and row["engine"] == engine
    assert calls and max(calls) < PAIRS_PER_CALL_MAX, calls
    assert peak < PEAK_MAX, f"peak {peak / 1e6:.1f} MB"

"""The floor study's estimates (issue 29 item 8, issue 31): "estimated ~12 s" for two MuJoCo runs on the floor at
N = 26 that took 14 min (825 s wall for 35 s of CPU: the CPU estimate, 24 s, was within 1.5x; the machine was at
load 10-14 on 2 cores and the runs at nice 10). Measured: every floor engine's CPU estimate within 1.5x of its
floor runs (studies/results/bench/cost/floor_study_cost.csv) once Bullet's floor is priced from its planar rows
(the generic guess, 0.8 of 3.1e-5 s a disk-step, was 2-2.6x its CPU time); the wall time on a busy machine is
5-25x the CPU time and not predicted by the load average, so the printed line says the machine is busy and by
how much such runs were slowed. No timing here."""

from __future__ import annotations

import pandas as pd
import pytest

from reference_dem import Scene
from studies import budget, engines
from studies.bench.common import RESULTS
from studies.bench.floor_study_cost import floor_config, runs
from studies.floor import SPHERE

MEASURED = pd.read_csv(RESULTS / "bench" / "cost" / "floor_study_cost.csv")
#: Runs of :func:`runs` the committed table does not have yet: MuJoCo's rolling cell (condim 6), in the floor
#: study's plan since its mu_roll maps to MuJoCo's rolling friction. Measured on branch h-mujroll (the benchmark's
#: ``measure``, load 2.7, not committed to studies/results/bench: another session's folder): 4.49 CPU-s against
#: 2.34 for the same run at condim 3, so its estimate (priced as condim 3, 2.51 s) is 1.79x low, outside the 1.5x
#: this table holds the others to. Empty once the row (and a condim-6 cost variant) lands.
NOT_MEASURED = {("mujoco", 26, 0.5, 0.01)}


def _estimate(r) -> float:  # noqa: ANN001
    entry, config = engines.get(r.engine), floor_config(r.engine, r.mu_floor, r.mu_roll)
    assert entry.cost_variant(config) == r.variant and config.dt == r.dt
    return entry.cost(Scene(n=int(r.n), **SPHERE), config, r.periods, r.settle)


def test_the_measured_table_covers_every_floor_engine_and_names_how_it_was_made():
    assert set(MEASURED.engine) == set(engines.with_floor())
    got = set(zip(MEASURED.engine, MEASURED.n, MEASURED.mu_floor, MEASURED.mu_roll, strict=True))
    assert set(runs()) - got == NOT_MEASURED and got <= set(runs()) and len(got) == len(MEASURED)
    assert MEASURED.git_rev.notna().all()
    assert set(MEASURED.command) == {"python -m studies.bench.floor_study_cost"}


@pytest.mark.parametrize("engine", sorted(set(MEASURED.engine)))
def test_each_floor_engines_cpu_estimate_is_within_1_5x_of_its_measured_floor_runs(engine):
    for r in MEASURED[MEASURED.engine == engine].itertuples():
        ratio = r.cpu_s / _estimate(r)
        assert 1 / 1.5 <= ratio <= 1.5, (engine, r.n, r.mu_floor, r.mu_roll, ratio)


def test_the_measured_runs_took_several_times_their_cpu_on_the_busy_machine():
    """Why the printed line warns on a busy machine: the table's runs (one process, nice 10, load 8.9-10.9 on
    2 cores) took 6-8x their CPU time in wall time (the committed floor rows' wall_s: 4-40x their estimates at
    loads 3-15), which no free-cores estimate can say."""
    slow = MEASURED.wall_s / MEASURED.cpu_s
    assert (MEASURED.load >= 2).all() and slow.min() > 5 and slow.max() < 25
    assert budget.BUSY_SLOWDOWN.startswith(f"{slow.min():.0f}-25x")


def test_the_printed_estimate_says_so_on_a_busy_machine(monkeypatch):
    import os

    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    monkeypatch.setattr(os, "nice", lambda inc: 10)
    monkeypatch.setattr(os, "getloadavg", lambda: (0.3, 0.2, 0.2))
    assert budget.describe(24.0, 12.0, 4.8e8, 2) == ("estimated ~12 s on 2 job(s) (~24 s of CPU, the engines' "
                                                     "measured cost models), memory about 458 MB")
    monkeypatch.setattr(os, "getloadavg", lambda: (9.9, 9.0, 8.0))
    line = budget.describe(24.0, 12.0, 4.8e8, 2)
    assert line.startswith("estimated ~12 s on 2 job(s) (~24 s of CPU") and "\n" not in line
    assert "on free cores: this machine is busy (load average 9.9 on 2 cores, this process at nice 10)" in line
    assert "several times that (6-25x measured" in line

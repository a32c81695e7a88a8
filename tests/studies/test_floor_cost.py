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
from studies.bench.floor_study_cost import (
    COMMAND,
    CONDIM_COMMAND,
    CONDIM_NS,
    MISSING_COMMAND,
    floor_config,
    runs,
)
from studies.floor import SPHERE

MEASURED = pd.read_csv(RESULTS / "bench" / "cost" / "floor_study_cost.csv")
#: MuJoCo's condim-6 / condim-3 CPU per step on the floor (``--condim-ratio``), the price of its rolling floor.
CONDIM = pd.read_csv(RESULTS / "bench" / "cost" / "mujoco_floor_condim.csv")
#: Runs of :func:`runs` the committed table does not have: none. MuJoCo's rolling cell (condim 6) was the last:
#: priced as condim 3 it was 1.79x low (4.49 CPU-s against 2.34 at condim 3, branch h-mujroll); its row came by
#: ``--only-missing`` once the ``mujoco-floor-rolling`` variant priced it from the measured condim ratio.
NOT_MEASURED: set = set()


def _estimate(r) -> float:  # noqa: ANN001
    entry, config = engines.get(r.engine), floor_config(r.engine, r.mu_floor, r.mu_roll)
    assert entry.cost_variant(config) == r.variant and config.dt == r.dt
    return entry.cost(Scene(n=int(r.n), **SPHERE), config, r.periods, r.settle)


def test_the_measured_table_covers_every_floor_engine_and_names_how_it_was_made():
    assert set(MEASURED.engine) == set(engines.with_floor())
    got = set(zip(MEASURED.engine, MEASURED.n, MEASURED.mu_floor, MEASURED.mu_roll, strict=True))
    assert set(runs()) - got == NOT_MEASURED and got <= set(runs()) and len(got) == len(MEASURED)
    assert MEASURED.git_rev.notna().all()
    # The full run made the table; --only-missing added the rows it lacked (each row names its own command).
    assert set(MEASURED.command) == {"python -m studies.bench.floor_study_cost",
                                     "python -m studies.bench.floor_study_cost --only-missing"}
    assert (COMMAND, MISSING_COMMAND) == tuple(sorted(set(MEASURED.command)))
    added = MEASURED[MEASURED.command == MISSING_COMMAND]
    assert set(zip(added.engine, added.n, added.mu_floor, added.mu_roll, strict=True)) == {("mujoco", 26, 0.5, 0.01)}


def test_the_commands_the_tables_name_still_run():
    import subprocess
    import sys

    for command in sorted(set(MEASURED.command) | set(CONDIM.command)):
        args = command.removeprefix("python -m ").split()
        done = subprocess.run([sys.executable, "-m", *args[:1], "--help"], capture_output=True, text=True,
                              timeout=120)
        assert done.returncode == 0 and all(a in done.stdout for a in args[1:]), (command, done.stderr[-500:])


def test_mujocos_rolling_floor_is_priced_at_its_measured_condim_ratio():
    """The condim-6 floor costs ``rolling_cost_factor`` times the condim-3 floor of the same run: the mean of the
    measured per-step ratios at N = 26 and 37 (``--condim-ratio``, medians of interleaved repeats)."""
    entry = engines.get("mujoco")
    assert list(CONDIM.n) == list(CONDIM_NS) and set(CONDIM.command) == {CONDIM_COMMAND}
    assert (CONDIM.repeats >= 3).all() and CONDIM.git_rev.notna().all()
    assert ((CONDIM.ratio - CONDIM.step_s_condim6 / CONDIM.step_s_condim3).abs() < 0.006).all()
    assert (CONDIM.ratio_min <= CONDIM.ratio).all() and (CONDIM.ratio <= CONDIM.ratio_max).all()
    assert entry.rolling_cost_factor == pytest.approx(CONDIM.ratio.mean(), abs=0.005)
    rolling, sliding = floor_config("mujoco", 0.5, 0.01), floor_config("mujoco", 0.5, 0.0)
    assert (rolling.floor_condim(), sliding.floor_condim()) == (6, 3)
    assert entry.cost_variant(rolling) == "mujoco-floor-rolling"
    assert entry.cost_variant(sliding) == "mujoco-floor-friction"
    from studies.engines.cost import point_share

    for n in (10, 26, 37):
        scene = Scene(n=n, **SPHERE)
        want = entry.rolling_cost_factor * entry.cost(scene, sliding, 20, 10)
        assert entry.cost(scene, rolling, 20, 10) == pytest.approx(want, rel=1e-12)
        # What the sweep weighs its tasks by: the same price, not the generic guess of a variant without rows.
        assert point_share(entry, scene, rolling, 20, 10) == pytest.approx(want, rel=1e-12)
    scenes = [Scene(n=n, **SPHERE) for n in (10, 26)]
    assert entry.batch_cost(scenes, rolling, 20, 10) == pytest.approx(
        sum(entry.cost(sc, rolling, 20, 10) for sc in scenes), rel=1e-12)


@pytest.mark.parametrize("engine", sorted(set(MEASURED.engine)))
def test_each_floor_engines_cpu_estimate_is_within_1_5x_of_its_measured_floor_runs(engine):
    for r in MEASURED[MEASURED.engine == engine].itertuples():
        ratio = r.cpu_s / _estimate(r)
        assert 1 / 1.5 <= ratio <= 1.5, (engine, r.n, r.mu_floor, r.mu_roll, ratio)


def test_the_measured_runs_took_several_times_their_cpu_on_the_busy_machine():
    """Why the printed line warns on a busy machine: the table's full run (one process, nice 10, load 8.9-10.9
    on 2 cores) took 6-8x its CPU time in wall time (the committed floor rows' wall_s: 4-40x their estimates at
    loads 3-15), which no free-cores estimate can say. The row added by --only-missing ran at load 2.5 and took
    about its CPU time: not the busy machine this figure is about."""
    full = MEASURED[MEASURED.command == COMMAND]
    slow = full.wall_s / full.cpu_s
    assert len(full) == len(MEASURED) - 1 and (full.load >= 2).all() and slow.min() > 5 and slow.max() < 25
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

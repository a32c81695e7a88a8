"""The pymunk engine's safety check (swirl_pymunk/guard.py): Chipmunk's contacts as a pre-test that never lets a
deep overlap through, so the check raises exactly where the exact pair search alone would. CGS units."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from reference_dem import Scene, SimulationError, initial_state
from reference_dem.cells import close_pairs
from swirl_pymunk import PymunkConfig, build_space, guard, simulate
from swirl_pymunk.engine import COLUMNS, Drive, stop_steps


def _head_on(n: int) -> tuple[Scene, dict]:
    """n disks on a 3 cm grid in a wide dish, disks 0 and 1 neighbours closing at 2000 cm/s: 1 cm a step
    against a 1.78 cm gap, so the step they meet leaves them 0.22 cm deep (the guard's limit is 0.12 cm)."""
    side = math.ceil(math.sqrt(n))
    scene = Scene(n=n, dish_radius=3.0 * side)
    ij = np.array([(i % side, i // side) for i in range(n)], float)
    pos = 3.0 * (ij - (side - 1) / 2) + scene.dish_position(0.0)
    vel = np.repeat(scene.dish_velocity(0.0)[None], n, 0)
    vel[0, 0] += 1000.0
    vel[1, 0] -= 1000.0
    return scene, {"pos": pos, "vel": vel}


@pytest.mark.parametrize("n", [2, guard.BRUTE_MAX_N + 16])  # all pairs, cell list
def test_a_deep_overlap_made_mid_run_is_caught_the_step_it_appears(n, monkeypatch):
    scene, init = _head_on(n)

    def run():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # force=True: past the initial-travel refusal
            with pytest.raises(SimulationError, match="disk-disk overlap") as err:
                simulate(scene, PymunkConfig(force=True), periods=20 * 5e-4 / scene.period, initial=init,
                         sample_every=1)
        return err.value

    got = run()
    assert got.time == pytest.approx(2 * 5e-4) and got.disk == 0
    # The exact numpy search at every check (contacts ignored, no compiled pass) stops at the same step with
    # the same message.
    monkeypatch.setattr(guard, "deepest_contact", lambda system: -math.inf)
    monkeypatch.setattr(guard, "_clear", None)
    want = run()
    assert (got.time, got.disk, str(got)) == (want.time, want.disk, str(want))


@pytest.mark.parametrize("frame", ["lab", "dish"])
@pytest.mark.parametrize("n", [42, 300])
def test_no_overlapping_pair_without_a_contact_at_least_as_deep(n, frame):
    # The pre-test's premise, on swirled states: after a step, the deepest arbiter is at most as deep as the
    # exact deepest disk-disk overlap (to 1e-12 cm), at 40 states 25 steps apart from the placement.
    scene = Scene(n=n) if n <= 42 else Scene(n=n, dish_radius=Scene().disk_radius * math.sqrt(n / 0.591))
    pos, vel = initial_state(scene, 3)
    system = build_space(scene, PymunkConfig(frame=frame), pos, vel)
    drive, r, c = Drive(system), scene.disk_radius, COLUMNS["pos"]
    overlapping = 0
    for k in range(25, 1001, 25):
        drive.run(k - 25, k)
        p = system.read()[1:, c:c + 2]
        a, b = close_pairs(p, 2 * r)
        if not a.size:
            continue
        exact = float(np.sqrt(((p[a] - p[b]) ** 2).sum(1)).min()) - 2 * r
        overlapping += 1
        assert guard.deepest_contact(system) <= exact + 1e-12, (k, exact)
    assert overlapping >= 30  # the test saw overlapping pairs


def test_stops_are_the_frames_with_checks_filling_long_gaps():
    assert stop_steps(np.arange(0, 100, 16), 50).tolist() == list(range(0, 100, 16))
    assert stop_steps(np.array([120, 200]), 50).tolist() == [0, 50, 100, 120, 170, 200]
    s = stop_steps(np.array([400, 1000, 1003]), 50)
    assert np.diff(s).max() <= 50 and {400, 1000, 1003} <= set(s.tolist()) and s[0] == 0


def test_close_empties_the_contact_cache_before_the_space_is_freed():
    # PymunkSystem.close: pymunk frees a space shape by shape, each removal filtering every cached arbiter;
    # after close there are none left to filter (measured at N = 10^4: ~1 s -> ~0.3 s on a busy machine).
    scene = Scene(n=37)
    pos, vel = initial_state(scene, 0)
    system = build_space(scene, PymunkConfig(), pos, vel)
    Drive(system).run(0, 50)
    assert guard.deepest_contact(system) < 0  # a packed dish: overlapping contacts
    system.close()
    assert guard.deepest_contact(system) == math.inf


@pytest.mark.parametrize("n", [30, guard.BRUTE_MAX_N + 30])
def test_compiled_pass_and_numpy_test_decide_alike_at_the_limits(n, monkeypatch):
    # A disk pair and a disk-wall distance put 1e-6 cm either side of the guard's limits: the compiled pass
    # (numba) and the numpy test raise alike (or both clear), with the same message.
    if guard._clear is None:
        pytest.skip("numba not installed: only the numpy test runs")
    scene, init = _head_on(n)  # a 3 cm grid: the moved disks touch nothing else
    system = build_space(scene, PymunkConfig(), init["pos"], init["vel"])
    r, limit = scene.disk_radius, PymunkConfig().max_overlap_fraction * scene.disk_radius
    c = COLUMNS["pos"]
    base = system.read()
    cases = []
    for delta in (1e-6, -1e-6):
        rows = base.copy()  # disk 1 at 2r - limit + delta from disk 0, along x
        rows[2, c:c + 2] = rows[1, c:c + 2] + [2 * r - limit + delta, 0.0]
        cases.append(rows)
        rows = base.copy()  # disk 0 at R - r + limit + delta from the dish centre
        rows[1, c:c + 2] = rows[0, c:c + 2] + [scene.dish_radius - r + limit + delta, 0.0]
        cases.append(rows)

    def outcome(rows):
        try:
            guard.check_state(system, rows, 0.0)
        except SimulationError as exc:
            return str(exc)
        return None

    compiled = [outcome(rows) for rows in cases]
    monkeypatch.setattr(guard, "_clear", None)
    assert compiled == [outcome(rows) for rows in cases]
    assert compiled[0] is None and "disk-wall overlap" in compiled[1]
    assert "disk-disk overlap" in compiled[2] and compiled[3] is None

"""The pymunk engine's dish frame (``PymunkConfig.frame = "dish"``): the transform, its exactness where the
two frames run the same discrete dynamics, and agreement of the swirl's observables with the lab frame."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from reference_dem import Scene, initial_state
from swirl_pymunk import PymunkConfig, build_space, simulate
from swirl_pymunk import space as pm_space
from swirl_pymunk.engine import gravity_schedule
from swirl_pymunk.space import to_dish_frame, to_lab_frame
from tests.helpers import assert_frame_is_a_checked_setting, assert_frames_agree


def test_frame_is_a_checked_setting_and_lab_is_the_default():
    assert_frame_is_a_checked_setting(PymunkConfig)


def test_round_trip_and_gravity_is_minus_the_dish_acceleration():
    scene, dt = Scene(n=5), 5e-4
    pos, vel = initial_state(scene, 0)
    p, v = to_lab_frame(scene, dt, 0.37, *to_dish_frame(scene, dt, 0.37, pos, vel))
    assert np.abs(p - pos).max() < 1e-14 and np.abs(v - vel).max() < 1e-13
    # -a_d = omega^2 x_d at the step's middle time t_{k+1}, to O(dt^2) (the discrete second difference)
    g = np.array(gravity_schedule(scene, dt, 10, 20))
    want = scene.omega**2 * scene.dish_position(np.arange(11, 21) * dt)
    assert np.abs(g - want).max() < (scene.omega * dt) ** 2 * np.abs(want).max()


def test_static_wall_is_row_zero_and_disks_start_in_the_dish_frame():
    scene = Scene(n=4)
    pos, vel = initial_state(scene, 1)
    lab = build_space(scene, PymunkConfig(), pos, vel, t0=0.1)
    dish = build_space(scene, PymunkConfig(frame="dish"), pos, vel, t0=0.1)
    a, b = lab.read(), dish.read()
    assert np.array_equal(b[0], np.zeros(6)) and a.shape == b.shape
    c = pm_space.COLUMNS["pos"]
    # positions relative to the dish are the same in both frames (one rounding)
    assert np.abs((a[1:, c:c + 2] - a[0, c:c + 2]) - b[1:, c:c + 2]).max() < 1e-14


def _no_bounce(monkeypatch):
    """Restitution 0: the one place where the two frames' discrete dynamics differ (the bounce target)."""
    orig = pm_space.materials
    monkeypatch.setattr(pm_space, "materials",
                        lambda sc: dataclasses.replace(orig(sc), disk_elasticity=0.0, wall_elasticity=0.0))


def test_without_bounce_one_disk_runs_the_same_dynamics_in_both_frames(monkeypatch):
    # N = 1 on the wall for 2 periods (1600 steps, always in contact): positions and velocities of the two
    # frames agree to rounding (measured 5e-14 cm, 4e-12 cm/s); with the Scene's restitution they differ by
    # the bounce target (0.1-3 cm/s), which is why restitution is switched off here.
    _no_bounce(monkeypatch)
    scene = Scene(n=1)
    a = simulate(scene, PymunkConfig(), periods=2, seed=0, sample_every=40)
    b = simulate(scene, PymunkConfig(frame="dish"), periods=2, seed=0, sample_every=40)
    assert b.info["frame"] == "dish" and a.info["frame"] == "lab"
    assert np.abs(a.pos - b.pos).max() < 1e-11
    assert np.abs(a.vel - b.vel).max() < 1e-9
    assert np.array_equal(b.dish_pos, scene.dish_position(b.t))


def test_without_bounce_a_converged_solve_is_frame_independent_at_n37(monkeypatch):
    # N = 37, 10 steps: with 1000 solver iterations the frames agree to rounding (measured 1e-14 cm/s); at
    # Chipmunk's 10 the unconverged Gauss-Seidel sweep visits the contacts in another order (the static wall
    # sits in its own index) and the velocities differ by ~0.01 cm/s after 10 steps.
    _no_bounce(monkeypatch)
    scene = Scene(n=37)
    runs = [simulate(scene, PymunkConfig(iterations=1000, frame=f), periods=10 * 5e-4 / scene.period, seed=0,
                     sample_every=10) for f in ("lab", "dish")]
    assert np.abs(runs[0].vel - runs[1].vel).max() < 1e-9


# Measured first (4 + 8 periods, seeds 0-5, seed mean +- standard error, lab vs dish, rad/s):
#   N = 10: f 6.82 +- 0.32 vs 6.84 +- 0.21, Omega_L 5.74 +- 0.21 vs 5.76 +- 0.13, wall 7.83 +- 0.14 vs 7.82 +- 0.08
#   N = 26: f 3.06 +- 0.09 vs 3.27 +- 0.16, Omega_L 2.70 +- 0.08 vs 2.83 +- 0.12, wall 4.60 +- 0.06 vs 4.73 +- 0.08
#   N = 37: f -0.82 +- 0.02 vs -0.83 +- 0.02, Omega_L -1.10 +- 0.08 vs -1.05 +- 0.07, wall -0.339 +- 0.002 vs
#           -0.322 +- 0.013
# (|z| <= 1.3 everywhere). The test: the same regime (sign) in every seed mean, and the seed means within 4
# combined standard errors -- the soft-disk laws' real 20 % gap at N = 10 (tests/studies/test_agreement.py)
# is 4-7 of these sigma.


# Slow: an agreement run, 8 simulations of 12 periods each (4 seeds x 2 frames; 77 000 steps at N = 26); the
# fast tier keeps the deterministic frame tests above.
@pytest.mark.slow
@pytest.mark.parametrize("n", [10, 26, 37])
def test_dish_frame_gives_the_lab_frame_swirl(n):
    assert_frames_agree(simulate, PymunkConfig, n)


def test_cli_runs_the_dish_frame_and_says_so(capsys):
    import json

    from studies import cli

    assert cli.main(["run", "--engine", "pymunk", "--n", "3", "--periods", "0.2", "--settle", "0", "--set",
                     "frame=dish", "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["settings"] == {"frame": "dish"} and got["engine"] == "pymunk"
    assert cli.main(["run", "--engine", "pymunk", "--n", "3", "--periods", "0.2", "--settle", "0", "--set",
                     "frame=dish"]) == 0
    assert "settings as run (not the defaults): frame=dish" in capsys.readouterr().out
    assert cli.main(["run", "--engine", "pymunk", "--n", "3", "--periods", "0.2", "--settle", "0", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["settings"] == {}

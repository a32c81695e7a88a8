"""The Bullet engine under the drive: one disk rolling on the wall locked to the swirl (the rotation regime's steady
state, issue 30 item 5), as pymunk's, Box2D's and MuJoCo's. CGS units."""

from __future__ import annotations

import numpy as np
import pytest

from reference_dem import Scene
from reference_dem import observables as obs
from tests.helpers import locked_radius, locked_single_disk

pytest.importorskip("pybullet")

from swirl_bullet import BulletConfig, simulate  # noqa: E402


@pytest.mark.parametrize("sense", [1, -1])
def test_single_disk_rolling_locked_to_the_drive_keeps_the_drive_rate_and_rolls(sense):
    """The disk orbits the dish at the drive's omega (block-averaged over periods) and spins at -omega rho / r,
    trailing the inertial force by the faceted ring's rolling resistance only (~4/M rad at M = 96; pymunk's
    0.040, MuJoCo's bound 0.08). Measured: omega +0.12 %, spin +0.04 %, lag 0.058 (sense +1) and 0.060 (-1)."""
    scene = Scene(n=1, sense=sense)
    init, rho = locked_single_disk(scene), locked_radius(scene)
    tr = simulate(scene, BulletConfig(), periods=6, settle=1, initial=init)
    w = obs.block_average(obs.omega_dish_series(tr, wall_only=False), tr.t, min_block_s=scene.period)
    assert w.value == pytest.approx(sense * scene.omega, rel=3e-3)
    rolling = -sense * scene.omega * rho / scene.disk_radius
    np.testing.assert_allclose(np.median(tr.spin[:, 0]), rolling, rtol=0.01)
    rel, _ = tr.dish_frame()
    assert (np.hypot(rel[:, 0, 0], rel[:, 0, 1]) > rho - 0.02).all()  # stays on the wall
    lag = obs.phase_lag(tr).value
    assert 0 < lag < 0.08, lag


def test_a_disk_on_the_wall_without_spin_is_brought_to_rolling_by_wall_friction():
    """The same disk started without spin: Coulomb friction on the ring (mu_wall m a, a ~ A omega^2) spins it up to
    the rolling rate within the settling period (~0.2 s by the closed form's 2 mu a / r; measured: within 0.12 %
    after it). The locked start above keeps its spin even at mu_wall = 0; this one stays at 0 there."""
    scene = Scene(n=1)
    init, rho = locked_single_disk(scene), locked_radius(scene)
    init["spin"] = np.zeros(1)
    tr = simulate(scene, BulletConfig(), periods=1, settle=1, initial=init)
    np.testing.assert_allclose(np.median(tr.spin[:, 0]), -scene.omega * rho / scene.disk_radius, rtol=0.01)

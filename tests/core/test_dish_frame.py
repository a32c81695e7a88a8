"""The core's dish frame (reference_dem.dish_frame): the transform's round trip and the fictitious gravity, for
both chord lags the impulse engines use (pymunk 0, Box2D 1)."""

from __future__ import annotations

import numpy as np
import pytest

from reference_dem import Scene, initial_state
from reference_dem.dish_frame import chord_velocity, fictitious_gravity, to_dish_frame, to_lab_frame


@pytest.mark.parametrize("lag", [0, 1])
def test_round_trip_and_the_subtracted_velocity_is_the_lagged_chord(lag):
    scene, dt, t = Scene(n=5), 5e-4, 0.37
    pos, vel = initial_state(scene, 0)
    p, v = to_dish_frame(scene, dt, t, pos, vel, lag)
    assert np.array_equal(p, pos - scene.dish_position(t))
    chord = (scene.dish_position(t + (1 - lag) * dt) - scene.dish_position(t - lag * dt)) / dt
    assert np.abs((vel - v) - chord).max() < 1e-10
    p2, v2 = to_lab_frame(scene, dt, t, p, v, lag)
    assert np.abs(p2 - pos).max() < 1e-14 and np.abs(v2 - vel).max() < 1e-13


@pytest.mark.parametrize("lag", [0, 1])
def test_gravity_is_minus_the_dish_acceleration_and_telescopes_to_the_chords(lag):
    scene, dt = Scene(n=5), 5e-4
    g = fictitious_gravity(scene, dt, 10, 30, lag)
    # -a_d = omega^2 x_d at the difference's centre t_{k+1-lag}, to O((omega dt)^2)
    want = scene.omega**2 * scene.dish_position(np.arange(11 - lag, 31 - lag) * dt)
    assert g.shape == (20, 2)
    assert np.abs(g - want).max() < (scene.omega * dt) ** 2 * np.abs(want).max()
    # the steps' velocity kicks add up to minus the change of the subtracted chord (what keeps the frames in step)
    u = chord_velocity(scene, dt, (np.array([10, 30]) - lag) * dt)
    assert np.abs(dt * g.sum(axis=0) + (u[1] - u[0])).max() < 1e-9
    # elementwise in k: a run computed in chunks gets the same values
    assert np.array_equal(np.concatenate([fictitious_gravity(scene, dt, 10, 17, lag),
                                          fictitious_gravity(scene, dt, 17, 30, lag)]), g)

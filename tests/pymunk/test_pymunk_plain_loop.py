"""The plain pymunk loop, the yardstick of ``swirl bench impulse-plain``, ``scaling`` and ``pymunk-cost``
(swirl_pymunk/engine.py: plain_loop_times), integrates the engine's trajectory bit for bit: its dish is pinned
on x_d(t) as the engine's drive pins it, so an engine / plain ratio is the engine's own work (its checks, reads
and recording), not the cost of another trajectory. A loop that set the dish's velocity alone ran the dish one
step's travel ahead and, from the benchmark's start at N = 300, made 7 % fewer contacts."""

from __future__ import annotations

import numpy as np
import pytest

from reference_dem import Scene, initial_state
from swirl_pymunk import PymunkConfig, simulate
from swirl_pymunk import space as sp
from swirl_pymunk.engine import plain_loop_times


@pytest.mark.parametrize("frame", ["lab", "dish"])
def test_the_plain_loop_integrates_the_engines_trajectory(monkeypatch, frame):
    scene, cfg, steps = Scene(n=37), PymunkConfig(frame=frame), 200
    pos, vel = initial_state(scene, 0)
    ends = []  # each space's rows as it is dropped, after its last step (the loop's, then the engine's)
    close = sp.PymunkSystem.close

    def keep_and_close(self):  # noqa: ANN001, ANN202
        ends.append(self.read())
        close(self)

    monkeypatch.setattr(sp.PymunkSystem, "close", keep_and_close)
    plain_loop_times(scene, cfg, pos, vel, steps)
    tr = simulate(scene, cfg, periods=steps * cfg.dt / scene.period, sample_every=steps,
                  initial={"pos": pos, "vel": vel})
    assert tr.info["steps"] == steps and len(ends) == 2
    assert np.array_equal(ends[0], ends[1]), (
        f"the plain loop ends {np.abs(ends[0] - ends[1]).max():.3g} away from the engine after {steps} steps")
    if frame == "lab":  # the kinematic dish on x_d(t) (up to the rounding of its integration)
        c = sp.COLUMNS["pos"]
        assert np.allclose(ends[0][0, c : c + 2], scene.dish_position(steps * cfg.dt), rtol=0, atol=1e-12)


@pytest.mark.parametrize("frame", ["lab", "dish"])
def test_the_plain_loop_steps_through_the_engines_drive_calls(monkeypatch, frame):
    """The yardstick makes the calls the engine's drive makes (swirl_pymunk.engine.drive_calls: Chipmunk's C
    functions where the engine uses them), so the ratio is over a floor of the engine, not over pymunk's
    public Python calls, which the engine skips."""
    from swirl_pymunk import engine

    scene, cfg, steps = Scene(n=5), PymunkConfig(frame=frame), 20
    pos, vel = initial_state(scene, 0)
    made, calls = [], engine.drive_calls

    def counted(f):  # noqa: ANN001, ANN202
        def call(*args):  # noqa: ANN002, ANN202
            made.append(f)
            return f(*args)
        return call

    def spy(space, dish):  # noqa: ANN001, ANN202
        out = calls(space, dish)
        spy.direct = out[3] is engine.pb.lib.cpSpaceStep
        return (*map(counted, out[:4]), *out[4:])

    monkeypatch.setattr(engine, "drive_calls", spy)
    plain_loop_times(scene, cfg, pos, vel, steps)
    assert spy.direct, "the engine's drive would call cpSpaceStep directly on this space"
    assert len(made) == (2 if frame == "dish" else 3) * steps

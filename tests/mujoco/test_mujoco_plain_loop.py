"""MuJoCo's bare ``mj_step`` loop (``studies.bench.mujoco_bench.plain_run``, the floor of ``swirl bench
impulse-plain`` and ``swirl bench scaling --only engines``) runs the engine's physics: from the same start it
ends where the engine ends, to the dish's recoil the engine's re-pinning removes at its stops, so the bench's
engine / bare-loop ratio prices the engine's driver, not another model."""

from __future__ import annotations

import numpy as np
import pytest

from reference_dem import Scene, initial_state

pytest.importorskip("mujoco")

from studies.bench.mujoco_bench import plain_loop_times, plain_run  # noqa: E402
from studies.bench.plain_loops import plain_loop_times as found  # noqa: E402
from swirl_mujoco import MujocoConfig, simulate  # noqa: E402


def test_the_bare_loop_ends_where_the_engine_ends():
    scene, config, steps = Scene(n=37), MujocoConfig(), 200
    pos, vel = initial_state(scene, 0)
    st = {"pos": pos, "vel": vel}
    tr = simulate(scene, config, periods=steps * config.dt / scene.period, initial=st, sample_every=steps)
    assert tr.info["steps"] == steps
    _, cpu, system = plain_run(scene, config, st, steps)
    p, v, _, spin = system.planar()
    assert cpu > 0
    assert np.abs(tr.pos[-1] - pos).max() > 0.5  # the disks moved (by 0.8 cm): agreement says something
    # The engine re-pins the dish every check_every steps; the bare loop lets it orbit on its own dynamics:
    # measured 5e-7 cm apart after 200 steps (a disk moving 0.8 cm in them).
    assert np.abs(tr.pos[-1] - p).max() < 1e-5
    assert np.abs(tr.vel[-1] - v).max() < 1e-2
    assert np.abs(tr.spin[-1] - spin).max() < 1e-2
    # its dish stays on the drive circle (the slide joints' orbit is the drive: swirl_mujoco.model)
    assert np.hypot(*(system.dish() - scene.dish_position(steps * config.dt))) < 1e-6


def test_the_benchmarks_find_it_through_the_registry():
    assert found("mujoco") is plain_loop_times

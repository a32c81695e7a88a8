"""``swirl bench bullet --only cost``'s plain loop is the engine's physics: the engine under the core's driver (its
guard and reads at the stops, the drive in chunks) ends where a bare pybullet loop on the same world ends, bit
for bit, so the bench's engine / plain ratio prices the driver and nothing else."""

from __future__ import annotations

import numpy as np
import pytest

from reference_dem import Scene, initial_state

pytest.importorskip("pybullet")

from studies.bench.bullet_cost import plain_loop  # noqa: E402
from swirl_bullet import BulletConfig, simulate  # noqa: E402


def test_the_engine_ends_where_a_bare_pybullet_loop_on_the_same_world_ends_bit_for_bit():
    scene, config, steps = Scene(n=37), BulletConfig(check_every=7), 200  # checks off the frames' grid (20)
    pos, vel = initial_state(scene, 0)
    st = {"pos": pos, "vel": vel, "angle": np.zeros(scene.n), "spin": np.zeros(scene.n)}
    tr = simulate(scene, config, periods=steps * config.dt / scene.period, initial=st, fields=("vel", "angle", "spin"))
    assert tr.info["steps"] == steps
    _, stepper = plain_loop(scene, config, st, steps)
    try:
        p, v, angle, spin, _ = stepper.read(steps)
    finally:
        stepper.close()
    moved = np.abs(tr.pos[-1] - pos).max()
    assert moved > 1e-3  # the disks moved (the drive ran), so equality says something
    for got, want in ((tr.pos[-1], p), (tr.vel[-1], v), (tr.angle[-1], angle), (tr.spin[-1], spin)):
        np.testing.assert_array_equal(got, want)

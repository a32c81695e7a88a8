"""One MuJoCo compile per point of ``swirl bench scaling --only engines`` (``studies.bench.mujoco_bench.one_build``):
the compile is 31 s CPU at N = 10^4, and the point built the model 7 times (settling, 3 engine runs, 3 bare
loops). Inside the block a model of the same MJCF text is compiled once and copied; a copy must step exactly as
a fresh compile does, or the point would time another model."""

from __future__ import annotations

import numpy as np
import pytest

from reference_dem import Scene, initial_state

pytest.importorskip("mujoco")

from studies.bench import scaling_engines as se  # noqa: E402
from studies.bench.mujoco_bench import one_build  # noqa: E402
from studies.bench.plain_loops import one_build as found  # noqa: E402
from swirl_mujoco import MujocoConfig, engine  # noqa: E402


def _stepped(scene: Scene, config: MujocoConfig, steps: int) -> np.ndarray:
    """qpos after ``steps`` steps of a MujocoSystem built now, from the placement (seed 0)."""
    pos, vel = initial_state(scene, 0)
    system = engine.MujocoSystem(scene, config)
    system.set(pos, vel)
    system.step(steps)
    return system.data.qpos.copy()


def test_a_copied_build_steps_bit_for_bit_as_a_fresh_compile():
    scene, config = Scene(n=20), MujocoConfig()
    fresh = _stepped(scene, config, 300)
    real = engine.build
    with found("mujoco") as counts:
        assert engine.build is not real
        first, second = _stepped(scene, config, 300), _stepped(scene, config, 300)
        other = _stepped(Scene(n=21), config, 10)  # another model: compiled, not a copy of the first
    assert engine.build is real  # put back on leaving
    assert counts == {"built": 2, "reused": 1}
    assert np.array_equal(first, fresh) and np.array_equal(second, fresh)
    assert other.shape != fresh.shape


def test_a_scaling_point_compiles_the_model_once(monkeypatch):
    """Settling, the timed runs and the bare loops of one point: one compile (it was one per build, 5 here), and
    the set-up columns say they come from that one build."""
    compiles = []
    real = engine.build
    monkeypatch.setattr(engine, "build", lambda *a: compiles.append(1) or real(*a))
    engine_entry = se.engines.get("mujoco")
    monkeypatch.setattr(type(engine_entry), "default_config", lambda self: MujocoConfig())
    row = se.measure("mujoco", 42, repeats=2, budget=0.0)
    assert len(compiles) == 1
    assert row["setup_builds"] == 1 and row["setup_cpu_s"] > 0 and row["plain_cpu_ns_per_disk_step"] > 0


def test_an_engine_without_the_hook_builds_every_time():
    with found("dem") as counts:
        assert counts is None
    with one_build() as counts:
        assert counts == {"built": 0, "reused": 0}

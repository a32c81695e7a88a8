"""``swirl bench scaling --only engines``: every row names what ran (issue 32, target 7): the backend that
computed the steps and the frame the engine integrated in, as the run itself reports them, not as the
benchmark assumes (the soft disks' ``backend="auto"`` can run numpy; pymunk and Box2D can run in the dish frame).
"""

from __future__ import annotations

import dataclasses

import pytest

from studies import engines
from studies.bench import scaling_engines as se


def _row(monkeypatch, name: str, **config) -> dict:  # noqa: ANN001
    """One benchmark row of engine ``name`` at N = 42 with ``config`` over its default: one repeat, the
    fewest steps (a budget of 0: MIN_STEPS), so a few seconds."""
    engine = engines.get(name)
    cfg = dataclasses.replace(engine.default_config(), **config)
    monkeypatch.setattr(type(engine), "default_config", lambda self: cfg)
    return se.measure(name, 42, repeats=1, budget=0.0)


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_a_soft_disk_row_names_the_backend_that_ran(monkeypatch, backend):
    if backend == "numba":
        pytest.importorskip("numba")
    row = _row(monkeypatch, "dem", backend=backend)
    assert (row["backend"], row["frame"]) == (backend, "lab")
    assert row["steps"] == se.MIN_STEPS


@pytest.mark.parametrize("frame", ["lab", "dish"])
def test_an_impulse_row_names_its_frame_and_library(monkeypatch, frame):
    pymunk = pytest.importorskip("pymunk")
    row = _row(monkeypatch, "pymunk", frame=frame)
    assert (row["backend"], row["frame"]) == (f"pymunk {pymunk.version}", frame)


def test_backend_words_come_from_the_run_info():
    assert se._backend({"backend": "numpy", "mujoco_version": "3"}) == "numpy"
    assert se._backend({"wall_s": 1.0, "box2d_version": "2.3.10"}) == "box2d 2.3.10"
    assert se._backend({"pybullet_api": 202010061}) == "pybullet 202010061"
    assert se._backend({"wall_s": 1.0}) == "unreported"

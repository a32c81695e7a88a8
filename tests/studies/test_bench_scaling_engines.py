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


def test_a_row_times_process_cpu_and_pairs_the_bare_library_loop(monkeypatch):
    """Process CPU time beside the wall time (a loaded machine inflates wall several-fold), and an engine with a
    bare library loop (MuJoCo's: studies.bench.plain_loops) paired with it in CPU time too."""
    pytest.importorskip("mujoco")
    row = _row(monkeypatch, "mujoco")
    disk_steps = row["steps"] * 42
    assert 0 < row["cpu_ns_min"] <= row["cpu_ns_per_disk_step"] <= row["cpu_ns_max"]
    assert row["cpu_s_per_sim_s"] == pytest.approx(row["cpu_ns_per_disk_step"] * 1e-9 * disk_steps
                                                   / (row["steps"] * row["dt"]))
    assert row["plain_cpu_ns_per_disk_step"] > 0 and row["vs_plain_cpu"] > 0
    assert row["setup_cpu_s"] > 0 and 0 < row["setup_share_cpu"] < 1
    assert "soft constraints" in row["contact_model"]


def test_the_page_names_what_each_engine_ran():
    import pandas as pd

    from studies.bench.scaling import ran_lines

    df = pd.DataFrame({"engine": ["dem", "dem", "mujoco"], "backend": ["numba", "numpy", "mujoco 3"],
                       "frame": ["lab", "lab", "lab"], "dt": [5e-5, 5e-5, 2e-4],
                       "contact_model": ["viscous", "viscous", "soft constraints"]})
    assert ran_lines(df) == [
        "- dem ran: viscous; backend numba, the compiled kernel, numpy, the reference path; lab frame; dt = 5e-05 s.",
        "- mujoco ran: soft constraints; backend mujoco 3; lab frame; dt = 0.0002 s."]

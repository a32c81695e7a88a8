"""``swirl stress`` pieces on tiny inputs: classification of known-good and known-bad runs, the limit
extraction, the pymunk guard bisection. Each test runs in about a second."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from reference_dem import Scene, StabilityError
from reference_dem.dem.config import DemConfig
from studies import stress


def _dt_task(engine: str, integrator: str, dt: float, stiffness=(1,)) -> dict:
    # Every registered engine's own keys from the tiny preset (a new engine needs no edit here).
    settings = {**stress.tasks.PRESETS["tiny"], "stiffness": list(stiffness), "pymunk_dt": [5e-4]}
    spin = stress.spin_references(settings)[engine]
    return {"section": "dt", "engine": engine, "integrator": integrator, "dt": dt, "stiffness": list(stiffness),
            "n_stab": 6, "stab_s": 0.02, "spin_ref": spin, "git_rev": "test"}  # fmt: skip


def test_dt_task_default_dt_is_accurate_and_far_past_the_limit_is_not():
    limit = DemConfig().stability(Scene(n=6))["dt_limit"]
    (good,) = stress.run_task(_dt_task("dem", "verlet", 5e-5), lambda x: None)
    assert good["cls"] == "accurate" and good["guard"] == "allowed"
    assert good["dt_over_limit"] == pytest.approx(5e-5 / limit)
    (bad,) = stress.run_task(_dt_task("dem", "verlet", 8e-4, stiffness=(100,)), lambda x: None)
    assert bad["guard"] == "refused" and bad["cls"] in ("unstable", "inaccurate")
    assert bad["e_disk_err"] > stress.ACCURACY_THRESHOLD


def test_pymunk_tunnelling_shot_is_unstable_not_returned():
    (row,) = stress.run_task({"section": "hard", "engine": "pymunk", "case": "wall_shot_10000", "git_rev": "t"},
                             lambda x: None)  # fmt: skip
    assert row["cls"] == "unstable" and "dish" in row["reason"]


def test_pymunk_guard_limit_matches_validate():
    from swirl_pymunk.config import PymunkConfig

    sc = Scene()
    from studies import engines

    lim = engines.get("pymunk").guard_limit(sc, PymunkConfig())
    assert 0 < lim < math.inf
    PymunkConfig(dt=0.999 * lim).validate(sc)
    with pytest.raises(StabilityError):
        PymunkConfig(dt=1.001 * lim).validate(sc)


def test_measured_limits_from_a_ladder():
    df = pd.DataFrame({
        "engine": ["dem"] * 5, "integrator": ["verlet"] * 5, "stiffness_factor": [1] * 5,
        "dt": [1e-5, 2e-5, 4e-5, 8e-5, 1.6e-4],
        "cls": ["accurate", "accurate", "inaccurate", "unstable", "inaccurate"],
        "guard": ["allowed", "allowed", "allowed", "refused", "refused"],
    })  # fmt: skip
    (row,) = stress.measured_limits(df)
    assert row["measured_accurate_max"] == 2e-5
    assert row["measured_stable_max"] == 4e-5 and row["measured_unstable_min"] == 8e-5
    assert row["guard_allows_max"] == 4e-5
    assert row["theory_guard"] == pytest.approx(DemConfig().stability(Scene(n=2))["dt_limit"])


def test_theory_limits_are_the_stability_module_s():
    from studies import engines

    t = engines.get("dem").stress_profile().theory("verlet", 1)
    w0 = math.sqrt(Scene().stiffness / Scene().m_eff_disk)
    assert t["spring_2_over_w0"] == pytest.approx(2 / w0)
    assert t["spring_undamped"] == pytest.approx(2 / w0, rel=1e-6)  # Verlet's textbook limit
    assert t["tangential_viscous"] < t["normal_damped_disk"] < t["spring_2_over_w0"]


def test_a_third_registered_engine_is_stressed_with_generic_settings(monkeypatch):
    """An engine with no per-engine data (ladder, spin reference, theory) still gets every section's tasks."""
    from studies import engines

    class Third(engines.SoftDiskEngine):
        name = "third-engine"
        label = "a third engine"

    monkeypatch.setitem(engines.ENGINES, "third-engine", Third())
    settings = dict(stress.PRESETS["tiny"], stiffness=[1])
    done = {name: set() for name in stress.TABLES}
    tasks = stress.build_tasks(settings, list(stress.SECTIONS), done, "test", ["dem", "third-engine"])
    third = [t for t in tasks if t["engine"] == "third-engine"]
    assert {t["section"] for t in third} == set(stress.SECTIONS)
    assert all(t["weight"] > 0 for t in third)
    (dt_task,) = [t for t in third if t["section"] == "dt"][:1]
    assert dt_task["integrator"] == "third-engine" and dt_task["spin_ref"] == {}
    rows = stress.run_task({**dt_task, "n_stab": 3, "stab_s": 0.005}, lambda x: None)
    assert rows[0]["engine"] == "third-engine" and rows[0]["cls"] in stress.CLASSES

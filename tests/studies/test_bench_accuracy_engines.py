"""``swirl bench accuracy`` runs any registered engine on its own terms: Bullet's work-precision family (dt and
solver iterations), an engine's own observable plan (Bullet's steps are dear: N = 37 alone, fewer seeds), and
notes that name the engines that ran (they said "both engines", Gear-5's and pymunk's references and pymunk's
extra seeds whatever ran)."""

from __future__ import annotations

import argparse

import pandas as pd
import pytest

from reference_dem import Scene
from studies.bench import accuracy
from studies.bench import workprecision as wp
from studies.bench.accuracy_notes import write_accuracy_md

pytest.importorskip("pybullet")


def test_bullets_family_varies_dt_and_iterations_around_its_default():
    fam = wp.family("bullet")
    full = fam.settings(False)
    (default,) = [s for s in full if s.default]
    assert default.config == fam.settings(True)[0].config and len(fam.settings(True)) == 1
    limit = default.config.dt_limit(Scene())
    assert all(s.config.dt <= limit for s in full)  # every setting passes the dt guard
    assert all(abs(wp.HORIZON / s.config.dt - round(wp.HORIZON / s.config.dt)) < 1e-6 for s in full)
    assert {s.config.iterations for s in full} > {default.config.iterations}
    assert fam.reference_config().dt < min(s.config.dt for s in full)
    assert fam.obs_reference(False).dt < default.config.dt


def test_an_engines_own_observable_plan_sets_its_runs_and_no_other(monkeypatch):
    plan = accuracy.obs_plan(False)
    assert plan["engines"]["bullet"]["ns"] == (37,) and plan["engines"]["pymunk"]["ns"] == accuracy.OBS_NS
    captured = []
    monkeypatch.setattr("studies.executor.run_tasks", lambda tasks, *a, **kw: captured.extend(tasks))
    settings = [s for s in wp.family("bullet").settings(False) if s.default] + [
        s for s in wp.family("pymunk").settings(False) if s.default]
    accuracy.run_observables(settings, plan, 1, {})
    own = plan["engines"]["bullet"]
    bullet = [t for t in captured if t.engine == "bullet"]
    points = {(t.tags["label"], n, seed, t.periods) for t in bullet for n, seed in t.points}
    label = settings[0].label
    assert points == ({(label, 37, s, own["periods"]) for s in range(own["seeds"])}
                      | {("reference", 37, s, own["ref_periods"]) for s in range(own["ref_seeds"])})
    pymunk = {n for t in captured if t.engine == "pymunk" for n, _ in t.points}
    assert pymunk == set(accuracy.OBS_NS)


def test_the_notes_name_only_the_engines_that_ran(tmp_path):
    kinds = pd.DataFrame([{"engine": "bullet", "family": "dt", "label": "dt=0.0002", "is_default": True,
                           "dt": 2e-4, "cost_n10": 1.0, "cost_n37": 3.5, "e_disk": 1e-3, "e_wall": 7e-3,
                           "err_impact": 7e-3, "err_short": 5e-3, "err_obs": 0.1}])
    args = argparse.Namespace(quick=False, jobs=1, repeats=1, engines="bullet", reuse_observables=None,
                              out=str(tmp_path))
    path = tmp_path / "bench_accuracy.md"
    write_accuracy_md(path, args, kinds, accuracy.pareto_verdicts(kinds.copy()), pd.DataFrame(), pd.DataFrame(),
                      pd.DataFrame(), accuracy.obs_plan(False), [], 1.0, "load", "load")
    text = path.read_text()
    assert "Work-precision of bullet" in text and f"--out {tmp_path}" in text
    assert "bullet: dt = 2.5e-05 s, iterations = 100" in text  # its short-horizon reference
    assert "bullet's own plan: N = 37, 2 seeds" in text and "(bullet: e_disk, e_wall)" in text
    assert "pymunk" not in text and "Gear-5" not in text and "both engines" not in text


def test_verdicts_without_observables_are_over_the_kinds_measured():
    # --no-observables leaves err_obs NaN everywhere: a joint verdict over all three kinds then compared no
    # setting and said "on the front" of a default that a cheaper, more accurate setting dominates.
    kinds = pd.DataFrame([
        {"engine": "bullet", "family": "dt", "label": "dt=0.0002", "is_default": True, "cost_n37": 3.5,
         "err_impact": 8e-3, "err_short": 6e-3, "err_obs": float("nan")},
        {"engine": "bullet", "family": "dt", "label": "dt=0.0005", "is_default": False, "cost_n37": 1.5,
         "err_impact": 7e-3, "err_short": 5e-3, "err_obs": float("nan")}])
    verdicts = accuracy.pareto_verdicts(kinds.copy())
    assert list(verdicts.kind) == ["impact", "short", "joint (all three)"]
    joint = verdicts.set_index("kind").loc["joint (all three)"]
    assert not joint.on_front and joint.front == "dominated by: dt=0.0005"


def test_swirl_bench_accuracy_no_observables_writes_no_observable_tables(tmp_path, capsys):
    from studies.cli import main

    out = tmp_path / "acc"
    assert main(["bench", "accuracy", "--quick", "--engines", "pymunk", "--repeats", "1", "--no-observables",
                 "--out", str(out)]) == 0
    assert not any(out.glob("bench_accuracy_quick_obs*.csv"))
    settings = pd.read_csv(out / "bench_accuracy_quick_settings.csv")
    assert settings.err_obs.isna().all() and settings.err_short.notna().all()
    assert "obs" not in set(pd.read_csv(out / "bench_accuracy_quick_pareto.csv").kind)
    text = (out / "bench_accuracy_quick.md").read_text()
    assert "--no-observables" in text and "Observable level not run" in text
    assert main(["bench", "accuracy", "--no-observables", "--reuse-observables", "x.csv", "--out", str(out)]) == 2
    assert "--no-observables: not with --reuse-observables" in capsys.readouterr().err

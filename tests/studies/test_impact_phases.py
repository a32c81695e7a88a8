"""``swirl bench accuracy``'s impact probe averaged over the impact's phase within a step (studies.bench.impact_phases)
for an engine without a probe of its own (Bullet): on MuJoCo it reproduces MuJoCo's own phase-averaged probe, on
Bullet it is within Bullet's restitution over a step's phases where the one-phase probe reads a step's end, and the
accuracy bench takes it for Bullet's settings and for no engine with its own probe."""

from __future__ import annotations

import numpy as np
import pytest

from reference_dem import Scene
from studies import engines
from studies.bench import workprecision as wp
from studies.bench.impact_phases import PHASES, phase_averaged_impacts, phase_fractions
from studies.engines.defaults import generic_impacts


def test_the_phases_cover_a_step_evenly():
    f = phase_fractions(8)
    assert np.allclose(np.diff(f), 1 / 8) and f[0] == pytest.approx(1 / 16) and len(phase_fractions()) == PHASES


def test_on_mujoco_it_reproduces_mujocos_own_phase_averaged_probe():
    """The same head-on disk-disk impact at the same 8 phases of a step (the generic probe's gap is 0.01 cm wider,
    5 whole steps at MuJoCo's dt), through the engine contract instead of MuJoCo's own runner."""
    pytest.importorskip("mujoco")
    from swirl_mujoco.impacts import probe

    entry = engines.get("mujoco")
    cfg = entry.default_config()
    assert (0.01 / 10.0 / cfg.dt) == pytest.approx(round(0.01 / 10.0 / cfg.dt), abs=1e-9)
    ours, theirs = phase_averaged_impacts(entry, cfg, phases=8), probe(cfg)
    assert ours["e_disk"] == pytest.approx(theirs["e_disk"], abs=1e-6)
    assert ours["e_disk_err"] == pytest.approx(theirs["e_disk_err"], abs=2e-6)


def test_on_bullet_the_average_is_fair_where_one_phase_reads_a_steps_end():
    """Bullet at its default dt: the one-phase probe's disks touch at a step's end (e_disk 0.75 % low); at phases
    spread over the step e_disk is the Scene's closed form, and e_wall within 0.3 % of its own."""
    pytest.importorskip("pybullet")
    entry = engines.get("bullet")
    cfg = entry.default_config()
    one, avg = generic_impacts(entry, cfg), phase_averaged_impacts(entry, cfg, phases=4)
    assert one["e_disk_err"] > 0.005  # the case this probe is for
    assert avg["e_disk_err"] < 1e-6 and avg["e_disk_spread"] < 1e-6 and avg["e_wall_err"] < 0.003


def test_on_bullet_the_walls_restitution_has_a_window_of_phases():
    """Why :data:`PHASES` is 64, not MuJoCo's 8: Bullet's e_wall falls where a step ends within its contact threshold
    of the face (1e-4 cm, at 10 cm/s 1/20 of a step at dt = 2e-4 s); 8 phases give that window 1/8 of the mean."""
    pytest.importorskip("pybullet")
    from studies.bench.impact_phases import _Delayed

    entry = engines.get("bullet")
    cfg = entry.default_config()
    e = {frac: generic_impacts(_Delayed(entry, frac * cfg.dt), cfg)["e_wall"] for frac in (0.125, 0.1875)}
    assert e[0.125] == pytest.approx(Scene().restitution("wall"), rel=3e-3)
    assert e[0.1875] < e[0.125] - 0.02


def test_the_accuracy_bench_averages_the_generic_probe_only(monkeypatch):
    pytest.importorskip("pybullet")
    from studies.bench import impact_phases

    assert wp.averages_phases("bullet")
    assert not any(wp.averages_phases(name) for name in ("dem", "pymunk", "box2d", "mujoco"))
    monkeypatch.setattr(impact_phases, "PHASES", 4)  # the wiring, not the number: a few runs
    (default,) = [s for s in wp.family("bullet").settings(True) if s.default]
    avg = phase_averaged_impacts(engines.get("bullet"), default.config, phases=4)
    assert wp.impact_errors(default) == {"e_disk": avg["e_disk_err"], "e_wall": avg["e_wall_err"]}

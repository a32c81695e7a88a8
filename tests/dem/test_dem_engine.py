"""The reference engine's public ``simulate``: drive, batching, recording, safety."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from reference_dem import DemConfig, Scene, SimulationError, make_schedule, simulate
from reference_dem.dem.neighbours import NeighbourList


@pytest.mark.parametrize("sense", [1, -1])
def test_single_disk_rolls_along_wall_in_swirl_sense(sense):
    """N = 1, at rest in the dish frame touching the wall: it rolls around the wall with the swirl."""
    sc = Scene(n=1, sense=sense)
    pos = (sc.dish_position(0.0) + np.array([sc.dish_radius - sc.disk_radius, 0.0]))[None]
    tr = simulate(sc, periods=3, initial={"pos": pos, "vel": sc.dish_velocity(0.0)[None]})
    rel, _ = tr.dish_frame()
    phi = np.unwrap(np.arctan2(rel[:, 0, 1], rel[:, 0, 0]))
    rad = np.hypot(rel[:, 0, 0], rel[:, 0, 1])
    assert sense * (phi[-1] - phi[0]) > 2 * np.pi  # more than a full turn in 3 periods, in the swirl sense
    assert (rad > sc.dish_radius - sc.disk_radius - 0.02).all()  # stays at the wall
    # Rolling on the inside of the wall without slipping: W = -(R_d - r) phi' / r, opposite to the swirl.
    late = slice(len(tr.t) // 2, None)
    dphi = np.gradient(phi, tr.t)[late]
    rolling = -(sc.dish_radius - sc.disk_radius) * dphi / sc.disk_radius
    assert np.sign(tr.spin[late, 0]).mean() == pytest.approx(-sense)
    assert np.median(np.abs(tr.spin[late, 0] - rolling)) < 0.05 * np.median(np.abs(rolling))


@pytest.mark.slow
@pytest.mark.parametrize(("cfg", "periods"), [(DemConfig(), 0.5), (DemConfig(integrator="gear5", dt=1.5e-5), 0.15)])
def test_batch_equals_alone(cfg, periods):
    """Mixed N, sense and friction (so per-disk parameter arrays): bit-for-bit in practice."""
    scenes = [Scene(n=7), Scene(n=1), Scene(n=20, mu_disk=0.3), Scene(n=12, sense=-1)]
    seeds = [3, 1, 2, 5]
    batch = simulate(scenes, cfg, periods=periods, seed=seeds)
    assert isinstance(batch, list) and len(batch) == 4
    for sc, sd, tb in zip(scenes, seeds, batch, strict=True):
        ta = simulate(sc, cfg, periods=periods, seed=sd)
        for name in ("pos", "vel", "angle", "spin", "dish_pos", "dish_vel", "t"):
            assert np.abs(getattr(tb, name) - getattr(ta, name)).max() <= 1e-12, name
        assert tb.seed == sd and tb.scene == sc
    # Systems really interacted (otherwise the check above would be trivial).
    assert np.abs(batch[2].spin).max() > 1.0


def test_recording_schedule_fields_and_metadata():
    sc = Scene(n=5)
    calls = []
    cfg = DemConfig()
    tr = simulate(sc, cfg, periods=1.0, settle=0.5, sample_every=40, seed=2, fields=("spin",),
                  progress=calls.append)
    sched = make_schedule(sc.period, cfg.dt, 1.0, 0.5, 40)
    assert np.array_equal(tr.t, sched.frame_times())
    assert tr.t[0] == pytest.approx(sched.settle_steps * cfg.dt)
    assert tr.vel is None and tr.angle is None and tr.spin is not None
    assert tr.engine == "dem" and tr.config == cfg.to_dict()
    assert tr.info["steps"] == sched.total_steps and tr.info["dt"] == cfg.dt and tr.info["wall_s"] > 0
    assert 10 <= len(calls) <= 210 and calls[-1] == pytest.approx(1.0)
    assert np.allclose(tr.dish_pos, sc.dish_position(tr.t))


def test_spins_skipped_without_friction():
    sc = Scene(n=6, mu_disk=0.0, mu_wall=0.0)
    init = dict(zip(("pos", "vel"), __import__("reference_dem").initial_state(sc, 0), strict=True))
    init["spin"] = np.full(6, 3.0)
    tr = simulate(sc, periods=0.2, initial=init)
    assert tr.info["spins_integrated"] is False
    assert np.all(tr.spin == 3.0)
    assert np.allclose(tr.angle, 3.0 * tr.t[:, None])


def test_static_dish_disk_at_rest_stays():
    sc = Scene(n=3, amplitude=0.0)
    tr = simulate(sc, periods=0.2, seed=0)
    assert np.abs(tr.pos - tr.pos[0]).max() == 0.0


def test_escape_and_nan_name_system_disk_time():
    scenes = [Scene(n=2), Scene(n=3)]
    from reference_dem import initial_state

    inits = [dict(zip(("pos", "vel"), initial_state(sc, 0), strict=True)) for sc in scenes]
    bad = {k: v.copy() for k, v in inits[1].items()}
    bad["pos"][2] = scenes[1].dish_position(0.0) + np.array([scenes[1].dish_radius + 0.01, 0.0])
    with pytest.raises(SimulationError, match="left the dish") as err:
        simulate(scenes, periods=0.1, initial=[inits[0], bad])
    assert (err.value.system, err.value.disk, err.value.time) == (1, 2, 0.0)
    # A disk shot through the wall mid-run.
    fast = {k: v.copy() for k, v in inits[1].items()}
    fast["vel"][1] = [1e5, 0.0]
    with pytest.raises(SimulationError) as err:
        simulate(scenes, periods=0.1, initial=[inits[0], fast])
    assert err.value.system == 1 and err.value.disk == 1 and 0 < err.value.time <= 100 * DemConfig().dt
    nan = {k: v.copy() for k, v in inits[0].items()}
    nan["vel"][0, 1] = np.nan
    with pytest.raises(SimulationError, match="non-finite") as err:
        simulate(scenes, periods=0.1, initial=[nan, inits[1]])
    assert (err.value.system, err.value.disk) == (0, 0)


def test_neighbour_list_finds_every_close_pair_of_each_system():
    rng = np.random.default_rng(0)
    m_per = [30, 1, 50]
    system = np.repeat(np.arange(3), m_per)
    rel = rng.uniform(-4.5, 4.5, size=(sum(m_per), 2))
    nl = NeighbourList(system, 3, 0.6115, 5.2, 0.15)
    nl.build(rel)
    found = set(zip(nl.i.tolist(), nl.j.tolist(), strict=True))
    want = set()
    for a in range(len(rel)):
        for b in range(a + 1, len(rel)):
            if system[a] == system[b] and np.hypot(*(rel[a] - rel[b])) < 2 * 0.6115 + 0.15:
                want.add((a, b))
    assert found == want
    assert list(found) and all(system[a] == system[b] for a, b in found)
    keys = nl.i * len(rel) + nl.j
    assert (np.diff(keys) > 0).all()  # sorted by (i, j)


def test_never_imports_pymunk():
    code = "import sys, reference_dem, reference_dem.dem.engine; assert 'pymunk' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_skin_does_not_change_the_trajectory():
    """The neighbour list only culls: any skin (rebuilt often or rarely) gives the same forces, bit for bit."""
    sc = Scene(n=30)
    a = simulate(sc, DemConfig(skin=0.02), periods=0.1, seed=4)
    b = simulate(sc, DemConfig(skin=0.6), periods=0.1, seed=4)
    assert a.info["neighbour_builds"] > 3 * b.info["neighbour_builds"]
    assert np.array_equal(a.pos, b.pos) and np.array_equal(a.spin, b.spin)

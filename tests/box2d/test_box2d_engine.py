"""The Box2D engine as a whole: config and guards, drive, determinism, safety, rolling locked to the drive.
CGS units."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reference_dem import Scene, SimulationError, StabilityError, Trajectory
from reference_dem import observables as obs
from swirl_box2d import Box2DConfig

pytest.importorskip("Box2D", reason="the box2d engine needs the optional package box2d: pip install 'swirl[box2d]'")

from swirl_box2d import Box2DSystem, ring_geometry, simulate  # noqa: E402
from swirl_box2d.world import new_world  # noqa: E402
from tests.helpers import locked_single_disk  # noqa: E402

CFG = Box2DConfig()


def test_config_round_trip_and_defaults_documented():
    d = CFG.to_dict()
    assert Box2DConfig.from_dict(d) == CFG
    for name in d:
        assert f"{name}:" in Box2DConfig.__doc__, f"field {name} undocumented"
    for bad, match in ((dict(wall="circle"), "Box2DConfig.wall"), (dict(velocity_iterations=0), "velocity_iter"),
                       (dict(length_unit=-1.0), "length_unit"), (dict(dt=0.0), "Box2DConfig.dt")):
        with pytest.raises(ValueError, match=match):
            Box2DConfig(**bad)


def test_validate_refuses_dt_past_the_guard_in_one_line():
    scene = Scene(n=2)
    CFG.validate(scene)
    with pytest.raises(StabilityError, match=r"^dt=0\.002 s.*deep-overlap guard.*use dt <= 0\.00102") as info:
        Box2DConfig(dt=2e-3).validate(scene)
    assert "\n" not in str(info.value)
    with pytest.raises(StabilityError, match="dt="):
        simulate(scene, Box2DConfig(dt=2e-3), periods=1)
    with pytest.warns(RuntimeWarning, match="running anyway"):
        Box2DConfig(dt=2e-3, force=True).validate(scene)  # forced: a warning, no refusal
    with pytest.raises(StabilityError, match="length_unit"):
        Box2DConfig(length_unit=20.0).validate(scene)  # slop 0.1 cm: a sixth of a disk radius


def test_ring_inner_surface_within_reported_error_of_dish_radius():
    scene = Scene(n=1)
    r_v, skin, err = ring_geometry(scene, CFG)
    m = CFG.wall_segments
    assert skin == pytest.approx(0.01)
    assert r_v - skin - scene.dish_radius == pytest.approx(err)  # at a vertex
    assert scene.dish_radius - (r_v * math.cos(math.pi / m) - skin) == pytest.approx(err)  # mid-facet
    assert err < 2e-3


@pytest.mark.slow  # a long simulation: 200 periods, as the pymunk (1000) and mujoco (200) dish tests
def test_dish_stays_on_its_circle_without_drift():
    """200 periods (160 000 steps) of the dish alone: the float32 position stays within a few float32
    roundings of the exact circle (ulp(6 cm) = 4.8e-7 cm), at the end as after the first period."""
    scene = Scene(n=1)
    world = new_world(CFG)
    x0 = scene.dish_position(0.0)
    dish = world.CreateKinematicBody(position=tuple(x0))
    system = Box2DSystem(world, dish, [], scene, CFG, 0.0)
    steps = round(200 * scene.period / CFG.dt)
    errs, k = [], 0
    for stop in np.linspace(0, steps, 11).astype(int)[1:]:
        system.run(k, int(stop))
        k = int(stop)
        errs.append(float(np.hypot(*(np.array(dish.position) - scene.dish_position(k * CFG.dt)))))
    assert max(errs) < 2e-6  # float32, not float64: this is where the engine's precision shows
    assert dish.angle == 0.0 and dish.angularVelocity == 0.0


def test_trajectory_shape_fields_and_info():
    scene = Scene(n=5)
    calls = []
    tr = simulate(scene, CFG, periods=1, settle=0.5, seed=3, fields=("spin",), progress=calls.append)
    assert isinstance(tr, Trajectory) and tr.engine == "box2d"
    assert tr.vel is None and tr.angle is None and tr.spin is not None
    assert tr.config == CFG.to_dict()
    assert tr.info["steps"] == round(1.5 * scene.period / CFG.dt) and tr.info["box2d_version"].startswith("2.3")
    assert tr.info["dish_position_error"] < 2e-6
    np.testing.assert_allclose(tr.dish_pos, scene.dish_position(tr.t), atol=2e-6)
    assert 1 <= len(calls) <= 300 and calls[-1] == 1.0
    tr0 = simulate(scene, CFG, periods=0.1, seed=3, sample_every=1)  # disks start at rest in the dish frame
    np.testing.assert_allclose(tr0.dish_frame()[1][0], 0.0, atol=1e-5)


def test_same_inputs_give_identical_trajectory():
    scene = Scene(n=20)
    a = simulate(scene, CFG, periods=2, seed=7)
    b = simulate(scene, CFG, periods=2, seed=7)
    for name in ("t", "pos", "vel", "angle", "spin", "dish_pos"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert not np.array_equal(a.pos, simulate(scene, CFG, periods=2, seed=8).pos)


@pytest.mark.parametrize("sense", [1, -1])
def test_single_disk_rolls_locked_to_the_drive(sense):
    """The rotation regime's steady state: the disk orbits the dish at the drive's w, rolling, trailing the
    inertial force only by the polygon wall's rolling resistance (~4/M rad, as in pymunk: measured 0.045 at
    M = 96, 0.016 at 384)."""
    scene = Scene(n=1, sense=sense)
    lags = {}
    for m in (96, 384):
        tr = simulate(scene, CFG.replace(wall_segments=m), periods=10, settle=2, initial=locked_single_disk(scene))
        w = obs.block_average(obs.omega_dish_series(tr, wall_only=False), tr.t, min_block_s=scene.period)
        assert w.value == pytest.approx(sense * scene.omega, abs=4 * w.err + 1e-3 * scene.omega)
        rel, _ = tr.dish_frame()
        theta = np.unwrap(np.arctan2(rel[:, 0, 1], rel[:, 0, 0]))
        orbit = np.gradient(theta, tr.t) * (scene.dish_radius - scene.disk_radius)
        roll = -tr.spin[:, 0] * scene.disk_radius
        assert np.median(np.abs(orbit - roll)) < 0.01 * np.median(np.abs(orbit))  # rolling, not sliding
        lags[m] = obs.phase_lag(tr).value
    assert 0 < lags[384] < 0.02 and 2.0 * lags[384] < lags[96] < 6.0 / 96


@pytest.mark.parametrize("sense", [1, -1])
def test_single_disk_from_rest_ends_up_rolling_in_the_swirl_sense(sense):
    scene = Scene(n=1, sense=sense)
    tr = simulate(scene, CFG, periods=8, settle=10, seed=0)
    rel, _ = tr.dish_frame()
    assert (np.hypot(rel[..., 0], rel[..., 1])[:, 0] > scene.dish_radius - scene.disk_radius - 0.02).all()
    theta = np.unwrap(np.arctan2(rel[:, 0, 1], rel[:, 0, 0]))
    assert sense * (theta[-1] - theta[0]) / (2 * math.pi) > 2.0


def _state(scene, pos):
    pos = np.asarray(pos, float) + scene.dish_position(0.0)
    return {"pos": pos, "vel": np.repeat(scene.dish_velocity(0.0)[None, :], len(pos), 0)}


def test_bad_states_are_errors():
    scene = Scene(n=2)
    r = scene.disk_radius
    with pytest.raises(SimulationError, match="outside the dish"):
        simulate(Scene(n=1), CFG, periods=1, initial=_state(scene, [[4.7, 0.0]]))
    state = _state(scene, [[-1.0, 0.0], [1.0, 0.0]])
    state["vel"][1, 0] = np.nan
    with pytest.raises(SimulationError, match="NaN") as info:
        simulate(scene, CFG, periods=1, initial=state)
    assert info.value.disk == 1
    with pytest.raises(SimulationError, match="disk-disk overlap"):
        simulate(scene, CFG, periods=1, initial=_state(scene, [[0.0, 0.0], [1.5 * r, 0.0]]))
    with pytest.raises(SimulationError, match="disk-wall overlap"):
        simulate(scene, CFG, periods=1, initial=_state(scene, [[0.0, 0.0], [4.5 - 0.6 * r, 0.0]]))
    simulate(scene, CFG, periods=0.2, initial=_state(scene, [[0.0, 0.0], [1.9 * r, 0.0]]))  # shallow: resolved


@pytest.mark.parametrize("n", [2, 10, 37, 300])
def test_overlap_guard_finds_the_deepest_pair_without_all_pairs(n, monkeypatch):
    """check_state forms only close pairs (the core's cell list) at every N, and names the same deepest pair
    as a naive loop over all pairs (issue 23: no all-pairs work outside the N <= 48 brute-force kernels)."""
    from types import SimpleNamespace

    from reference_dem import initial_state
    from swirl_box2d.engine import check_state

    r = Scene().disk_radius
    scene = Scene(n=n) if n <= 42 else Scene(n=n, dish_radius=r * math.sqrt(n / (32 * (r / 4.5) ** 2)))
    system = SimpleNamespace(scene=scene, config=CFG)
    pos, _ = initial_state(scene, 0)
    rows = np.zeros((n + 1, 6))
    rows[0, 1:3] = scene.dish_position(0.0)
    rows[1:, 1:3] = pos
    naive = [(i, j) for i in range(n) for j in range(i + 1, n)]  # before triu_indices is refused
    monkeypatch.setattr(np, "triu_indices", lambda *a, **k: pytest.fail("all pairs formed"))
    check_state(system, rows, 0.0)  # a legal placement passes
    rng = np.random.default_rng(n)
    i, j = sorted(rng.choice(n, 2, replace=False).tolist())
    u = rows[1 + i, 1:3] - rows[0, 1:3]
    rows[1 + j, 1:3] = rows[1 + i, 1:3] - 1.6 * r * u / np.hypot(*u)  # 0.4 r deep (guard 0.2 r), inwards
    d2 = {(a, b): float(((rows[1 + a, 1:3] - rows[1 + b, 1:3]) ** 2).sum()) for a, b in naive}
    a, b = min(d2, key=d2.get)
    with pytest.raises(SimulationError, match=f"between disks {a} and {b} deeper") as info:
        check_state(system, rows, 1.5)
    assert info.value.disk == a and info.value.time == 1.5


@pytest.mark.parametrize("frame", ["lab", "dish"])
def test_plain_loop_reference_runs_the_same_world(frame):
    """The benchmarks' cost floor (swirl bench scaling's plain-loop column): a bare Box2D loop on the world
    simulate builds, in either frame; the registry entry offers it."""
    from reference_dem.placement import initial_state
    from studies import engines
    from swirl_box2d import Box2DConfig

    scene = Scene(n=10)
    pos, vel = initial_state(scene, 0)
    cfg = Box2DConfig(frame=frame)
    secs = engines.get("box2d").plain_loop(scene, cfg, {"pos": pos, "vel": vel}, 200)
    assert isinstance(secs, float) and 0 < secs < 60

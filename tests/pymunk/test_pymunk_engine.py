"""The pymunk engine as a whole: drive, determinism, safety, the swirl itself. CGS units."""

from __future__ import annotations

import math

import numpy as np
import pymunk
import pytest

from reference_dem import Scene, SimulationError, StabilityError, Trajectory, initial_state
from reference_dem.placement import PlacementError
from swirl_pymunk import PymunkConfig, PymunkSystem, build_space, ring_geometry, simulate
from swirl_pymunk.engine import run_steps

CFG = PymunkConfig()


def test_config_round_trip_and_defaults_documented():
    d = CFG.to_dict()
    assert PymunkConfig.from_dict(d) == CFG
    doc = PymunkConfig.__doc__
    for name in d:
        assert f"{name}:" in doc, f"field {name} undocumented"
    with pytest.raises(ValueError, match="spatial_index"):
        PymunkConfig(spatial_index="quadtree")
    with pytest.raises(ValueError, match="iterations"):
        PymunkConfig(iterations=0)


def test_validate_refuses_dt_near_wall_thickness():
    scene = Scene(n=2)
    with pytest.raises(StabilityError, match=r"dt=0\.01 s"):
        PymunkConfig(dt=0.01).validate(scene)
    with pytest.raises(StabilityError, match="dt="):
        simulate(scene, PymunkConfig(dt=0.01), periods=1)
    PymunkConfig(dt=0.01, force=True).validate(scene)  # forced: no refusal
    CFG.validate(scene)
    with pytest.raises(StabilityError, match=r"dt=0\.002 s.*deep-overlap guard"):
        PymunkConfig(dt=2e-3).validate(scene)
    # A thin wall lowers the limit: the default dt is then refused too.
    with pytest.raises(StabilityError, match="wall_thickness"):
        PymunkConfig(wall_thickness=0.1).validate(scene)
    with pytest.raises(StabilityError, match=r"dt=0\.005 s.*exceeds.*wall_thickness"):
        PymunkConfig(dt=5e-3, max_overlap_fraction=1.0).validate(scene)


def test_ring_inner_surface_within_reported_error_of_dish_radius():
    scene = Scene(n=1)
    r_v, r_s, err = ring_geometry(scene, CFG)
    m = CFG.wall_segments
    at_vertex = r_v - r_s
    at_middle = r_v * math.cos(math.pi / m) - r_s
    assert at_vertex - scene.dish_radius == pytest.approx(err)
    assert scene.dish_radius - at_middle == pytest.approx(err)
    assert err < 2e-3


@pytest.mark.slow
def test_dish_stays_on_its_circle_for_1000_periods():
    """Chipmunk integrates the kinematic dish from the velocity we set: no drift over 1e3 periods.

    The space holds the dish body alone (the disks and segments do not change how Chipmunk moves a
    kinematic body), so 1e3 periods at the default dt stay cheap.
    """
    scene = Scene(n=1)
    system = build_space(scene, CFG, scene.dish_position(0.0)[None, :], scene.dish_velocity(0.0)[None, :])
    bare = pymunk.Space()
    dish = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    bare.add(dish)
    system = PymunkSystem(bare, dish, [], [], scene, CFG, system.materials, system.wall_radius_error)
    system.set_dish(0.0)
    steps = round(1000 * scene.period / CFG.dt)
    worst = 0.0
    k = 0
    for stop in np.linspace(0, steps, 21).astype(int)[1:]:
        run_steps(system, k, int(stop))
        k = int(stop)
        err = np.hypot(*(np.array(system.dish.position) - scene.dish_position(k * CFG.dt)))
        worst = max(worst, err)
    assert k == steps
    assert worst < 1e-9
    assert system.dish.angle == 0.0 and system.dish.angular_velocity == 0.0


def test_dish_update_in_a_full_space_lands_on_the_circle():
    scene = Scene(n=3)
    pos, vel = initial_state(scene, 0)
    system = build_space(scene, CFG, pos, vel)
    steps = round(3 * scene.period / CFG.dt) + 7
    run_steps(system, 0, steps)
    err = np.hypot(*(np.array(system.dish.position) - scene.dish_position(steps * CFG.dt)))
    assert err < 1e-12
    # The dish carries the velocity of its next step: the chord A w sinc(w dt / 2) of the circle,
    # within (w dt)^2 / 24 (relative) of x_d' at the step's midpoint.
    wdt = scene.omega * CFG.dt
    np.testing.assert_allclose(
        system.dish.velocity,
        scene.dish_velocity((steps + 0.5) * CFG.dt),
        rtol=0,
        atol=scene.amplitude * scene.omega * wdt**2 / 20,
    )


def test_trajectory_shape_fields_and_info():
    scene = Scene(n=5)
    calls = []
    tr = simulate(scene, CFG, periods=1, settle=0.5, seed=3, fields=("spin",), progress=calls.append)
    assert isinstance(tr, Trajectory) and tr.engine == "pymunk"
    assert tr.vel is None and tr.angle is None and tr.spin is not None
    assert tr.config == CFG.to_dict()
    assert tr.info["steps"] == round(1.5 * scene.period / CFG.dt) and tr.info["dt"] == CFG.dt
    assert tr.info["wall_s"] > 0 and tr.info["dish_position_error"] < 1e-12
    assert tr.t[0] == pytest.approx(0.5 * scene.period)
    np.testing.assert_allclose(tr.dish_pos, scene.dish_position(tr.t), atol=1e-12)
    assert 1 <= len(calls) <= 300 and calls[-1] == 1.0
    # Disks start at rest in the dish frame.
    tr0 = simulate(scene, CFG, periods=0.1, seed=3, sample_every=1)
    np.testing.assert_allclose(tr0.dish_frame()[1][0], 0.0, atol=1e-12)


def test_same_inputs_give_identical_trajectory():
    scene = Scene(n=20)
    a = simulate(scene, CFG, periods=2, seed=7)
    b = simulate(scene, CFG, periods=2, seed=7)
    for name in ("t", "pos", "vel", "angle", "spin", "dish_pos", "dish_vel"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    c = simulate(scene, CFG, periods=2, seed=8)
    assert not np.array_equal(a.pos, c.pos)


@pytest.mark.parametrize("sense", [1, -1])
def test_single_disk_rolls_along_the_wall_in_the_swirl_sense(sense):
    scene = Scene(n=1, sense=sense)
    tr = simulate(scene, CFG, periods=8, settle=10, seed=0)  # bounces for ~6 periods, then rolls
    rel, _ = tr.dish_frame()
    rad = np.hypot(rel[..., 0], rel[..., 1])[:, 0]
    assert (rad > scene.dish_radius - scene.disk_radius - 0.02).all()  # at the wall throughout
    theta = np.unwrap(np.arctan2(rel[:, 0, 1], rel[:, 0, 0]))
    turns = (theta[-1] - theta[0]) / (2 * math.pi)
    assert sense * turns > 2.0  # orbits the dish in the swirl's sense
    # Rolling, not sliding: the centre's speed along the wall matches the spin, r |spin| ~ (R - r) |dtheta/dt|.
    orbit = np.gradient(theta, tr.t) * (scene.dish_radius - scene.disk_radius)
    roll = -tr.spin[:, 0] * scene.disk_radius
    assert np.median(np.abs(orbit - roll)) < 0.05 * np.median(np.abs(orbit))


def _state(scene, pos, vel=None):
    pos = np.asarray(pos, float) + scene.dish_position(0.0)
    vel = np.repeat(scene.dish_velocity(0.0)[None, :], len(pos), 0) if vel is None else np.asarray(vel, float)
    return {"pos": pos, "vel": vel}


def test_disk_outside_the_dish_is_an_error():
    scene = Scene(n=1)
    with pytest.raises(SimulationError, match="outside the dish") as info:
        simulate(scene, CFG, periods=1, initial=_state(scene, [[4.7, 0.0]]))
    assert info.value.disk == 0


def test_nan_is_an_error():
    scene = Scene(n=2)
    state = _state(scene, [[-1.0, 0.0], [1.0, 0.0]])
    state["vel"][1, 0] = np.nan
    with pytest.raises(SimulationError, match="NaN") as info:
        simulate(scene, CFG, periods=1, initial=state)
    assert info.value.disk == 1


def test_deep_overlap_is_an_error():
    scene = Scene(n=2)
    r = scene.disk_radius
    with pytest.raises(SimulationError, match="disk-disk overlap"):
        simulate(scene, CFG, periods=1, initial=_state(scene, [[0.0, 0.0], [1.5 * r, 0.0]]))
    with pytest.raises(SimulationError, match="disk-wall overlap"):
        simulate(scene, CFG, periods=1, initial=_state(scene, [[0.0, 0.0], [4.5 - 0.6 * r, 0.0]]))
    # A shallow overlap is allowed (and resolved).
    simulate(scene, CFG, periods=0.2, initial=_state(scene, [[0.0, 0.0], [1.9 * r, 0.0]]))


@pytest.mark.slow
def test_dense_dish_runs_50_periods_without_escape():
    """N = 42 (the most the placement fits), or N = 40 while placement cannot give 42."""
    try:
        scene = Scene(n=42)
        initial_state(scene, 1)
    except (PlacementError, ValueError):
        scene = Scene(n=40)
    traj = simulate(scene, CFG, periods=50, seed=1, fields=())
    rel, _ = traj.dish_frame()
    rad = np.hypot(rel[..., 0], rel[..., 1])
    # Centres stay inside: overlaps with the wall are at most one step's travel (~v dt), far from escape.
    assert rad.max() < scene.dish_radius - scene.disk_radius + 0.05
    assert traj.info["steps"] == round(50 * scene.period / CFG.dt)


def test_big_dish_overlap_check_uses_cell_list_and_still_catches_overlaps():
    import numpy as np
    import pytest

    from reference_dem import Scene, SimulationError
    from reference_dem.placement import place_disks
    from swirl_pymunk import engine
    from swirl_pymunk.config import PymunkConfig

    n = engine.BRUTE_MAX_N + 150
    scene = Scene(n=n, dish_radius=4.5 * (n / 30) ** 0.5)
    pos = place_disks(n, scene.dish_radius, scene.disk_radius, seed=1)
    pos[7] = pos[3] + [1.2 * scene.disk_radius, 0.0]  # 0.8 r overlap, deeper than the 0.2 r guard
    pos += scene.dish_position(0.0)
    vel = np.repeat(scene.dish_velocity(0.0)[None], n, 0)
    with pytest.raises(SimulationError, match="disk-disk overlap") as err:
        engine.simulate(scene, PymunkConfig(), periods=0.01, initial={"pos": pos, "vel": vel})
    assert {err.value.disk} <= {3, 7}

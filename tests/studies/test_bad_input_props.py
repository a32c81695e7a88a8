"""Property-based bad input over Scene, DemConfig, PymunkConfig and the run schedule (issue 7).

Every invalid value (negative, zero, NaN, inf, wrong type, an N that does not fit, a run that records
nothing) must be rejected with an error naming the parameter; every valid one must run (tiny runs).
Examples are few (max_examples <= 30) and runs tiny, so the file takes a few seconds.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from reference_dem import Scene, StabilityError
from reference_dem.dem.config import DemConfig
from reference_dem.dem.engine import simulate as dem_simulate
from reference_dem.placement import check_fits, max_n
from reference_dem.schedule import make_schedule
from swirl_pymunk.config import PymunkConfig
from swirl_pymunk.engine import simulate as pymunk_simulate

FEW = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])

POSITIVE = ("dish_radius", "disk_radius", "density", "stiffness", "frequency", "inertia_factor")
NON_NEGATIVE = ("amplitude", "gamma_n", "gamma_t", "mu_disk", "mu_wall")

not_finite = st.sampled_from([math.nan, math.inf, -math.inf])
negative = st.floats(max_value=-1e-12, allow_nan=False, allow_infinity=False)
wrong_type = st.one_of(st.text(max_size=3), st.none(), st.lists(st.integers(), max_size=2), st.just(True),
                       st.just(1 + 2j))  # fmt: skip


def _names(exc: BaseException, *names: str) -> bool:
    return any(n in str(exc) for n in names)


# ---- Scene ------------------------------------------------------------------------------------------


@FEW
@given(name=st.sampled_from(POSITIVE + NON_NEGATIVE), value=st.one_of(not_finite, negative))
def test_scene_rejects_non_finite_and_negative(name, value):
    with pytest.raises((ValueError, TypeError)) as err:
        Scene(**{name: value})
    assert f"Scene.{name}" in str(err.value)


@FEW
@given(name=st.sampled_from(POSITIVE))
def test_scene_rejects_zero_where_positive_required(name):
    with pytest.raises(ValueError) as err:
        Scene(**{name: 0.0})
    assert f"Scene.{name}" in str(err.value)


@FEW
@given(name=st.sampled_from(POSITIVE + NON_NEGATIVE + ("n", "sense")), value=wrong_type)
def test_scene_rejects_wrong_types(name, value):
    assume(not (name == "sense" and value is True))  # a known gap, see test_scene_rejects_bool_sense
    with pytest.raises((ValueError, TypeError)) as err:
        Scene(**{name: value})
    assert f"Scene.{name}" in str(err.value)


@FEW
@given(n=st.integers(max_value=0))
def test_scene_rejects_n_below_one(n):
    with pytest.raises(ValueError) as err:
        Scene(n=n)
    assert "Scene.n" in str(err.value)


@FEW
@given(n=st.integers(min_value=max_n(Scene()) + 1, max_value=10_000))
def test_placement_rejects_n_that_does_not_fit(n):
    # The fit check runs where disks are placed (issue 11), not in Scene.
    with pytest.raises(ValueError) as err:
        check_fits(Scene(n=n))
    assert "Scene.n" in str(err.value) and str(max_n(Scene())) in str(err.value)


@FEW
@given(n=st.floats(allow_nan=True).filter(lambda x: not (math.isfinite(x) and x.is_integer())))
def test_scene_rejects_fractional_n(n):
    with pytest.raises((ValueError, TypeError)) as err:
        Scene(n=n)
    assert "Scene.n" in str(err.value)


@FEW
@given(ratio=st.floats(min_value=1.0, max_value=10.0))
def test_scene_rejects_disk_larger_than_dish(ratio):
    with pytest.raises(ValueError) as err:
        Scene(n=1, disk_radius=4.5 * ratio)
    assert "Scene.disk_radius" in str(err.value)


@FEW
@given(factor=st.floats(min_value=1.0001, max_value=1e3))
def test_scene_rejects_inertia_factor_above_one_and_overdamping(factor):
    with pytest.raises(ValueError, match="Scene.inertia_factor"):
        Scene(inertia_factor=factor)
    w0 = math.sqrt(Scene().stiffness / Scene().m_eff_disk)
    with pytest.raises(ValueError, match="Scene.gamma_n"):
        Scene(gamma_n=2 * w0 * factor)


def test_scene_rejects_bad_sense_and_unknown_fields():
    for bad in (0, 2, -2, 0.5):
        with pytest.raises(ValueError, match="Scene.sense"):
            Scene(sense=bad)
    with pytest.raises(ValueError, match="unknown Scene field"):
        Scene.from_dict({**Scene().to_dict(), "stifness": 1.0})


def test_scene_rejects_bool_sense():
    with pytest.raises((TypeError, ValueError), match="Scene.sense"):
        Scene(sense=True)


def test_stability_report_survives_a_tiny_tangential_rate():
    rep = DemConfig().stability(Scene(n=1, gamma_t=1e-250))
    assert rep["dt_limit"] > 0


def test_scene_accepts_numpy_integer_n():
    assert Scene(n=np.int64(3)).n == 3


# ---- engine configs ---------------------------------------------------------------------------------

DEM_FIELDS = {"dt": "float>0", "skin": "float>=0", "check_every": "int>=1"}
PYMUNK_FIELDS = {
    "dt": "float>0", "collision_slop": "float>=0", "collision_bias": "[0,1)", "wall_thickness": "float>0",
    "max_overlap_fraction": "(0,1]", "iterations": "int>=1", "wall_segments": "int>=8", "check_every": "int>=1",
}  # fmt: skip


def _invalid_for(kind: str):
    base = [st.sampled_from([math.nan, -math.inf]), st.text(max_size=2), st.none()]
    if kind.startswith("int"):
        low = int(kind[5:])
        base += [st.integers(max_value=low - 1), st.floats(min_value=1.5, max_value=99.5).filter(lambda x: x % 1)]
    elif kind == "float>0":
        base += [negative, st.just(0.0), st.just(-0.0)]
    elif kind == "float>=0":
        base += [negative]
    elif kind == "[0,1)":
        base += [negative, st.floats(min_value=1.0, max_value=1e6)]
    elif kind == "(0,1]":
        base += [st.floats(max_value=0.0, allow_nan=False), st.floats(min_value=1.0001, max_value=1e6)]
    return st.one_of(*base)


@st.composite
def dem_invalid(draw):
    name = draw(st.sampled_from(sorted(DEM_FIELDS)))
    return name, draw(_invalid_for(DEM_FIELDS[name]))


@st.composite
def pymunk_invalid(draw):
    name = draw(st.sampled_from(sorted(PYMUNK_FIELDS)))
    return name, draw(_invalid_for(PYMUNK_FIELDS[name]))


@FEW
@given(case=dem_invalid())
def test_dem_config_rejects_invalid(case):
    name, value = case
    with pytest.raises((ValueError, TypeError)) as err:
        DemConfig(**{name: value})
    assert f"DemConfig.{name}" in str(err.value)


@FEW
@given(case=pymunk_invalid())
def test_pymunk_config_rejects_invalid(case):
    name, value = case
    with pytest.raises((ValueError, TypeError)) as err:
        PymunkConfig(**{name: value})
    assert f"PymunkConfig.{name}" in str(err.value)


@FEW
@given(value=st.one_of(st.text(max_size=6), st.integers(), st.none()))
def test_configs_reject_unknown_integrator_and_index(value):
    assume(value not in ("verlet", "gear5", "gear5_316", "bbtree", "hash"))
    with pytest.raises(ValueError, match="DemConfig.integrator"):
        DemConfig(integrator=value)
    with pytest.raises(ValueError, match="PymunkConfig.spatial_index"):
        PymunkConfig(spatial_index=value)


def test_pymunk_config_rejects_non_bool_force_and_unknown_keys():
    with pytest.raises(ValueError, match="PymunkConfig.force"):
        PymunkConfig(force="no")
    with pytest.raises(ValueError, match="unknown PymunkConfig field"):
        PymunkConfig.from_dict({"dtt": 1e-3})
    with pytest.raises(ValueError, match="PymunkConfig.wall_thickness"):
        PymunkConfig(wall_thickness=9.5).validate(Scene(n=1))


@pytest.mark.parametrize(
    "kw",
    [{"dt": math.inf}, {"skin": math.inf}, {"dt": True}, {"integrator": []}, {"force": "no"},
     {"clip_attraction": "yes"}],
)  # fmt: skip
def test_dem_config_rejects_inf_bool_and_non_bool(kw):
    (name,) = kw
    with pytest.raises((ValueError, TypeError), match=f"DemConfig.{name}"):
        DemConfig(**kw)


# ---- run schedule: periods / settle / sample_every that record nothing ------------------------------


@FEW
@given(
    periods=st.one_of(not_finite, st.floats(max_value=0.0, allow_nan=False), st.text(max_size=2), st.just(True)),
    engine=st.sampled_from(["dem", "pymunk"]),
)
def test_simulate_rejects_bad_periods(periods, engine):
    sim, cfg = (dem_simulate, DemConfig()) if engine == "dem" else (pymunk_simulate, PymunkConfig())
    with pytest.raises((ValueError, TypeError), match="periods"):
        sim(Scene(n=1), cfg, periods=periods)


@FEW
@given(settle=st.one_of(not_finite, negative, st.text(max_size=2)), engine=st.sampled_from(["dem", "pymunk"]))
def test_simulate_rejects_bad_settle(settle, engine):
    sim, cfg = (dem_simulate, DemConfig()) if engine == "dem" else (pymunk_simulate, PymunkConfig())
    with pytest.raises((ValueError, TypeError), match="settle"):
        sim(Scene(n=1), cfg, periods=1.0, settle=settle)


@FEW
@given(every=st.one_of(st.integers(max_value=0), st.floats(min_value=0.5, max_value=9.5), st.text(max_size=2)))
def test_schedule_rejects_bad_sample_every(every):
    with pytest.raises((ValueError, TypeError), match="sample_every"):
        make_schedule(0.4, 1e-3, 1.0, 0.0, every)


@FEW
@given(
    dt=st.floats(min_value=1e-6, max_value=1e-2),
    periods=st.floats(min_value=1e-6, max_value=10.0),
    every=st.integers(min_value=1, max_value=10**6),
    settle=st.floats(min_value=0.0, max_value=10.0),
)
def test_schedule_records_at_least_two_frames_or_says_why(dt, periods, every, settle):
    """A combination that samples nothing is refused naming periods and sample_every; any other records >= 2."""
    period = 0.4
    record_steps = round(periods * period / dt)
    if record_steps // every + 1 < 2:
        with pytest.raises(ValueError) as err:
            make_schedule(period, dt, periods, settle, every)
        assert _names(err.value, "periods") and _names(err.value, "sample_every")
    else:
        s = make_schedule(period, dt, periods, settle, every)
        assert s.n_frames >= 2 and s.total_steps == s.settle_steps + (s.n_frames - 1) * s.sample_every


@pytest.mark.parametrize("engine", ["dem", "pymunk"])
def test_simulate_refuses_a_run_that_samples_nothing(engine):
    sim, cfg = (dem_simulate, DemConfig()) if engine == "dem" else (pymunk_simulate, PymunkConfig())
    with pytest.raises(ValueError, match="fewer than 2 frames"):
        sim(Scene(n=1), cfg, periods=0.01, sample_every=10**6)


@pytest.mark.parametrize("engine", ["dem", "pymunk"])
def test_simulate_rejects_unknown_fields_and_bad_config_type(engine):
    sim = dem_simulate if engine == "dem" else pymunk_simulate
    with pytest.raises(ValueError, match="field"):
        sim(Scene(n=1), None, periods=0.1, fields=("velocity",))
    if engine == "pymunk":
        with pytest.raises(TypeError, match="PymunkConfig"):
            sim(Scene(n=1), DemConfig(), periods=0.1)


# ---- every valid value runs -------------------------------------------------------------------------


@st.composite
def valid_scenes(draw):
    dish = draw(st.floats(min_value=1.5, max_value=10.0))
    disk = dish * draw(st.floats(min_value=0.12, max_value=0.35))
    density = draw(st.floats(min_value=0.2, max_value=10.0))
    stiffness = draw(st.floats(min_value=1e4, max_value=1e8))
    mass = 4 / 3 * math.pi * disk**3 * density
    w0 = math.sqrt(stiffness / mass)  # wall contact (m_eff = m) is the easier one to overdamp
    kw = dict(
        dish_radius=dish, disk_radius=disk, density=density, stiffness=stiffness,
        amplitude=dish * draw(st.floats(min_value=0.0, max_value=0.5)),
        frequency=draw(st.floats(min_value=0.2, max_value=20.0)),
        sense=draw(st.sampled_from([1, -1])),
        inertia_factor=draw(st.floats(min_value=0.05, max_value=1.0)),
        gamma_n=2 * w0 * draw(st.floats(min_value=0.0, max_value=0.9)),
        gamma_t=draw(st.one_of(st.just(0.0), st.floats(min_value=1e-3, max_value=5000.0))),  # tiny: see xfail
        mu_disk=draw(st.floats(min_value=0.0, max_value=2.0)),
        mu_wall=draw(st.floats(min_value=0.0, max_value=2.0)),
    )  # fmt: skip
    n = draw(st.integers(min_value=1, max_value=3))  # 3 disks of r <= 0.35 R always fit (r <= 0.464 R)
    # Valid, but past the soft-contact model: a wall moving at A w squashes a disk by ~A w / w0; beyond a
    # fraction of the radius the engines stop with a SimulationError by design (found by hypothesis:
    # Y = 1e4, A w = 38 cm/s, overlap 0.77 r). Keep the drive's squash below 0.2 r.
    drive = kw["amplitude"] * 2 * math.pi * kw["frequency"]
    assume(drive / w0 < 0.2 * disk)
    return Scene(n=n, **kw)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scene=valid_scenes(), integrator=st.sampled_from(["verlet", "gear5"]), seed=st.integers(0, 2**16))
def test_every_valid_scene_runs_on_the_dem(scene, integrator, seed):
    limit = DemConfig(integrator=integrator).stability(scene)["dt_limit"]
    dt = min(0.5 * limit, scene.period / 100)
    cfg = DemConfig(integrator=integrator, dt=dt)
    try:
        cfg.validate(scene)
    except StabilityError as exc:
        # Refused before work, and only past the documented boundary: a plausible impact deeper than the
        # deep-overlap guard holds (contact.MAX_IMPACT_FRACTION of the radius); the message names the remedy.
        from reference_dem.dem.contact import MAX_IMPACT_FRACTION, impact_depth

        assert impact_depth(scene) > MAX_IMPACT_FRACTION * scene.disk_radius, str(exc)
        assert "amplitude" in str(exc) and "stiffness" in str(exc)
        return
    traj = dem_simulate(scene, cfg, periods=30 * dt / scene.period, sample_every=5, seed=seed)
    assert traj.n == scene.n and traj.n_frames >= 2 and np.isfinite(traj.pos).all()


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scene=valid_scenes(), seed=st.integers(0, 2**16))
def test_every_valid_scene_runs_on_pymunk(scene, seed):
    cfg = PymunkConfig(wall_thickness=min(1.0, 0.5 * scene.dish_radius), dt=min(1e-3, scene.period / 100))
    for _ in range(20):  # the guard names a dt it accepts; halve until it does (the guard may evolve)
        try:
            cfg.validate(scene)
            break
        except StabilityError:
            cfg = cfg.replace(dt=cfg.dt / 2)
    dt = cfg.dt
    traj = pymunk_simulate(scene, cfg, periods=30 * dt / scene.period, sample_every=5, seed=seed)
    assert traj.n == scene.n and traj.n_frames >= 2 and np.isfinite(traj.pos).all()


# ---- the engines' simulate: the wrong engine's config, a batch where one Scene is expected (issue 14) ----


def test_dem_simulate_refuses_a_pymunk_config_by_name():
    with pytest.raises(TypeError, match="DemConfig.*PymunkConfig runs with swirl_pymunk.simulate"):
        dem_simulate(Scene(n=2), PymunkConfig(), periods=0.5)


def test_pymunk_simulate_refuses_a_dem_config_and_a_list_by_name():
    with pytest.raises(TypeError, match="PymunkConfig.*DemConfig runs with reference_dem.simulate"):
        pymunk_simulate(Scene(n=2), DemConfig(), periods=0.5)
    with pytest.raises(TypeError, match="one Scene, got list.*does not batch"):
        pymunk_simulate([Scene(n=2), Scene(n=3)], periods=0.5)


@pytest.mark.parametrize("scenes", ["scene", 3, [Scene(n=2), "x"], {"n": 2}])
def test_dem_simulate_refuses_what_is_not_scenes(scenes):
    with pytest.raises(TypeError, match="Scene"):
        dem_simulate(scenes, periods=0.5)

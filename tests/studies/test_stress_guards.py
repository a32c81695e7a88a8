"""Built-in guards of both engines (issue 7): dt past the limit refused naming it, force runs with a warning,
and NaN / escape / deep-overlap detection in normal runs. Tiny runs only (a few hundred steps)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from reference_dem import Scene, SimulationError, StabilityError
from reference_dem.dem.config import DemConfig
from studies import engines
from swirl_pymunk.config import PymunkConfig

SCENE = Scene(n=2)
#: The numpy path of the DEM, whose force the NaN test poisons (a compiled backend would not call it).
NUMPY_DEM = {"backend": "numpy"} if "backend" in DemConfig.__dataclass_fields__ else {}


def dem_simulate(scene, config, **kw):
    return engines.get("dem").simulate_one(scene, config, **kw)


def pymunk_simulate(scene, config, **kw):
    return engines.get("pymunk").simulate_one(scene, config, **kw)


def _state(pos, vel=None):
    pos = np.asarray(pos, float) + SCENE.dish_position(0.0)
    vel = np.zeros_like(pos) if vel is None else np.asarray(vel, float)
    return {"pos": pos, "vel": vel}


def _run(engine: str, initial=None, steps: int = 40, **cfg):
    e = engines.get(engine)
    config = e.config_class(**cfg)
    periods = steps * config.dt / SCENE.period
    return e.simulate_one(SCENE, config, periods=periods, sample_every=1, initial=initial)


# ---- dt past the limit ---------------------------------------------------------------------------------


@pytest.mark.parametrize("integrator", ["verlet", "gear5"])
def test_dem_dt_past_limit_refused_naming_the_limit(integrator):
    rep = DemConfig(integrator=integrator).stability(SCENE)
    limit = rep["dt_limit"]
    cfg = DemConfig(integrator=integrator, dt=1.5 * limit)
    with pytest.raises(StabilityError) as err:
        cfg.validate(SCENE)
    msg = str(err.value)
    assert "stability limit" in msg and f"{limit:.4g}" in msg and rep["binding_limit"] in msg
    assert "force=True" in msg
    with pytest.raises(StabilityError):
        dem_simulate(SCENE, cfg, periods=0.01, sample_every=1)


def test_dem_dt_at_the_limit_is_allowed():
    limit = DemConfig().stability(SCENE)["dt_limit"]
    DemConfig(dt=0.999 * limit).validate(SCENE)


def test_dem_force_runs_past_the_limit_with_a_warning():
    limit = DemConfig().stability(SCENE)["dt_limit"]
    with pytest.warns(RuntimeWarning, match="running anyway"):
        traj = _run("dem", dt=1.2 * limit, force=True, steps=20)
    assert np.isfinite(traj.pos).all()


def test_pymunk_dt_past_travel_limit_refused_naming_dt_and_limit():
    with pytest.raises(StabilityError) as err:
        PymunkConfig(dt=0.02).validate(SCENE)
    msg = str(err.value)
    assert "dt=0.02" in msg and "use dt <=" in msg and "force=True" in msg
    with pytest.raises(StabilityError):
        pymunk_simulate(SCENE, PymunkConfig(dt=0.02), periods=0.5)


def test_pymunk_force_runs_past_the_limit():
    traj = _run("pymunk", dt=0.01, force=True, steps=5)
    assert np.isfinite(traj.pos).all()


def test_pymunk_force_warns():
    with pytest.warns(RuntimeWarning):
        PymunkConfig(dt=0.02, force=True).validate(SCENE)


@pytest.mark.parametrize("engine", ["dem", "pymunk"])
def test_cli_refuses_and_force_runs(engine, capsys):
    from studies.cli import main

    dt = "1e-3" if engine == "dem" else "0.02"
    base = ["run", "--engine", engine, "--n", "2", "--periods", "0.2", "--settle", "0", "--dt", dt, "--json"]
    assert main(base) == 2
    err = capsys.readouterr().err
    assert "swirl: error:" in err and ("stability limit" in err or "use dt <=" in err)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        assert main(base + ["--set", "force=true", "--sample-every", "1"]) in (0, 2)
    # with force the run is attempted: either it finished or the safety checks stopped it with a message
    out = capsys.readouterr()
    assert out.out.startswith("{") or "swirl: error:" in out.err


# ---- NaN / escape / deep overlap ------------------------------------------------------------------------


@pytest.mark.parametrize("engine", ["dem", "pymunk"])
def test_escape_detected(engine):
    r = SCENE.disk_radius
    with pytest.raises(SimulationError, match="dish") as err:
        _run(engine, _state([[SCENE.dish_radius + 3 * r, 0.0], [-1.5, 0.0]]))
    assert err.value.disk == 0 and err.value.time == 0.0


@pytest.mark.parametrize("engine", ["dem", "pymunk"])
def test_escape_during_run_detected(engine):
    """A disk shot at the wall at 1e5 cm/s crosses it within a few steps: stopped, not returned.

    force=True passes pymunk's up-front refusal of such an initial speed, to reach the run-time check."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        with pytest.raises(SimulationError, match="dish") as err:
            _run(engine, _state([[3.5, 0.0], [-1.5, 0.0]], [[1e5, 0.0], [0.0, 0.0]]), steps=60, force=True)
    assert err.value.disk == 0 and err.value.time > 0


def test_dem_nan_detected():
    with pytest.raises(SimulationError, match="non-finite"):
        _run("dem", _state([[math.nan, 0.0], [-1.5, 0.0]]))


def test_pymunk_nan_initial_state_detected():
    with pytest.raises(SimulationError, match="NaN"):
        _run("pymunk", _state([[math.nan, 0.0], [-1.5, 0.0]]))


def test_pymunk_nan_during_run_detected(monkeypatch):
    """A state turning NaN mid-run (simulated by corrupting a batch read) stops the run naming the disk."""
    import swirl_pymunk.engine as pe

    # The engine reads every check and record stop into one kept array (PymunkSystem.read_into).
    real = pe.PymunkSystem.read_into
    calls = {"n": 0}

    def corrupt(self, out):
        rows = real(self, out)
        calls["n"] += 1
        if calls["n"] > 3:
            rows[2, pe.COLUMNS["pos"]] = math.nan
        return rows

    monkeypatch.setattr(pe.PymunkSystem, "read_into", corrupt)
    with pytest.raises(SimulationError, match="NaN") as err:
        _run("pymunk", None, steps=100)
    assert err.value.disk == 1 and err.value.time > 0


def test_dem_nan_during_run_detected(monkeypatch):
    """A force turning NaN mid-run is caught within check_every steps."""
    from reference_dem.dem import contact

    real = contact.ContactForces.__call__
    calls = {"n": 0}

    def poisoned(self, *args, **kw):
        out = real(self, *args, **kw)
        calls["n"] += 1
        if calls["n"] == 15:
            out = out.copy()
            out[1] = math.nan
        return out

    monkeypatch.setattr(contact.ContactForces, "__call__", poisoned)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        with pytest.raises(SimulationError, match="non-finite") as err:
            _run("dem", None, steps=200, check_every=10, **NUMPY_DEM)
    assert err.value.disk == 1 and 0 < err.value.time <= 200 * DemConfig().dt


def test_pymunk_deep_overlap_detected():
    r = SCENE.disk_radius
    with pytest.raises(SimulationError, match="overlap") as err:
        _run("pymunk", _state([[0.0, 0.0], [1.2 * r, 0.0]]))
    assert "max_overlap_fraction" in str(err.value)


def test_dem_deep_overlap_detected():
    r = SCENE.disk_radius
    with pytest.raises(SimulationError, match="overlap"):
        _run("dem", _state([[0.0, 0.0], [1.2 * r, 0.0]]), steps=2)


# ---- the stress classifier itself -----------------------------------------------------------------------


def test_stress_classifier_on_known_cases():
    from studies import stress

    sc = Scene(n=2, amplitude=0.0)
    init = {"pos": np.array([[-0.65, 0.0], [0.65, 0.0]]), "vel": np.array([[5.0, 0.0], [-5.0, 0.0]])}
    (ok,) = stress.run_batch("dem", [sc], DemConfig(), periods=0.05, seeds=[0], initial=[init])
    cls, reason, ov, ratio = stress.stability_class(ok, undriven=True)
    assert cls == "ok" and ratio <= 1.0 + 1e-9 and 0 < ov < stress.OVERLAP_INACCURATE
    err = SimulationError("non-finite state (NaN/inf)", disk=1, time=0.1)
    assert stress.stability_class(err)[0] == "unstable"
    # energy growth without driving: fake it by scaling the velocities of a copy up over time
    grown = ok.slice()
    object.__setattr__(grown, "vel", ok.vel * np.linspace(1, 2, ok.n_frames)[:, None, None])
    assert stress.stability_class(grown, undriven=True)[1].startswith("undriven kinetic energy grew")


def test_stress_impact_accuracy_matches_known_errors():
    """At t_c/dt = 20 Verlet's restitution error is 0.6-0.9 % (bench table); Gear-5's is far smaller."""
    from studies import engines, stress

    y = Scene().stiffness
    tc = Scene(n=2).contact_time("disk")
    dem = engines.get("dem")
    v = dem.impacts(DemConfig(integrator="verlet", dt=tc / 20), y)
    g = dem.impacts(DemConfig(integrator="gear5", dt=tc / 20), y)
    assert 1e-3 < v["e_disk_err"] < stress.ACCURACY_THRESHOLD
    assert g["e_disk_err"] < v["e_disk_err"] / 10


# ---- margins the stress study asks for (studies/results/stress/README.md) ---------------------------------------


def test_dem_guard_refuses_the_measured_multi_contact_blow_up():
    with pytest.raises(StabilityError):
        DemConfig(dt=5.56e-5).validate(Scene(n=37, stiffness=8e8))


def test_pymunk_refuses_initial_speeds_past_the_travel_limit():
    with pytest.raises(StabilityError):
        _run("pymunk", _state([[3.0, 0.0], [-1.5, 0.0]], [[1e3, 0.0], [0.0, 0.0]]), steps=40)

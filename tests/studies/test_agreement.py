"""Agreement between the two contact models where the physics must agree (issue 5).

Tolerances come from measured spread, not from convenience:
* binary impacts are deterministic; pymunk's restitution is configured to the soft model's e and
  measured within 2 % of it (tests/pymunk/test_pymunk_contacts.py), so outcomes must agree within 3 %;
* the swirled runs are chaotic, so engines are compared by seed means with a z-test: the difference
  must lie within 4 combined standard errors (seed-to-seed spread), a bound a real model difference of
  the size seen in the study (e.g. N = 6, below) would break.

N = 6 is left out on purpose: it sits at the edge of the locked state (N <= 5, the whole cluster carried
round at the drive's 15.7 rad/s) and is bistable in both engines (seed-to-seed spread of f about
1 rad/s in the --full study), so a few short runs cannot compare the engines there.
"""

import math

import numpy as np
import pytest

from reference_dem import Scene
from reference_dem import observables as obs
from reference_dem.dem.config import DemConfig
from studies import engines
from swirl_pymunk.config import PymunkConfig
from tests.helpers import locked_single_disk


def _simulate(engine, scene, cfg=None, **kw):
    """One system on ``engine`` through the registry (its default config unless ``cfg``)."""
    e = engines.get(engine)
    return e.simulate_one(scene, cfg or e.default_config(), **kw)


def _fine_dem(scene, **changes):
    """The soft model itself, not its discretisation: t_c/dt = 200 (restitution error < 1e-3)."""
    return DemConfig(dt=min(scene.contact_time_disk, scene.contact_time_wall) / 200, **changes)


def _run(engine, scene, pos, vel, spin=None, duration=0.02, cfg=None):
    initial = {"pos": np.asarray(pos, float), "vel": np.asarray(vel, float)}
    if spin is not None:
        initial["spin"] = np.asarray(spin, float)
    return _simulate(engine, scene, cfg, periods=duration / scene.period, settle=0.0, initial=initial, sample_every=1)


@pytest.mark.parametrize("kind", ["disk", "wall"])
def test_head_on_restitution_agrees(kind):
    scene = Scene(n=2 if kind == "disk" else 1, amplitude=0.0, dish_radius=20.0, mu_disk=0.0, mu_wall=0.0)
    r = scene.disk_radius
    if kind == "disk":
        pos, vel = [[-r - 0.05, 0.0], [r + 0.05, 0.0]], [[10.0, 0.0], [-10.0, 0.0]]
    else:
        pos, vel = [[20.0 - r - 0.05, 0.0]], [[10.0, 0.0]]
    e = {}
    fine = {"dem": _fine_dem}  # the soft model itself, not its discretisation; others at their defaults
    for engine in engines.names():
        cfg = fine[engine](scene) if engine in fine else None
        v = _run(engine, scene, pos, vel, cfg=cfg).vel[-1]
        e[engine] = (v[1, 0] - v[0, 0]) / 20.0 if kind == "disk" else -v[0, 0] / 10.0
    assert e["pymunk"] == pytest.approx(e["dem"], rel=0.03)


def _wall_impact(engine, scene, v_n, v_t, cfg=None):
    """Normal and tangential impulse per mass [cm/s] and outgoing spin [rad/s] of a disk hitting the wall.

    The tangential impulse is read off the spin (only friction exerts a torque: J_t = I spin / r), the
    normal one from the rest of the velocity change, so no wall normal has to be guessed (pymunk's wall
    is a polygon whose facets tilt by up to pi/M against the radial direction).
    """
    r = scene.disk_radius
    traj = _run(engine, scene, [[scene.dish_radius - r - 0.02, 0.0]], [[v_n, v_t]], spin=[0.0], cfg=cfg)
    dv = traj.vel[-1, 0] - np.array([v_n, v_t])
    spin = traj.spin[-1, 0]
    j_t = abs(spin) * scene.inertia / (scene.mass * r)
    j_n = math.sqrt(max(dv @ dv - j_t**2, 0.0))
    return j_n, j_t, spin


def test_sliding_wall_impact_coulomb_and_spin_agree():
    # Tangential/normal ratio 4 > (1 + 1/k) mu (1 + e) = 2.34: the contact slides throughout, so the
    # friction impulse is mu times the normal impulse (Coulomb) in both engines -- for the soft model with
    # the attraction clipped, where |F_N| = F_N (see the finding below). The spin sense opposes the slip.
    scene = Scene(n=1, amplitude=0.0, dish_radius=20.0, mu_wall=0.5)
    out = {
        "pymunk": _wall_impact("pymunk", scene, 10.0, 40.0),
        "dem": _wall_impact("dem", scene, 10.0, 40.0, cfg=_fine_dem(scene, clip_attraction=True)),
    }
    for engine, (j_n, j_t, spin) in out.items():
        assert j_t / j_n == pytest.approx(0.5, rel=0.03), engine
        assert spin < 0, engine  # a disk sliding counterclockwise along the wall is spun clockwise


def test_paper_law_as_written_gives_extra_friction_impulse():
    """Finding (README): with the unclipped law, mu |F_N| also acts during the attractive tail, so the
    sliding friction impulse exceeds mu times the net normal impulse by a few per cent."""
    scene = Scene(n=1, amplitude=0.0, dish_radius=20.0, mu_wall=0.5)
    j_n, j_t, _ = _wall_impact("dem", scene, 10.0, 40.0, cfg=_fine_dem(scene))
    excess = j_t / j_n / 0.5 - 1
    assert 0.02 < excess < 0.10


def _single_disk_rotation(engine, scene, cfg=None):
    traj = _simulate(engine, scene, cfg, periods=10, settle=2, initial=locked_single_disk(scene))
    w = obs.block_average(obs.omega_dish_series(traj, wall_only=False), traj.t, min_block_s=scene.period)
    return w, obs.phase_lag(traj)


@pytest.mark.parametrize("sense", [1, -1])
def test_single_disk_same_rotation_and_phase_lag(sense):
    # Measured (studies/results, README): pymunk's polygonal wall acts as a rolling resistance that makes
    # the disk trail the force by about 4/M rad (M wall segments): 0.088 at M = 48, 0.040 at 96, 0.013 at
    # 384. With M = 384 the facet effect is below 0.02 rad, and that is the tolerance used here.
    scene = Scene(n=1, sense=sense)
    w_dem, lag_dem = _single_disk_rotation("dem", scene)
    w_pm, lag_pm = _single_disk_rotation("pymunk", scene, PymunkConfig(wall_segments=384))
    assert w_dem.value == pytest.approx(sense * scene.omega, rel=1e-4)
    assert w_pm.value == pytest.approx(w_dem.value, abs=4 * w_pm.err + 1e-3 * scene.omega)
    assert abs(lag_dem.value) < 1e-3
    assert abs(lag_pm.value - lag_dem.value) < 0.02


def test_polygon_wall_lag_shrinks_with_segments():
    """Finding: the trailing angle of a rolling disk in pymunk is a facet artefact, ~1/M."""
    scene = Scene(n=1)
    lags = [_single_disk_rotation("pymunk", scene, PymunkConfig(wall_segments=m))[1].value for m in (48, 192)]
    assert lags[0] > 2.5 * lags[1] > 0


def test_few_disks_cluster_and_wall_rotation_agree():
    # N = 10, three seeds, 8 measured periods: seed means compared with a 4-sigma z-test, sigma from the
    # seed-to-seed spread (measured: Omega_L 5.8 +- 0.2 and 6.1 +- 0.1 rad/s; wall layer 7.9 and 8.0 rad/s).
    scenes = [Scene(n=10)] * 3
    seeds = [0, 1, 2]
    dem = engines.get("dem").simulate(scenes, DemConfig(), periods=8, settle=4, seeds=seeds)
    pm = engines.get("pymunk").simulate(scenes, PymunkConfig(), periods=8, settle=4, seeds=seeds)
    for name, fn in (("omega_l", obs.omega_l), ("omega_wall", obs.omega_wall)):
        a = np.array([fn(t).value for t in dem])
        b = np.array([fn(t).value for t in pm])
        sigma = math.hypot(a.std(ddof=1) / math.sqrt(3), b.std(ddof=1) / math.sqrt(3))
        assert a.mean() > 0 and b.mean() > 0, name  # rotation regime: co-rotating with the swirl
        assert abs(a.mean() - b.mean()) < 4 * sigma + 0.05 * abs(a.mean()), (name, a, b)


# ---- Cundall-Strack (dem-spring) against the paper's law (dem), issue 12 ---------------------------------
# Measured first (seed spread of short runs, and the --full study's 50-period runs, 4 seeds each):
#   N = 10, 20 + 5 periods, seeds 0-5:  Omega_L 6.06 +- 0.16 (dem) vs 4.66 +- 0.24 (dem-spring) rad/s,
#           wall layer 7.94 +- 0.12 vs 7.39 +- 0.08, f 7.12 +- 0.26 vs 5.39 +- 0.34 (12 seeds: the same gaps);
#           --full: dem-spring - dem = -1.24 +- 0.16 (Omega_L), -0.59 +- 0.08 (wall), -1.61 +- 0.25 (f),
#           7, 7 and 6.5 sigma. The two laws truly differ here: the tangential spring lets contacts stick, and
#           the few-disk cluster co-rotates ~20 % slower (a real model difference, not noise), so this test
#           checks the sign and the size of that difference, not an agreement.
#   N = 37, 8 + 4 periods, seeds 0-3:  Omega_L -0.91 +- 0.09 vs -0.74 +- 0.09, wall -0.29 +- 0.02 vs
#           -0.23 +- 0.02, f -0.72 +- 0.02 vs -0.67 +- 0.05; --full: Omega_L and the wall layer agree (-0.2 and
#           0.3 sigma), |f| is 0.054 +- 0.013 rad/s (8 %) smaller with the spring (4 sigma over 50 periods),
#           a gap the short runs here cannot resolve (their sigma ~0.06 rad/s).
#: dem-spring minus dem in the --full study (studies/results/full/runs.csv, N = 10, 4 seeds, 50 periods).
SPRING_GAP_N10 = {"omega_l": -1.24, "omega_wall": -0.59, "f": -1.61}
OBSERVABLES = (("omega_l", obs.omega_l), ("omega_wall", obs.omega_wall), ("f", obs.f))


def _seed_values(n, periods, settle, seeds):
    """Per law: {observable: array of per-seed values [rad/s], shape (seeds,)} at the paper's scene."""
    out = {}
    for name in ("dem", "dem-spring"):
        e = engines.get(name)
        trajs = e.simulate([Scene(n=n)] * len(seeds), e.default_config(), periods=periods, settle=settle,
                           seeds=seeds)
        out[name] = {key: np.array([fn(t).value for t in trajs]) for key, fn in OBSERVABLES}
    return out


def _gap(a, b):
    """b - a of the seed means and its standard error from the seed-to-seed spread of both."""
    return b.mean() - a.mean(), math.hypot(a.std(ddof=1) / math.sqrt(a.size), b.std(ddof=1) / math.sqrt(b.size))


def test_spring_law_few_disks_co_rotate_slower():
    # N = 10, six seeds, 20 measured periods. Both laws are in the rotation regime (every seed co-rotates);
    # the spring law is slower by more than 2 sigma, and its gap lies within 4 sigma of the --full study's.
    # Measured margins: the gaps are 4.8 (Omega_L), 3.8 (wall) and 4.0 (f) sigma below zero, and within
    # 0.6 sigma of the --full gaps.
    v = _seed_values(10, periods=20, settle=5, seeds=list(range(6)))
    for key, _ in OBSERVABLES:
        a, b = v["dem"][key], v["dem-spring"][key]
        assert (a > 0).all() and (b > 0).all(), (key, a, b)
        d, sigma = _gap(a, b)
        assert d + 2 * sigma < 0, (key, d, sigma)
        assert abs(d - SPRING_GAP_N10[key]) < 4 * sigma, (key, d, sigma)


@pytest.mark.slow
def test_spring_law_reptation_counter_rotates_alike():
    # N = 37, four seeds, 8 measured periods after the CLI's default 10-period settle: both laws counter-rotate
    # (seed means below zero by more than 4 standard errors), and their seed means agree in a 4-sigma z-test
    # (measured: 1.4, 0.2, 0.8 sigma for Omega_L, wall layer, f; the spring law's means lie 7.6, 9.1, 21
    # standard errors below zero). A 4-period settle is too short for the spring law with the field's Coulomb
    # rule: one seed's wall layer still turns at +0.004 rad/s, while the --full study (15-period settle) has
    # every N = 37 seed's wall layer at -0.17..-0.25 rad/s.
    v = _seed_values(37, periods=8, settle=10, seeds=list(range(4)))
    for key, _ in OBSERVABLES:
        a, b = v["dem"][key], v["dem-spring"][key]
        for law in (a, b):
            assert law.mean() + 4 * law.std(ddof=1) / math.sqrt(law.size) < 0, (key, a, b)
        d, sigma = _gap(a, b)
        assert abs(d) < 4 * sigma, (key, a, b)

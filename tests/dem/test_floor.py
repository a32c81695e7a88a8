"""The soft engine on a floor (DemConfig(floor=True), reference_dem.dem.floor) against closed forms. CGS units.

Lone spheres (solid, I = 2/5 m R^2, k = 2/5) on the floor: (a) a sphere sliding without spin on a static floor
decelerates at mu g and ends rolling at 5/7 of its start speed; (b) on the swirled floor a sphere rolls at 2/7 of
the floor's velocity when mu_floor >= (2/7) A w^2 / g and slides below it; (c) resting spheres are stable at
the study dt; (d) the frictionless floor is the planar engine with I = 2/5; (e) the sds rolling resistance
decelerates a rolling sphere at (5/7) mu_roll g. Tolerances are said where they are set, with why.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from reference_dem import Scene
from reference_dem.dem import DemConfig, simulate
from reference_dem.dem.floor import GRAVITY
from reference_dem.placement import initial_state
from reference_dem.trajectory import Trajectory
from tests.helpers import assert_floor_fields_survive_a_file, assert_slides_at_the_coulomb_cap

G = GRAVITY
K = 0.4  # I / (m R^2) of a solid sphere
STATIC = Scene(n=1, inertia_factor=K, amplitude=0.0)  # a dish at rest, centred on the origin
LAWS = ("viscous", "spring")


def floor(**kw) -> DemConfig:
    return DemConfig(floor=True, backend="numpy", **kw)


def lone(config: DemConfig, scene: Scene, periods: float, vel=(0.0, 0.0), pos=None, **extra) -> Trajectory:
    start = {"pos": [list(scene.dish_position(0.0)) if pos is None else pos], "vel": [list(vel)], **extra}
    return simulate(scene, config, periods=periods, sample_every=4, initial=start)


# ---- (a) sliding to rolling on a static floor ---------------------------------------------------------------
@pytest.mark.parametrize("law", LAWS)
def test_sliding_sphere_decelerates_at_mu_g_and_rolls_at_five_sevenths(law):
    """While it slides the floor's Coulomb cap holds (mu m g, since the sphere starts at its resting height,
    F_N = m g exactly): v falls at mu g to round-off (Verlet is exact for a constant force; 1e-9). Whatever the
    law does at the switch, m R v + I w_y is conserved (the friction's torque about the contact line is zero,
    and the model's force and torque come from one F_T), so the end state is v = 5/7 v0 to round-off (1e-9)."""
    mu, v0, r = 0.3, 20.0, STATIC.disk_radius
    tr = lone(floor(mu_floor=mu, tangential=law), STATIC, 0.125, vel=(v0, 0.0))
    v, w_y = tr.vel[:, 0, 0], tr.spin_xyz[:, 0, 1]
    t_switch = 2 * v0 / (7 * mu * G)  # slip v - R w_y falls at (1 + 1/k) mu g = 7/2 mu g
    sliding = (tr.t > 0.1 * t_switch) & (tr.t < 0.9 * t_switch)
    decel = -np.polyfit(tr.t[sliding], v[sliding], 1)[0]
    assert decel == pytest.approx(mu * G, rel=1e-9)
    assert v[-1] == pytest.approx(5 / 7 * v0, rel=1e-9)
    assert abs(v[-1] - r * w_y[-1]) < 1e-6  # rolls (the spring law: its stick's elastic slip has died out)
    assert np.all(tr.spin_xyz[:, 0, [0, 2]] == 0) and np.all(tr.vel[:, 0, 1] == 0)  # a straight line
    assert tr.info["floor"]["max_hop"] == 0.0


# ---- (b) the swirled floor -------------------------------------------------------------------------------
SWIRLED = Scene(n=1, inertia_factor=K)
THRESHOLD = K / (1 + K) * SWIRLED.amplitude * SWIRLED.omega**2 / G  # 0.0913


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("mu", [0.1, 0.2])
def test_sphere_on_swirled_floor_rolls_at_two_sevenths_above_threshold(law, mu):
    """Started at rest at the dish centre (m R v + I w = 0 throughout), once rolling v = (k / (1 + k)) V_d. The
    viscous law rolls with the creep its finite gamma_T needs: the linear closed form is
    v = (2/7) V_d / (1 + i w / Gamma), Gamma = gamma_T (1 + 1/k) (|v/V_d - 2/7| = 4.3e-4 at the paper's gamma_T;
    checked to 1e-6 of A w); the spring law's stick creeps only by its elastic rate w F / k_t (1.5e-5 A w)."""
    assert mu > THRESHOLD
    tr = lone(floor(mu_floor=mu, tangential=law), SWIRLED, 1.0)
    last = tr.t > 0.5 * SWIRLED.period  # rolling from 0.18 s at mu = 0.1
    aw = SWIRLED.amplitude * SWIRLED.omega
    v, vd = tr.vel[last, 0], tr.dish_vel[last]
    assert np.abs(v - 2 / 7 * vd).max() < (1e-3 if law == "viscous" else 3e-5) * aw
    if law == "viscous":
        big = SWIRLED.gamma_t * (1 + 1 / K)
        c = (2 / 7) / (1 + 1j * SWIRLED.omega / big)
        want = (vd[:, 0] + 1j * vd[:, 1]) * c
        assert np.abs(v[:, 0] + 1j * v[:, 1] - want).max() < 1e-6 * aw
    rel = np.linalg.norm(tr.pos[:, 0] - tr.dish_pos, axis=1)
    assert rel.max() < SWIRLED.dish_radius - SWIRLED.disk_radius  # never at the wall: the floor alone


@pytest.mark.parametrize("law", LAWS)
def test_sphere_on_swirled_floor_slides_below_threshold(law):
    """At mu_floor = 0.08 < 0.0913 the contact point keeps slipping (cm/s, against 1e-3 above) and the floor's
    force is the Coulomb cap: |dv/dt| = mu g (finite differences of the 4-step frames: 2e-3 relative)."""
    mu = 0.08
    assert mu < THRESHOLD
    assert_slides_at_the_coulomb_cap(lone(floor(mu_floor=mu, tangential=law), SWIRLED, 1.0), mu, G)


# ---- (c) resting spheres -------------------------------------------------------------------------------
def test_spheres_dropped_onto_the_floor_rest_at_mg_over_k_without_bounce():
    """Ten spheres set down touching (z = R) on a static floor at the study dt (5e-5 s): each sinks to m g / k_f
    (1e-6), overshoots by at most the floor's restitution (1.5e-3 at damping ratio 0.9; 2e-3 allowed), then
    does not move (jitter < 1e-9 of the penetration) and never rises above its resting height again."""
    sc = Scene(n=10, inertia_factor=K, amplitude=0.0)
    pos, _ = initial_state(sc, 3)
    cfg = floor(mu_floor=0.3)
    tr = simulate(sc, cfg, periods=0.25, sample_every=20, initial={"pos": pos, "vel": np.zeros((10, 2)),
                                                                    "z": np.full(10, sc.disk_radius)})
    rest = sc.mass * G / cfg.floor_stiffness
    assert tr.info["floor"]["resting_penetration"] == pytest.approx(rest, rel=1e-12)
    assert rest / sc.disk_radius < 1e-3
    pen = sc.disk_radius - tr.z
    settled = tr.t > 0.02  # 40 decay times of the floor's damping (zeta w_f = 2e3 1/s)
    assert np.abs(pen[settled] / rest - 1).max() < 1e-6
    assert pen[settled].std() < 1e-9 * rest
    assert tr.info["floor"]["max_floor_penetration"] < rest * (1 + 2e-3)
    assert tr.info["floor"]["airborne_fraction"] == 0.0  # z >= R never again after t = 0 (the start touches)
    assert np.abs(tr.vel).max() == 0.0


@pytest.mark.parametrize("mu", [0.1, 0.5])
def test_swirled_pack_reports_hops_and_penetration(mu):
    """N = 10 at the study dt, one period from rest: the run's record says the largest hop and the deepest floor
    penetration over every step (not only the frames), both small: hops < 0.05 R, penetration < 10 m g / k_f
    (a hop's landing)."""
    sc = Scene(n=10, inertia_factor=K)
    tr = simulate(sc, floor(mu_floor=mu), periods=1.0, seed=1)
    rec = tr.info["floor"]
    z_rest = sc.disk_radius - rec["resting_penetration"]
    assert rec["max_hop"] >= (tr.z - z_rest).max() and rec["max_hop"] < 0.05 * sc.disk_radius
    assert rec["max_floor_penetration"] >= (sc.disk_radius - tr.z).max()
    assert rec["max_floor_penetration"] < 10 * rec["resting_penetration"]


# ---- (d) the frictionless floor is the planar engine ----------------------------------------------------
@pytest.mark.parametrize("law", LAWS)
def test_frictionless_floor_is_the_planar_engine_with_sphere_inertia(law):
    """mu_floor = 0: every contact normal stays horizontal (all spheres rest at one height), so the motion is
    the planar engine's with I = 2/5 m R^2: 0.4 periods at N = 10 agree to round-off grown by the dynamics
    (1e-9 cm, 1e-6 cm/s; measured <= 6e-12 cm: the pack's collisions amplify a difference ~10x every 0.025 s,
    so by one period the two runs' last digits have grown to 1e-5 cm, which is why (d)'s statistics are
    the slow test below), the spin vector stays along z, nothing hops."""
    sc = Scene(n=10, inertia_factor=K)
    flat = simulate(sc, DemConfig(backend="numpy", tangential=law), periods=0.4, seed=4)
    tr = simulate(sc, floor(tangential=law), periods=0.4, seed=4)
    assert np.abs(tr.pos - flat.pos).max() < 1e-9
    assert np.abs(tr.vel - flat.vel).max() < 1e-6
    assert np.abs(tr.spin - flat.spin).max() < 1e-6
    assert np.abs(tr.spin_xyz[..., :2]).max() < 1e-9
    assert tr.info["floor"]["max_hop"] < 1e-12


@pytest.mark.slow
@pytest.mark.parametrize("n", [10, 37])
def test_frictionless_floor_f_per_n_agrees_with_planar(n):
    """f per N of 3 seeds (1 settling + 4 recorded periods each, batched): floor and planar agree within
    3 combined standard errors of the seed means."""
    sc = [Scene(n=n, inertia_factor=K)] * 3
    seeds = [11, 12, 13]

    def f(config):
        return np.array([t.info["summary"]["f"] for t in simulate(sc, config, periods=4, settle=1, seed=seeds,
                                                                  keep_frames=1)])

    a, b = f(DemConfig(backend="numpy")), f(floor())
    err = math.hypot(a.std(ddof=1), b.std(ddof=1)) / math.sqrt(3)
    assert abs(a.mean() - b.mean()) <= 3 * err + 1e-3


# ---- (e) rolling resistance -----------------------------------------------------------------------------
@pytest.mark.parametrize("law", LAWS)
def test_sds_rolling_resistance_decelerates_at_five_sevenths_mu_roll_g(law):
    """A sphere rolling (v0, w_y = v0 / R) on a static floor with the sds model: once its rolling spring has
    loaded (1 / omega_r ~ 0.5 ms), the slider holds the torque at mu_roll R m g, so v falls at
    mu_roll g / (1 + k) = (5/7) mu_roll g (1e-9: the slider's cap is exact; measured 1e-14) along a line that
    reaches 0 at the closed form's t = 7 v0 / (5 mu_roll g) (within 0.5 ms: the viscous floor contact's creep
    while the torque sets in shifts it by 0.1 ms); it stops there (within 2 ms: the spring takes over the
    last mm/s) and then rests (|v| < 1e-6 cm/s, measured 1e-13: the spring holds it, no chatter)."""
    mu_r, v0, r = 0.02, 4.0, STATIC.disk_radius
    cfg = floor(mu_floor=0.5, tangential=law, floor_rolling="sds", mu_roll=mu_r)
    tr = lone(cfg, STATIC, 1.0, vel=(v0, 0.0), spin_xyz=[[0.0, v0 / r, 0.0]])
    v = tr.vel[:, 0, 0]
    t_stop = 7 * v0 / (5 * mu_r * G)
    rolling = (tr.t > 0.05 * t_stop) & (tr.t < 0.9 * t_stop)
    slope, v_at_0 = np.polyfit(tr.t[rolling], v[rolling], 1)
    assert -slope == pytest.approx(5 / 7 * mu_r * G, rel=1e-9)
    assert abs(-v_at_0 / slope - t_stop) < 5e-4
    assert abs(tr.t[np.argmax(v < 1e-3)] - t_stop) < 2e-3
    assert np.abs(tr.vel[tr.t > t_stop + 0.05]).max() < 1e-6
    assert np.abs(tr.spin_xyz[tr.t > t_stop + 0.05]).max() < 1e-6 / r


def test_no_rolling_resistance_by_default():
    tr = lone(floor(mu_floor=0.5), STATIC, 0.25, vel=(5.0, 0.0), spin_xyz=[[0.0, 5.0 / STATIC.disk_radius, 0.0]])
    assert tr.vel[-1, 0, 0] == pytest.approx(5.0, rel=1e-12)


# ---- configuration, labels, records -----------------------------------------------------------------------
def test_planar_config_unchanged_and_old_dicts_load():
    cfg = DemConfig()
    assert cfg.floor is False and cfg.mu_floor == 0.0
    new = ("floor", "mu_floor", "floor_stiffness", "floor_damping_ratio", "floor_rolling", "mu_roll",
           "roll_stiffness_ratio", "roll_damping_ratio")
    old = {k: v for k, v in cfg.to_dict().items() if k not in new}
    assert DemConfig.from_dict(old) == cfg


@pytest.mark.parametrize(("kw", "field"), [
    ({"mu_floor": -0.1}, "mu_floor"), ({"floor_stiffness": 0.0}, "floor_stiffness"),
    ({"floor_damping_ratio": -1.0}, "floor_damping_ratio"), ({"floor_rolling": "cdt"}, "floor_rolling"),
    ({"floor_rolling": "sds"}, "mu_roll"), ({"floor": 1}, "floor"),
    ({"tangential": "spring", "tangential_coulomb": "spring_only"}, "tangential_coulomb"),
    ({"floor_rolling": "sds", "mu_roll": 0.1, "integrator": "gear5"}, "floor_rolling"),
])
def test_bad_floor_settings_are_one_line_errors(kw, field):
    with pytest.raises(ValueError, match=f"DemConfig.{field}") as exc:
        DemConfig(**{"floor": True, **kw})
    assert "\n" not in str(exc.value)


def test_floor_backend_is_recorded_and_gear5_stays_on_numpy():
    with pytest.raises(ValueError, match="integrator='gear5'"):
        DemConfig(floor=True, backend="numba", integrator="gear5", dt=1e-5)
    tr = simulate(STATIC, DemConfig(floor=True, backend="numpy"), periods=0.05, sample_every=10)
    assert tr.info["backend"] == "numpy" and tr.config["floor"] is True and tr.engine == "dem"


def test_floor_stability_limits_are_guarded():
    rep = floor(floor_stiffness=8e9).stability(STATIC)
    assert rep["binding_limit"] == "floor_normal" and not rep["stable"]
    assert rep["floor"]["resting_penetration"] == pytest.approx(STATIC.mass * G / 8e9)


def test_trajectory_keeps_z_and_spin_vector_through_a_file(tmp_path):
    tr = lone(floor(mu_floor=0.3), STATIC, 0.05, vel=(5.0, 0.0))
    back = assert_floor_fields_survive_a_file(tr, tmp_path)
    assert back.slice(1, 3).z.shape == (2, 1)
    flat = simulate(STATIC, DemConfig(backend="numpy"), periods=0.05, sample_every=10)
    assert flat.z is None and flat.spin_xyz is None and "floor" not in flat.info


def test_disk_inertia_on_the_floor_is_run_with_a_warning():
    with pytest.warns(RuntimeWarning, match=r"inertia_factor=0.5: a solid sphere has 0.4"):
        tr = simulate(Scene(n=1, amplitude=0.0), floor(), periods=0.05, sample_every=10)
    assert tr.scene.inertia_factor == 0.5


def test_resume_of_a_planar_folder_with_the_floor_is_refused(tmp_path, capsys):
    """The committed study's dem rows ran planar before the floor fields existed: resuming its folder with
    floor=True is a changed setting (refused in one line), not a newly recorded one run into the same table."""
    import shutil
    from pathlib import Path

    from studies.cli import main

    results = Path(__file__).resolve().parents[2] / "studies" / "results" / "full"
    out = tmp_path / "full"
    out.mkdir()
    for name in ("runs.csv", "settings.json", "provenance.json"):
        shutil.copy(results / name, out / name)
    assert main(["study", "reversal", "--full", "--engines", "dem", "--set-dem", "floor=true", "--jobs", "1",
                 "--out", str(out)]) == 2
    lines = [line for line in capsys.readouterr().err.strip().splitlines() if not line.startswith("note: ")]
    assert len(lines) == 1 and "engines.dem.floor: stored False, now True" in lines[0]
    stored = DemConfig.upgrade_dict({"dt": 5e-5})
    assert stored["floor"] is False and stored["mu_floor"] == 0.0


@pytest.mark.parametrize("law", LAWS)
def test_floor_batch_is_alone_and_rebuilds_keep_the_spring_history(law):
    """A floor system in a batch is the same run as alone, bit for bit (its own rows, summed in the same order),
    and a 13x more frequent neighbour rebuild (skin 0.01 cm) changes nothing: the 3-D tangential springs follow
    their pairs through every rebuild."""
    sc = Scene(n=8, inertia_factor=K)
    cfg = floor(mu_floor=0.3, tangential=law)
    both = simulate([sc, Scene(n=5, inertia_factor=K, mu_wall=0.2)], cfg, periods=0.2, seed=[1, 2])
    alone = simulate(sc, cfg, periods=0.2, seed=1)
    rebuilt = simulate(sc, cfg.replace(skin=0.01), periods=0.2, seed=1)
    assert rebuilt.info["neighbour_builds"] > 10 * alone.info["neighbour_builds"]
    for tr in (both[0], rebuilt):
        for name in ("pos", "vel", "spin", "z", "spin_xyz"):
            np.testing.assert_array_equal(getattr(tr, name), getattr(alone, name))
    assert both[0].info["floor"] == alone.info["floor"]


def test_gear5_on_the_floor_slides_to_five_sevenths():
    """Gear-5 runs the floor too (viscous law; dt = 1e-5 s, inside its tangential limit): (a)'s closed forms."""
    mu, v0 = 0.3, 20.0
    tr = lone(floor(mu_floor=mu, integrator="gear5", dt=1e-5), STATIC, 0.125, vel=(v0, 0.0))
    t_switch = 2 * v0 / (7 * mu * G)
    sliding = (tr.t > 0.1 * t_switch) & (tr.t < 0.9 * t_switch)
    assert -np.polyfit(tr.t[sliding], tr.vel[sliding, 0, 0], 1)[0] == pytest.approx(mu * G, rel=1e-9)
    assert tr.vel[-1, 0, 0] == pytest.approx(5 / 7 * v0, rel=1e-9)


def test_contact_model_label_names_the_floor():
    """A results row's contact_model (and swirl run's header) says the run was on a floor, with its settings,
    for both entries; a planar run's label is what it was."""
    from studies import engines

    for name in ("dem", "dem-spring"):
        entry = engines.get(name)
        assert entry.describe_contact(entry.make_config()) == entry.contact_model
        text = entry.describe_contact(entry.make_config({"floor": "true", "mu_floor": "0.3"}))
        assert text.startswith(entry.contact_model) and "floor = True" in text and "mu_floor = 0.3" in text

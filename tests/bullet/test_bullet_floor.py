"""Bullet on the floor (BulletConfig(floor=True), swirl_bullet.floor) against closed forms. CGS units.

Solid spheres (I = 2/5 m R^2, k = 2/5), as tests/dem/test_floor.py proves the soft engine: (a) a sphere sliding
without spin on a static floor decelerates at mu g and ends rolling at 5/7 of its start speed; (b) on the
swirled floor it rolls at 2/7 of the floor's velocity when mu_floor >= (2/7) A w^2 / g and slides below;
(c) resting spheres are stable at the default dt, and a run reports its hops and floor penetration; (d) with
mu_floor = 0 a collision is the planar mode's with I = 2/5; (e) Bullet's rolling friction decelerates a rolling
sphere at (5/7) mu_r g / R. Tolerances are said where they are set, with why.
"""

from __future__ import annotations

import numpy as np
import pytest

from reference_dem import Scene
from reference_dem.trajectory import Trajectory

pytest.importorskip("pybullet")

from swirl_bullet import BulletConfig, simulate  # noqa: E402
from swirl_bullet.floor import GRAVITY, RESTING_PENETRATION  # noqa: E402
from tests.helpers import assert_floor_fields_survive_a_file, assert_slides_at_the_coulomb_cap  # noqa: E402

G = GRAVITY
K = 0.4
STATIC = Scene(n=1, inertia_factor=K, amplitude=0.0)  # a dish at rest, centred on the origin
SWIRLED = Scene(n=1, inertia_factor=K)
THRESHOLD = K / (1 + K) * SWIRLED.amplitude * SWIRLED.omega**2 / G  # 0.0913


def floor(**kw) -> BulletConfig:
    return BulletConfig(floor=True, **kw)


def lone(config: BulletConfig, scene: Scene, periods: float, vel=(0.0, 0.0), **extra) -> Trajectory:
    start = {"pos": [list(scene.dish_position(0.0))], "vel": [list(vel)], **extra}
    return simulate(scene, config, periods=periods, sample_every=4, initial=start)


# ---- (a) sliding to rolling on a static floor ---------------------------------------------------------------
def test_sliding_sphere_decelerates_at_mu_g_and_rolls_at_five_sevenths():
    """While it slides the friction impulse is the Coulomb cap mu m g dt a step (the resting normal impulse is
    m g dt exactly): v falls at mu g (1e-9; measured 2e-14). The friction impulse conserves m R v + I w_y (its
    torque about the contact line is zero; measured to 1.1e-8, as Bullet puts the contact point 1e-5 cm inside the
    sphere and stops iterating at pybullet's residual 1e-7: 1e-7 allowed), so the end state is 5/7 v0 (1e-6)."""
    mu, v0, r = 0.3, 20.0, STATIC.disk_radius
    tr = lone(floor(mu_floor=mu), STATIC, 0.125, vel=(v0, 0.0))
    v, w_y = tr.vel[:, 0, 0], tr.spin_xyz[:, 0, 1]
    t_switch = 2 * v0 / (7 * mu * G)
    sliding = (tr.t > 0.1 * t_switch) & (tr.t < 0.9 * t_switch)
    assert -np.polyfit(tr.t[sliding], v[sliding], 1)[0] == pytest.approx(mu * G, rel=1e-9)
    momentum = STATIC.mass * r * v + STATIC.inertia * w_y  # about the contact line
    assert np.abs(momentum / (STATIC.mass * r * v0) - 1).max() < 1e-7
    assert v[-1] == pytest.approx(5 / 7 * v0, rel=1e-6)
    assert abs(v[-1] - r * w_y[-1]) < 1e-5
    assert np.all(tr.spin_xyz[:, 0, [0, 2]] == 0) and np.all(tr.vel[:, 0, 1] == 0)  # a straight line
    assert tr.info["floor"]["max_hop"] <= 0.0


# ---- (b) the swirled floor -------------------------------------------------------------------------------
@pytest.mark.parametrize("mu", [0.1, 0.2])
def test_sphere_on_swirled_floor_rolls_at_two_sevenths_above_threshold(mu):
    """Started at rest at the dish centre, once rolling v = (k / (1 + k)) V with V the floor's velocity. The
    floor moves in the dish frame's discrete form: a frame's lab velocity is the dish-frame one plus the chord
    velocity u over the step before (symplectic Euler's half-step velocity), so v = (2/7) u exactly (1e-5 of
    A w; measured 2.5e-6) and (2/7) V_d(t) to the half step's (2/7) (w dt / 2) A w = 4.5e-4 A w (1e-3)."""
    assert mu > THRESHOLD
    cfg = floor(mu_floor=mu)
    tr = lone(cfg, SWIRLED, 1.0)
    last = tr.t > 0.5 * SWIRLED.period
    aw = SWIRLED.amplitude * SWIRLED.omega
    chord = (SWIRLED.dish_position(tr.t) - SWIRLED.dish_position(tr.t - cfg.dt)) / cfg.dt
    v = tr.vel[last, 0]
    assert np.abs(v - 2 / 7 * chord[last]).max() < 1e-5 * aw
    assert np.abs(v - 2 / 7 * tr.dish_vel[last]).max() < 1e-3 * aw
    rel = np.linalg.norm(tr.pos[:, 0] - tr.dish_pos, axis=1)
    assert rel.max() < SWIRLED.dish_radius - SWIRLED.disk_radius  # never at the wall: the floor alone
    assert np.abs(tr.z[1:, 0] - (SWIRLED.disk_radius - RESTING_PENETRATION)).max() < 1e-9  # after step 1


def test_sphere_on_swirled_floor_slides_below_threshold():
    """At mu_floor = 0.08 < 0.0913 the contact point keeps slipping (cm/s) and the floor's force is the Coulomb
    cap: |dv/dt| = mu g (finite differences of the 4-step frames: measured within 3e-5; 2e-3 allowed)."""
    mu = 0.08
    assert mu < THRESHOLD
    assert_slides_at_the_coulomb_cap(lone(floor(mu_floor=mu), SWIRLED, 1.0), mu, G)


# ---- (c) resting spheres, hops and penetration ---------------------------------------------------------------
def test_spheres_set_on_the_floor_rest_without_jitter():
    """Ten spheres set down touching (z = R) on a static floor at the default dt: each sinks in its first step to
    pybullet's contact slop (linearSlop = 1e-5 cm: the solver treats a contact that deep as touching, and
    nothing corrects positions) and then does not move: the depth is the slop to 1e-6, no jitter (1e-9 of it),
    no velocity, no sphere ever airborne, the run's record says so."""
    from reference_dem.placement import initial_state

    sc = Scene(n=10, inertia_factor=K, amplitude=0.0)
    pos, _ = initial_state(sc, 3)
    tr = simulate(sc, floor(mu_floor=0.3), periods=0.25, sample_every=20,
                  initial={"pos": pos, "vel": np.zeros((10, 2)), "z": np.full(10, sc.disk_radius)})
    pen = sc.disk_radius - tr.z[1:]
    assert np.abs(pen / RESTING_PENETRATION - 1).max() < 1e-6
    assert pen.std() < 1e-9 * RESTING_PENETRATION
    assert np.abs(tr.vel).max() < 1e-9 and np.abs(tr.spin_xyz).max() < 1e-9
    rec = tr.info["floor"]
    assert rec["airborne_fraction"] == 0.0 and rec["max_hop"] <= 0.0
    assert rec["max_floor_penetration"] == pytest.approx(RESTING_PENETRATION, rel=1e-6)


@pytest.mark.parametrize("mu", [0.1, 0.5])
def test_swirled_pack_reports_hops_and_penetration(mu):
    """N = 10 at the default dt, one period from the placement: the run's record holds the largest hop and the
    deepest penetration over every step (at least the frames'), both small (hops < 0.05 R, penetration < 0.01 R:
    a landing's v dt)."""
    sc = Scene(n=10, inertia_factor=K)
    tr = simulate(sc, floor(mu_floor=mu), periods=1.0, seed=1)
    rec, r = tr.info["floor"], sc.disk_radius
    assert rec["max_hop"] >= (tr.z - r).max() and rec["max_hop"] < 0.05 * r
    assert rec["max_floor_penetration"] >= (r - tr.z).max() and rec["max_floor_penetration"] < 0.01 * r
    assert 0.0 <= rec["airborne_fraction"] < 1.0


# ---- (d) the frictionless floor is the planar mode -----------------------------------------------------------
@pytest.mark.parametrize("case", ["pair", "wall"])
def test_frictionless_floor_collision_is_the_planar_modes(case):
    """mu_floor = 0, a static dish: an oblique collision with spin (two spheres, or one against the wall) leaves
    with the planar mode's velocities and spins (I = 2/5 m R^2 both; measured to 4.5e-9 cm/s at 40 cm/s, 1e-7
    allowed: the two solvers, rigid bodies and multibodies, stop iterating at pybullet's residual 1e-7) and
    positions (1e-9 cm), and the spin vector stays along z. The pack's
    f per N is the study's mu0 cell (studies/results/floor_bullet/README.md): several simultaneous contacts
    are solved in the two solvers' own orders, so their trajectories part after the first collisions."""
    sc = Scene(n=2 if case == "pair" else 1, inertia_factor=K, amplitude=0.0)
    if case == "pair":
        start = {"pos": [[-1.0, 0.0], [0.5, 0.3]], "vel": [[30.0, 0.0], [-5.0, 2.0]], "spin": [4.0, -7.0]}
    else:
        start = {"pos": [[3.0, 0.5]], "vel": [[40.0, 10.0]], "spin": [6.0]}
    kw = dict(periods=0.1, sample_every=5, initial=start)
    flat = simulate(sc, BulletConfig(), **kw)
    tr = simulate(sc, floor(), **kw)
    speed = np.abs(tr.vel - tr.vel[0]).max(axis=(1, 2))
    assert speed[-1] > 1.0  # it collided
    assert np.abs(tr.vel - flat.vel).max() < 1e-7
    assert np.abs(tr.spin - flat.spin).max() < 1e-7
    assert np.abs(tr.pos - flat.pos).max() < 1e-9
    assert np.abs(tr.spin_xyz[..., :2]).max() < 1e-12


#: Bullet's rolling-friction coefficient of the rolling tests [cm]: 2 % of the radius.
MU_R = 0.02 * STATIC.disk_radius


def rolling_sphere(v0: float, direction, periods: float) -> Trajectory:  # noqa: ANN001
    """A lone sphere rolling without slip at ``v0`` [cm/s] along the unit vector ``direction`` on the static
    floor (mu_floor = 0.5, rolling friction MU_R), run ``periods`` periods."""
    dx, dy = direction
    r = STATIC.disk_radius
    return lone(floor(mu_floor=0.5, floor_rolling_friction=MU_R), STATIC, periods, vel=(v0 * dx, v0 * dy),
                spin_xyz=[[-v0 * dy / r, v0 * dx / r, 0.0]])


# ---- (e) Bullet's rolling friction ------------------------------------------------------------------------
def test_rolling_friction_decelerates_at_five_sevenths_mu_r_g_over_r():
    """A sphere rolling slowly (0.4 cm/s: less than the breaking threshold 1e-4 cm a step, so its floor
    manifold keeps one point) on a static floor: Bullet's rows cap the torque at mu_r |F_N| and the sliding
    friction keeps v = R w, so v falls at (5/7) mu_r g / R (1e-9; measured 2e-16), its line reaching 0 at the
    closed form's t = 7 v0 R / (5 mu_r g) (1e-6 s), and it rests afterwards (the rows hold it, no creep)."""
    r, v0, mu_r = STATIC.disk_radius, 0.4, MU_R
    tr = rolling_sphere(v0, (1.0, 0.0), 0.2)
    v = tr.vel[:, 0, 0]
    t_stop = 7 * v0 * r / (5 * mu_r * G)
    rolling = (tr.t > 0.001) & (tr.t < 0.9 * t_stop)
    slope, v_at_0 = np.polyfit(tr.t[rolling], v[rolling], 1)
    assert -slope == pytest.approx(5 / 7 * mu_r * G / r, rel=1e-9)
    assert abs(-v_at_0 / slope - t_stop) < 1e-6
    assert np.abs(tr.vel[tr.t > t_stop + 0.005]).max() < 1e-9
    assert np.abs(tr.spin_xyz[tr.t > t_stop + 0.005]).max() < 1e-9


def test_rolling_friction_is_capped_per_axis_a_box():
    """Bullet caps the torque about each in-plane axis (x and y on a level floor: btPlaneSpace1 of e_z) at
    mu_r |F_N| on its own, so a sphere rolling along (0.6, 0.8) decelerates along its path at (0.6 + 0.8) x
    the closed form while both rows are capped (1e-9): the box, not the disk, of Bullet's model."""
    r, v0, mu_r = STATIC.disk_radius, 0.4, MU_R
    d = np.array([0.6, 0.8])
    tr = rolling_sphere(v0, d, 0.05)
    along = tr.vel[:, 0] @ d
    early = (tr.t > 0.001) & (tr.t < 0.008)
    assert -np.polyfit(tr.t[early], along[early], 1)[0] == pytest.approx(1.4 * 5 / 7 * mu_r * G / r, rel=1e-9)


def test_fast_rolling_sphere_feels_every_manifold_point():
    """Rolling faster than 1e-4 cm a step (4 cm/s) the sphere-plane manifold holds up to 4 points (each new
    step's contact is a new point; old ones stay within the breaking threshold) and Bullet's rigid-body solver
    gives every point its rolling rows, each capped by that point's normal impulse as last seen positive
    (bullet3 solveSingleIteration skips a row whose point's impulse is 0, keeping the impulse it had): the
    deceleration over its first 0.1 s is measured 1.110x the one-point closed form at dt = 2e-4 s (1.087x over
    0.2 s). Bullet's model as it runs, so the study's rolling cells are read with it: more than 1.02x, less
    than 1.15x."""
    r, v0, mu_r = STATIC.disk_radius, 4.0, MU_R
    tr = rolling_sphere(v0, (1.0, 0.0), 0.25)
    v = tr.vel[:, 0, 0]
    t_stop = 7 * v0 * r / (5 * mu_r * G)
    rolling = tr.t > 0.05 * t_stop  # 0.014 .. 0.1 s, t_stop = 0.29 s
    ratio = -np.polyfit(tr.t[rolling], v[rolling], 1)[0] / (5 / 7 * mu_r * G / r)
    assert 1.02 < ratio < 1.15


def test_no_rolling_friction_by_default():
    r = STATIC.disk_radius
    tr = lone(floor(mu_floor=0.5), STATIC, 0.25, vel=(5.0, 0.0), spin_xyz=[[0.0, 5.0 / r, 0.0]])
    assert tr.vel[-1, 0, 0] == pytest.approx(5.0, rel=1e-6)


# ---- configuration, labels, records -----------------------------------------------------------------------
@pytest.mark.parametrize(("kw", "field"), [
    ({"floor": True, "mu_floor": -0.1}, "mu_floor"), ({"floor": 1}, "floor"),
    ({"floor": True, "floor_rolling_friction": 0.01}, "floor_rolling_friction"),
    ({"floor": True, "mu_floor": 0.1, "floor_rolling_friction": float("nan")}, "floor_rolling_friction"),
    ({"floor": True, "floor_restitution": 1.5}, "floor_restitution"),
    ({"mu_floor": 0.3}, "mu_floor"),
])
def test_bad_floor_settings_are_one_line_errors(kw, field):
    with pytest.raises(ValueError, match=f"BulletConfig.{field}") as exc:
        BulletConfig(**kw)
    assert "\n" not in str(exc.value)


def test_planar_stepper_refuses_a_floor_config_and_old_dicts_load():
    from swirl_bullet import engine

    with pytest.raises(ValueError, match="floor=True runs with swirl_bullet.simulate"):
        engine.simulate(STATIC, floor(), periods=0.01)
    cfg = BulletConfig()
    old = {k: v for k, v in cfg.to_dict().items() if "floor" not in k}
    assert BulletConfig.from_dict(old) == cfg and cfg.floor is False


def test_trajectory_keeps_z_and_spin_vector_through_a_file(tmp_path):
    tr = lone(floor(mu_floor=0.3), STATIC, 0.05, vel=(5.0, 0.0))
    assert_floor_fields_survive_a_file(tr, tmp_path)
    assert tr.engine == "bullet" and tr.config["floor"] is True
    flat = simulate(STATIC, BulletConfig(), periods=0.05, sample_every=10)
    assert flat.z is None and "floor" not in flat.info


def test_disk_inertia_on_the_floor_is_run_with_a_warning():
    with pytest.warns(RuntimeWarning, match=r"inertia_factor=0.5: a solid sphere has 0.4"):
        simulate(Scene(n=1, amplitude=0.0), floor(), periods=0.02, sample_every=10)


def test_adapter_runs_bullet_on_the_floor_and_labels_it():
    """``swirl study floor`` runs bullet (floor_settings; the study's mu_roll is the cap over R |F_N|, Bullet's
    rolling friction the length mu_roll R), and a row's contact_model says floor and settings, not planar."""
    from studies import engines

    entry = engines.get("bullet")
    assert "bullet" in engines.with_floor()
    settings = entry.floor_settings(0.1, 0.002)
    assert settings == {"floor": True, "mu_floor": 0.1, "floor_rolling_friction": 0.002 * Scene().disk_radius}
    cfg = entry.make_config(**settings)
    text = entry.describe_contact(cfg)
    assert "rigid spheres in 3-D on the floor" in text and "planar" not in text and "mu_floor = 0.1" in text
    assert entry.describe_contact(entry.make_config()) == entry.contact_model
    (out,) = entry.simulate([Scene(n=3, inertia_factor=K)], cfg, periods=0.2, seeds=[0], keep_frames=1)
    assert out.info["summary"] and out.info["floor"]["max_floor_penetration"] > 0

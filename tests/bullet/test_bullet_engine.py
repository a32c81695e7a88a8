"""The Bullet engine (swirl_bullet) against closed forms: restitution per contact kind, Coulomb sliding (on the wall
and between two disks)."""

from __future__ import annotations

import numpy as np
import pytest

from reference_dem import Scene, driver
from reference_dem.errors import SimulationError
from reference_dem.state import State

pytest.importorskip("pybullet")

from swirl_bullet import BulletConfig, simulate  # noqa: E402
from swirl_bullet.engine import BulletStepper, ring_geometry  # noqa: E402

STILL = {"amplitude": 0.0}  # a dish at rest: no fictitious force, the dish frame is the lab


@pytest.mark.parametrize("gap", [0.1003, 0.1007, 0.1011])
@pytest.mark.parametrize("speed", [10.0, 40.0])
def test_head_on_disk_disk_impact_leaves_at_e_disk(gap, speed):
    # Bullet multiplies the bodies' restitutions: each disk carries sqrt(e_disk). Several gaps put the touch at
    # different points of a step. (A touch landing exactly on a step's end came out 0.0025 low at 10 cm/s.)
    scene = Scene(n=2, **STILL)
    r = scene.disk_radius
    start = State(pos=[[-r - gap / 2, 0.0], [r + gap / 2, 0.0]], vel=[[speed, 0.0], [-speed, 0.0]])
    tr = simulate(scene, BulletConfig(), periods=0.1, initial=start, sample_every=10)
    e = (tr.vel[-1, 1, 0] - tr.vel[-1, 0, 0]) / (2 * speed)
    assert e == pytest.approx(scene.restitution_disk, abs=2e-3)
    assert np.abs(tr.vel[-1, :, 1]).max() < 1e-9 and np.abs(tr.spin[-1]).max() < 1e-9  # head-on: no shear


@pytest.mark.parametrize("angle_deg", [0.0, 10.0, 62.0, 200.0])
def test_a_disk_sent_at_the_wall_leaves_at_e_wall(angle_deg):
    # The wall carries e_wall / sqrt(e_disk). With Bullet's default contact threshold (0.02: metres, 0.02 cm
    # here) the disk stayed on the wall (e = 0); BulletConfig.breaking_threshold makes it bounce.
    scene = Scene(n=1, **STILL)
    u = np.array([np.cos(np.radians(angle_deg)), np.sin(np.radians(angle_deg))])
    tr = simulate(scene, BulletConfig(), periods=0.2, initial=State(pos=[3.0 * u], vel=[20.0 * u]), sample_every=10)
    assert -float(tr.vel[-1, 0] @ u) / 20.0 == pytest.approx(scene.restitution_wall, abs=2e-3)
    assert np.hypot(*tr.pos[:, 0].T).max() < scene.dish_radius - scene.disk_radius + 0.01


#: The middle of the ring's first box (middles at odd multiples of pi / M), its outward normal.
MIDDLE = np.pi / BulletConfig().wall_segments
NORMAL = np.array([np.cos(MIDDLE), np.sin(MIDDLE)])


class _Pressed(BulletStepper):
    """The Bullet world with a constant in-plane gravity g [cm/s^2] along NORMAL instead of the dish's."""

    g = 500.0

    def step(self, k0, k1):
        self.pb.setGravity(*(self.g * NORMAL), 0.0, physicsClientId=self.client)
        for _ in range(k1 - k0):
            self.pb.stepSimulation(physicsClientId=self.client)


def test_a_spinning_disk_pressed_on_the_wall_slides_at_mu_g_then_rolls():
    # Pressed on the wall by g with spin w0 and no velocity: Coulomb friction mu_wall m g accelerates it along the
    # wall at mu g and slows the spin at mu m g r / I = 2 mu g / r (I = m r^2 / 2) until v = w r: rolling at
    # v* = w0 r / 3 from t* = w0 r / (3 mu g).
    scene = Scene(n=1, mu_wall=0.3, **STILL)
    r, mu, g, w0 = scene.disk_radius, scene.mu_wall, _Pressed.g, 20.0
    x0 = ring_geometry(scene, BulletConfig())[0] - r  # touching the middle of the first box
    start = State(pos=[x0 * NORMAL], vel=[[0.0, 0.0]], angle=[0.0], spin=[w0])
    t_star = w0 * r / (3 * mu * g)
    # The sliding lasts t* = 0.027 s, 27 steps at the default dt (its slope came out 2.6 % low from the first
    # step's lag): a fifth of it resolves the closed form. (A weaker g lengthens it past a box: the disk rolls
    # onto the next, tilted face.)
    tr = driver.simulate(_Pressed(), scene, BulletConfig(dt=2e-4), periods=2 * t_star / scene.period, initial=start,
                         sample_every=5)
    vy, spin, t = tr.vel[:, 0] @ np.array([-NORMAL[1], NORMAL[0]]), tr.spin[:, 0], tr.t
    sliding = t < 0.8 * t_star
    slope = np.polyfit(t[sliding], np.abs(vy[sliding]), 1)[0]
    assert slope == pytest.approx(mu * g, rel=0.02)
    assert np.polyfit(t[sliding], spin[sliding], 1)[0] == pytest.approx(-2 * mu * g / r, rel=0.02)
    rolling = t > 1.2 * t_star
    assert np.abs(vy[rolling]).mean() == pytest.approx(w0 * r / 3, rel=0.02)


BIG = 1e4  # cm: the oblique bench's nearly flat wall, where a face's middle lies 2.7 cm inside R and a vertex outside


def test_the_wall_guard_measures_a_disk_against_its_own_face_at_any_dish_radius():
    # The guard measured the distance from the centre against R: at R = 1e4 cm it flagged a disk at rest near
    # a vertex (2.7 cm outside R) as through the wall, and missed a disk 0.3 r deep in a face's middle.
    scene = Scene(n=1, dish_radius=BIG, **STILL)
    cfg, r = BulletConfig(), scene.disk_radius
    r_f = ring_geometry(scene, cfg)[0]
    near_vertex = State(pos=[[(r_f - r) / np.cos(MIDDLE) - 1e-3, 0.0]], vel=[[0.0, 0.0]])
    tr = simulate(scene, cfg, periods=0.01, initial=near_vertex)
    assert np.hypot(*tr.pos[-1, 0]) > BIG  # outside R, inside the ring: allowed
    deep = State(pos=[(r_f - 0.7 * r) * NORMAL], vel=[[0.0, 0.0]])
    with pytest.raises(SimulationError, match="disk-wall overlap"):
        simulate(scene, cfg, periods=0.01, initial=deep)


def _oblique_disk_disk(slip_over_vn: float, gap: float, vn: float = 10.0):
    """Two disks closing at ``vn`` [cm/s] along x with a tangential slip ``slip_over_vn`` vn along y, in a still
    dish; in the frame of the normal at the first step in contact: the restitution, the tangential over the normal
    impulse, spin r / (2 J_t / m) (both disks) and the contact points' slip after [cm/s]."""
    scene = Scene(n=2, **STILL)
    r = scene.disk_radius
    v0 = np.array([vn / 2, slip_over_vn * vn / 2])
    tr = simulate(scene, BulletConfig(), periods=0.005, initial=State(pos=[[-r - gap / 2, 0.0], [r + gap / 2, 0.0]],
                                                                      vel=[v0, -v0]), sample_every=1)
    d = np.linalg.norm(tr.pos[:, 1] - tr.pos[:, 0], axis=1)
    k = int(np.argmax(d < 2 * r))  # the first frame in contact: its normal is the impact's
    n = (tr.pos[k, 1] - tr.pos[k, 0]) / d[k]
    t = np.array([-n[1], n[0]])
    dv = tr.vel[-1, 0] - v0  # per unit mass, disk 0
    j_n, j_t = -dv @ n, dv @ t
    slip = (tr.vel[-1, 1] - tr.vel[-1, 0]) @ t - r * tr.spin[-1].sum()
    return scene, 2 * j_n / (2 * v0 @ n) - 1, j_t / j_n, tr.spin[-1] * r / (2 * j_t), slip


@pytest.mark.parametrize("gap", [0.0003, 0.0027, 0.0051])
def test_an_oblique_disk_disk_impact_slides_at_coulombs_mu_or_sticks(gap):
    # Equal disks: a tangential impulse J_t changes the contact slip by 6 J_t / m, so one sliding throughout needs
    # slip > 3 mu (1 + e) v_n = 2.5 v_n at mu = 0.5. Measured (gaps put the touch at 1-3 steps): e exact, J_t / J_n
    # = -mu to 6e-10 at slip 5 v_n; at slip 1 v_n it sticks: no slip left and |J_t / J_n| = 0.20 < mu.
    scene, e, ratio, spin, slip = _oblique_disk_disk(5.0, gap)
    assert e == pytest.approx(scene.restitution_disk, abs=1e-6)
    assert ratio == pytest.approx(-scene.mu_disk, rel=1e-6)
    np.testing.assert_allclose(spin, 1.0, rtol=1e-6)  # the friction impulse acts at the contact point
    assert slip < 0  # still sliding the same way: 5 - 2.5 = 2.5 v_n left (measured 26-28 cm/s at v_n = 10)
    scene, e, ratio, _, slip = _oblique_disk_disk(1.0, gap)
    assert e == pytest.approx(scene.restitution_disk, abs=1e-6)
    assert abs(ratio) < 0.9 * scene.mu_disk and abs(slip) < 1e-6 * 10.0

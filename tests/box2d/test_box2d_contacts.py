"""Contact physics of the Box2D engine against closed forms: the mapping of the Scene onto Box2D. CGS units.

Restitution per contact kind, Box2D's velocity threshold (in the length unit), Coulomb sliding at the wall
(friction impulse = mu x normal impulse, read from Box2D's own solver impulses), the mixing rules that
the two circles a disk work around, the Scene's mass and moment of inertia.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from reference_dem import Scene

Box2D = pytest.importorskip("Box2D", reason="the box2d engine needs the optional package box2d: "
                                            "pip install 'swirl[box2d]'")

from swirl_box2d import Box2DConfig, simulate  # noqa: E402
from swirl_box2d import config as b2config  # noqa: E402
from swirl_box2d.world import add_disk, add_ring, new_world  # noqa: E402

CFG = Box2DConfig()
FRICTIONS = [(0.5, 0.5), (0.0, 0.5), (0.3, 0.7)]


def test_compiled_constants_are_the_documented_ones():
    """config.py repeats Box2D's compiled constants (so it loads without Box2D): they must be the library's."""
    assert Box2D.b2_linearSlop == pytest.approx(b2config.B2_LINEAR_SLOP, rel=1e-6)
    assert Box2D.b2_polygonRadius == pytest.approx(b2config.B2_POLYGON_RADIUS, rel=1e-6)
    assert Box2D.b2_velocityThreshold == b2config.B2_VELOCITY_THRESHOLD
    assert Box2D.b2_maxTranslation == b2config.B2_MAX_TRANSLATION
    assert Box2D.b2_aabbExtension == pytest.approx(b2config.B2_AABB_EXTENSION, rel=1e-6)
    cfg = Box2DConfig(length_unit=0.1)
    assert cfg.velocity_threshold == pytest.approx(0.1) and cfg.linear_slop == pytest.approx(5e-4)


@pytest.mark.parametrize("unit", [1.0, 0.1])
def test_disk_body_has_the_scenes_mass_and_inertia(unit):
    scene = Scene(n=1, inertia_factor=0.4)  # not Box2D's m r^2 / 2 for a circle: set, not derived
    cfg = Box2DConfig(length_unit=unit)
    world = new_world(cfg)  # kept alive: a body outlives its world only as a dangling pointer
    body = add_disk(world, scene, cfg, (0.0, 0.0))
    assert body.mass == pytest.approx(scene.mass, rel=1e-6)  # float32
    assert body.inertia * unit**2 == pytest.approx(scene.inertia, rel=1e-6)
    assert len(body.fixtures) == 2


def test_box2d_mixes_friction_by_sqrt_and_restitution_by_max():
    """The premise of the two circles a disk: Box2D's pair values are sqrt(f_a f_b) and max(e_a, e_b)."""
    world = Box2D.b2World(gravity=(0, 0))
    a = world.CreateDynamicBody(position=(0, 0))
    b = world.CreateDynamicBody(position=(1.5, 0))
    a.CreateCircleFixture(radius=1, density=1, friction=0.3, restitution=0.5)
    b.CreateCircleFixture(radius=1, density=1, friction=0.7, restitution=0.9)
    world.Step(1e-3, 8, 3)
    (contact,) = world.contacts
    assert contact.friction == pytest.approx(math.sqrt(0.21), rel=1e-6)
    assert contact.restitution == pytest.approx(0.9, rel=1e-6)


def _head_on(kind: str, v0: float, cfg: Box2DConfig, mu=(0.0, 0.0)) -> float:
    """Measured restitution of a head-on impact at approach speed ``v0`` [cm/s] (wall: mid-facet, radial)."""
    scene = Scene(n=2 if kind == "disk" else 1, amplitude=0.0, mu_disk=mu[0], mu_wall=mu[1])
    r, gap = scene.disk_radius, 0.01
    if kind == "disk":
        init = {"pos": np.array([[-r - gap / 2, 0.3], [r + gap / 2, 0.3]]),
                "vel": np.array([[v0 / 2, 0.0], [-v0 / 2, 0.0]])}
    else:
        phi = math.pi / cfg.wall_segments
        u = np.array([math.cos(phi), math.sin(phi)])
        init = {"pos": ((scene.dish_radius - r - gap) * u)[None], "vel": (v0 * u)[None]}
    duration = 2 * gap / v0 + 0.01  # contact long made, rebound well clear of anything else
    tr = simulate(scene, cfg, periods=duration / scene.period, initial=init, sample_every=1)
    v = tr.vel[-1]
    if kind == "disk":
        assert np.abs(v[:, 1]).max() < 1e-6 and np.abs(tr.spin[-1]).max() < 1e-6  # head-on: nothing sideways
        return (v[1, 0] - v[0, 0]) / v0
    # float32: the facet normal and the friction direction are rounded, so a few 1e-7 v0 of sideways motion
    assert abs(v[0, 1] * u[0] - v[0, 0] * u[1]) < 1e-5 * v0 and abs(tr.spin[-1, 0]) * r < 1e-5 * v0
    return -(v[0] @ u) / v0


@pytest.mark.parametrize("kind", ["disk", "wall"])
@pytest.mark.parametrize("mu", FRICTIONS[:2])
def test_head_on_restitution_per_contact_kind(kind, mu):
    """Rigid impulses: the Scene's e to float32 rounding (measured error ~1e-7), for both kinds at once."""
    scene = Scene(mu_disk=mu[0], mu_wall=mu[1])
    e = _head_on(kind, 15.0, CFG, mu)
    assert e == pytest.approx(scene.restitution(kind), rel=1e-5)


@pytest.mark.parametrize("unit", [1.0, 0.1])
@pytest.mark.parametrize("kind", ["disk", "wall"])
def test_approaches_slower_than_the_velocity_threshold_do_not_bounce(unit, kind):
    """Box2D applies restitution only above b2_velocityThreshold = 1 u/s: 1 cm/s in cm, 0.1 cm/s in mm."""
    cfg = Box2DConfig(length_unit=unit)
    e = Scene().restitution(kind)
    threshold = cfg.velocity_threshold
    assert _head_on(kind, 0.9 * threshold, cfg) == pytest.approx(0.0, abs=1e-5)
    assert _head_on(kind, 1.1 * threshold, cfg) == pytest.approx(e, rel=1e-5)


def straight_wall(scene: Scene, cfg: Box2DConfig = CFG):
    """A static straight chain whose surface (skin included) is the line y = 0, wall below."""
    world = new_world(cfg)
    body = world.CreateStaticBody()
    y = -cfg.skin / cfg.length_unit
    add_ring(body, [(x / cfg.length_unit, y) for x in (-200.0, -100.0, 0.0, 100.0, 200.0)], scene, cfg,
             closed=False)
    return world


class _Impulses(Box2D.b2ContactListener):
    """Sums the solver's normal and tangential impulses over every step (Box2D's own numbers)."""

    def __init__(self):
        super().__init__()
        self.normal = self.tangent = 0.0

    def PostSolve(self, contact, impulse):
        n = contact.manifold.pointCount
        self.normal += sum(impulse.normalImpulses[:n])
        self.tangent += sum(impulse.tangentImpulses[:n])


@pytest.mark.parametrize("mu", FRICTIONS)
def test_sliding_disk_decelerates_at_mu_f_over_m(mu):
    scene = Scene(n=1, mu_disk=mu[0], mu_wall=mu[1])
    world = straight_wall(scene)
    r, m = scene.disk_radius, scene.mass
    body = add_disk(world, scene, CFG, (0.0, r - CFG.linear_slop), (20.0, 0.0))
    accel = 100.0  # F / m into the wall [cm/s^2]
    v, t = [], []
    for k in range(60):  # 30 ms; the slip (from 20 cm/s) lasts 20 / (3 mu F/m) > 130 ms
        body.ApplyForceToCenter((0.0, -accel * m), True)
        world.Step(CFG.dt, CFG.velocity_iterations, CFG.position_iterations)
        if k >= 10:
            v.append(body.linearVelocity.x)
            t.append((k + 1) * CFG.dt)
    slope = np.polyfit(t, v, 1)[0]
    assert -slope == pytest.approx(scene.mu_wall * accel, rel=0.01)
    assert -body.angularVelocity * r < body.linearVelocity.x  # still sliding, spun against the slip
    assert body.angularVelocity < 0
    assert abs(body.position.y - r) < 2 * CFG.linear_slop  # pressed on the wall, not bouncing


@pytest.mark.parametrize("mu", FRICTIONS)
def test_oblique_wall_strike_friction_impulse_is_mu_times_normal(mu):
    scene = Scene(n=1, mu_disk=mu[0], mu_wall=mu[1])
    world = straight_wall(scene)
    listener = _Impulses()
    world.contactListener = listener
    r, vt, vn = scene.disk_radius, 20.0, 5.0
    e, mu_w = scene.restitution_wall, scene.mu_wall
    assert mu_w * (1 + e) * vn * (1 + 1 / scene.inertia_factor) < vt  # sliding throughout
    body = add_disk(world, scene, CFG, (0.0, r + 0.2), (vt, -vn))
    for _ in range(200):  # 0.1 s: hit at ~0.04 s
        world.Step(CFG.dt, CFG.velocity_iterations, CFG.position_iterations)
    assert listener.normal == pytest.approx((1 + e) * vn * scene.mass, rel=1e-4)
    assert abs(listener.tangent) == pytest.approx(mu_w * listener.normal, rel=1e-4)  # Coulomb, sliding
    j_t = mu_w * (1 + e) * vn * scene.mass
    assert body.linearVelocity.y == pytest.approx(e * vn, rel=1e-4)
    # Box2D puts the contact point half-way through the overlap, so the lever arm is r - overlap / 2; the
    # overlap when the contact is first solved is up to one step's approach vn dt (measured: 0.2 % short).
    arm = vn * CFG.dt / 2
    spin = body.angularVelocity
    # Spin opposing the slip (clockwise), |spin| between j_t (r - vn dt / 2) / I and j_t r / I:
    assert -j_t * r / scene.inertia * (1 + 1e-4) <= spin <= -j_t * (r - arm) / scene.inertia * (1 - 1e-4)
    assert body.linearVelocity.x == pytest.approx(vt - j_t / scene.mass, rel=1e-4)


def test_frictionless_disks_exchange_no_spin():
    """mu_disk = 0 with mu_wall > 0 (a value no single circle could give): an oblique disk-disk hit spins nothing."""
    scene = Scene(n=2, amplitude=0.0, mu_disk=0.0, mu_wall=0.5)
    init = {"pos": np.array([[-1.0, 0.0], [1.0, 0.5]]), "vel": np.array([[10.0, 0.0], [-10.0, 0.0]])}
    tr = simulate(scene, CFG, periods=0.2, initial=init, sample_every=10)
    assert np.abs(tr.spin[-1]).max() < 1e-6
    assert np.abs(tr.vel[-1, :, 1]).max() > 1.0  # ...and they did collide

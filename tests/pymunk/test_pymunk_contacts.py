"""Contact physics of the pymunk engine: restitution, Coulomb sliding, oblique wall strikes. CGS units."""

from __future__ import annotations

import math

import numpy as np
import pymunk
import pytest

from reference_dem import Scene
from swirl_pymunk import PymunkConfig, simulate
from swirl_pymunk.engine import add_disk, add_wall, materials, new_space

CFG = PymunkConfig()

# (mu_disk, mu_wall): the paper's values, the mu_disk = 0 corner case (dual shapes), unequal values.
FRICTIONS = [(0.5, 0.5), (0.0, 0.5), (0.3, 0.7)]


def still_scene(n: int, **kw) -> Scene:
    """A dish that does not move, so a test sees one collision in the lab frame."""
    return Scene(n=n, amplitude=0.0, **kw)


@pytest.mark.parametrize("mu", FRICTIONS)
def test_effective_products_equal_scene_values(mu):
    scene = Scene(n=2, mu_disk=mu[0], mu_wall=mu[1])
    m = materials(scene)
    assert m.disk_friction**2 == pytest.approx(scene.mu_disk)
    assert m.disk_elasticity**2 == pytest.approx(scene.restitution_disk)
    wall_u = m.contact_friction if m.dual else m.disk_friction
    wall_e = m.contact_elasticity if m.dual else m.disk_elasticity
    assert wall_u * m.wall_friction == pytest.approx(scene.mu_wall)
    assert wall_e * m.wall_elasticity == pytest.approx(scene.restitution_wall)
    assert m.dual == (mu[0] == 0.0)


@pytest.mark.parametrize("mu", FRICTIONS[:2])
def test_head_on_disk_disk_restitution(mu):
    scene = still_scene(2, mu_disk=mu[0], mu_wall=mu[1])
    v0 = 15.0
    init = {"pos": np.array([[-1.0, 0.3], [1.0, 0.3]]), "vel": np.array([[v0, 0.0], [-v0, 0.0]])}
    tr = simulate(scene, CFG, periods=0.25, seed=0, initial=init, sample_every=10)
    v = tr.vel[-1]
    e = (v[1, 0] - v[0, 0]) / (2 * v0)
    assert e == pytest.approx(scene.restitution_disk, rel=0.02)
    assert np.abs(v[:, 1]).max() < 1e-9  # head-on: no sideways motion
    assert np.abs(tr.spin[-1]).max() < 1e-9


@pytest.mark.parametrize("mu", FRICTIONS[:2])
def test_head_on_disk_wall_restitution(mu):
    """Radial strike at the middle of a ring segment, where the face normal is radial."""
    scene = still_scene(1, mu_disk=mu[0], mu_wall=mu[1])
    v0, phi = 15.0, math.pi / CFG.wall_segments  # segment 0 spans [0, 2 pi / M]
    u = np.array([math.cos(phi), math.sin(phi)])
    init = {"pos": 2.0 * u[None, :], "vel": v0 * u[None, :]}
    # 2 cm to the wall at 15 cm/s: the hit is at ~0.13 s, back near the centre by ~0.4 s.
    tr = simulate(scene, CFG, periods=0.5, seed=0, initial=init, sample_every=10)
    v = tr.vel[-1, 0]
    radial, tangential = v @ u, v[1] * u[0] - v[0] * u[1]
    assert radial < 0
    assert -radial / v0 == pytest.approx(scene.restitution_wall, rel=0.02)
    assert abs(tangential) < 1e-9 and abs(tr.spin[-1, 0]) < 1e-9


def test_wall_strike_at_a_ring_vertex_keeps_restitution():
    """At a vertex the disk meets two faces tilted by +-pi/M: restitution holds, a small sideways kick
    of at most sin(pi/M) (1 + e) v0 remains (the faceting error of the ring)."""
    scene = still_scene(1)
    v0 = 15.0
    init = {"pos": np.array([[2.0, 0.0]]), "vel": np.array([[v0, 0.0]])}
    tr = simulate(scene, CFG, periods=0.5, seed=0, initial=init, sample_every=10)
    v = tr.vel[-1, 0]
    assert -v[0] / v0 == pytest.approx(scene.restitution_wall, rel=0.02)
    bound = math.sin(math.pi / CFG.wall_segments) * (1 + scene.restitution_wall) * v0
    assert abs(v[1]) < bound


def straight_wall(scene: Scene, config: PymunkConfig = CFG):
    """A static straight wall whose surface is the line y = 0 (wall below), long and with neighbours."""
    space = new_space(scene, config)
    mat = materials(scene)
    r_s = config.wall_thickness / 2
    verts = [(x, -r_s) for x in (-200.0, -100.0, 0.0, 100.0, 200.0)]
    add_wall(space, space.static_body, verts, r_s, mat, closed=False)
    return space, mat


@pytest.mark.parametrize("mu", FRICTIONS)
def test_sliding_disk_decelerates_at_mu_f_over_m(mu):
    scene = Scene(n=1, mu_disk=mu[0], mu_wall=mu[1])
    space, mat = straight_wall(scene)
    r, m = scene.disk_radius, scene.mass
    body = add_disk(space, scene, mat, (0.0, r), (20.0, 0.0))
    force = 100.0 * m  # F / m = 100 cm/s^2 into the wall
    dt = CFG.dt
    v, t = [], []
    for k in range(60):  # 60 ms; the slip (starting at 20 cm/s) lasts 20 / (3 mu F/m) > 130 ms
        body.force = (0.0, -force)
        space.step(dt)
        if k >= 10:
            v.append(body.velocity.x)
            t.append((k + 1) * dt)
    slope = np.polyfit(t, v, 1)[0]
    assert -slope == pytest.approx(scene.mu_wall * force / m, rel=0.02)
    # Still sliding (spin below rolling), and pressed against the wall, not bouncing.
    assert -body.angular_velocity * r < body.velocity.x
    assert abs(body.position.y - r) < 2 * CFG.collision_slop


@pytest.mark.parametrize("mu", FRICTIONS)
def test_oblique_wall_strike_spin_matches_coulomb_impulse(mu):
    scene = Scene(n=1, mu_disk=mu[0], mu_wall=mu[1])
    space, mat = straight_wall(scene)
    r, vt, vn = scene.disk_radius, 20.0, 5.0
    e, mu_w = scene.restitution_wall, scene.mu_wall
    # Sliding throughout: the tangential slip change mu (1+e) vn (1 + m r^2 / I) stays below vt.
    assert mu_w * (1 + e) * vn * (1 + 1 / scene.inertia_factor) < vt
    body = add_disk(space, scene, mat, (0.0, r + 0.2), (vt, -vn))
    for _ in range(200):  # 0.2 s: hit at ~0.04 s, well clear afterwards
        space.step(CFG.dt)
    assert body.velocity.y == pytest.approx(e * vn, rel=0.02)
    j_t = mu_w * (1 + e) * vn * scene.mass  # tangential impulse = mu * normal impulse
    spin = -j_t * r / scene.inertia  # friction on the bottom points -x: clockwise
    assert body.angular_velocity == pytest.approx(spin, rel=0.03)
    assert body.velocity.x == pytest.approx(vt - j_t / scene.mass, rel=0.02)


def test_frictionless_disks_exchange_no_spin_in_corner_case():
    """mu_disk = 0 with mu_wall > 0: an oblique disk-disk hit leaves both spins zero."""
    scene = still_scene(2, mu_disk=0.0, mu_wall=0.5)
    init = {"pos": np.array([[-1.0, 0.0], [1.0, 0.5]]), "vel": np.array([[10.0, 0.0], [-10.0, 0.0]])}
    tr = simulate(scene, CFG, periods=0.2, initial=init, sample_every=10)
    assert np.abs(tr.spin[-1]).max() < 1e-9
    assert tr.info["dual_shapes"] is True
    # ...and the disks really collided.
    assert np.abs(tr.vel[-1, :, 1]).max() > 1.0


def test_pymunk_multiplies_shape_values():
    """The premise of materials(): Chipmunk's effective friction/elasticity are the products."""
    space = pymunk.Space()
    a, b = pymunk.Body(1, 1), pymunk.Body(1, 1)
    b.position = (1.5, 0)
    ca, cb = pymunk.Circle(a, 1), pymunk.Circle(b, 1)
    ca.friction, cb.friction, ca.elasticity, cb.elasticity = 0.3, 0.7, 0.5, 0.9
    space.add(a, b, ca, cb)
    space.step(1e-3)
    arbs = []
    a.each_arbiter(arbs.append)
    assert arbs and math.isclose(arbs[0].friction, 0.21) and math.isclose(arbs[0].restitution, 0.45)

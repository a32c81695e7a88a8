"""The reference engine's contact law against closed forms (static dish, two-body set-ups)."""

from __future__ import annotations

import numpy as np
import pytest

from reference_dem.dem.contact import ContactForces
from reference_dem.dem.impacts import head_on, impact_scene, oblique_wall, slope
from reference_dem.scene import Scene

INTEGRATORS = ("verlet", "gear5")
PHASES = (0.05, 0.37, 0.71, 0.95)  # where inside a step the contact starts


@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("kind", ["disk", "wall"])
def test_head_on_restitution_and_duration(integrator, kind, impacts):
    """t_c/dt = 200 (a non-integer 200.37, so contact start and end fall at unrelated phases).

    Contact time: <= 1e-3 for every onset phase. Restitution: <= 1e-3 averaged over onset phases; the
    worst phase is first order (the dashpot force jumps at the contact's ends), bounded by gamma_N dt.
    """
    r = impacts(kind, integrator, 200.37)
    assert r["tc_err_worst"] <= 1e-4, r
    assert r["e_err_phase_mean"] <= 1e-3, r
    gamma_dt = impact_scene(kind).gamma_n * r["dt"]
    assert r["e_err_worst"] <= gamma_dt, r
    assert r["e_err_worst"] >= 0.25 * gamma_dt, r  # and it really is first order, not smaller


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_worst_phase_restitution_error_is_first_order(integrator, impacts):
    """The worst of 16 onset phases is first order in dt (measured slopes 1.06 verlet, 1.01 gear5)."""
    ratios = np.array([50.37, 100.37, 200.37])
    worst = [impacts("wall", integrator, r)["e_err_worst"] for r in ratios]
    assert 0.8 < slope(1 / ratios, worst) < 1.2


def test_head_on_closed_forms_are_the_papers():
    s = Scene()
    assert s.contact_time("disk") == pytest.approx(1.02e-3, rel=5e-3)
    r = head_on("disk", "verlet", 200.0)
    # A wrong m_eff (m instead of m/2) would give the wall's contact time, 40% longer.
    assert abs(r["tc"] - s.contact_time("wall")) / s.contact_time("wall") > 0.1


def test_clipped_attraction_raises_restitution():
    """Clipping F_N >= 0 removes the attractive end of the contact: the disks leave faster."""
    plain = head_on("disk", "verlet", 200.0)
    clipped = head_on("disk", "verlet", 200.0, clip=True)
    assert clipped["e"] > plain["e"] * 1.01
    assert clipped["tc"] < plain["tc"]


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_oblique_sliding_regime(integrator):
    """slip_0 = 5 v_n > (1 + 1/k) mu (1 + e) v_n = 2.6 v_n: slides throughout.

    Clipped law, so J_n = m |dv_n| and dv_t = mu J_n / m exactly; spin change from torque -r F_T.
    """
    vn, s = 10.0, 5.0
    o = oblique_wall(integrator, vn, s * vn)
    assert s > (1 + 1 / o["k"]) * o["mu"] * (1 + o["e"])
    assert np.sign(o["slip1"]) == np.sign(o["slip0"])  # still sliding
    assert o["dvt"] == pytest.approx(o["mu"] * o["dvn"], rel=1e-4)
    assert np.sign(o["dvt"]) == -np.sign(o["slip0"])  # friction opposes the slip
    r = 0.6115
    dspin_expected = -r * o["dvt"] / (o["k"] * r * r)  # I dW = -r m dv_t
    assert o["dspin"] == pytest.approx(dspin_expected, rel=1e-4)
    # Moving +y along a wall on its right, the disk is spun clockwise (as when rolling up that wall).
    assert o["dspin"] < 0


@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("ratio", [0.2, 0.5])
def test_oblique_rolling_regime(integrator, ratio):
    """Small slip_0 / v_n: the slip dies in the contact, the disk leaves rolling, dv_t = -slip_0/(1+1/k)."""
    vn = 10.0
    o = oblique_wall(integrator, vn, ratio * vn)
    assert abs(o["slip1"]) < 1e-4 * abs(o["slip0"]) + 1e-4
    assert o["dvt"] == pytest.approx(-o["slip0"] / (1 + 1 / o["k"]), rel=1e-4)


def _random_contacts(seed, mu, kind):
    rng = np.random.default_rng(seed)
    if kind == "disk":
        sc = Scene(n=2, amplitude=0.0, dish_radius=20.0, mu_disk=mu, mu_wall=mu)
        f = ContactForces([sc])
        d = rng.normal(size=2)
        d *= (2 * sc.disk_radius - rng.uniform(0.001, 0.02)) / np.linalg.norm(d)
        q = np.zeros((2, 3))
        q[0, :2], q[1, :2] = d / 2, -d / 2
    else:
        sc = Scene(n=1, amplitude=0.0, dish_radius=5.0, mu_disk=mu, mu_wall=mu)
        f = ContactForces([sc])
        phi = rng.uniform(0, 2 * np.pi)
        q = np.zeros((1, 3))
        q[0, :2] = (sc.dish_radius - sc.disk_radius + rng.uniform(0.001, 0.02)) * np.array(
            [np.cos(phi), np.sin(phi)]
        )
    v = rng.normal(size=q.shape) * np.array([30.0, 30.0, 50.0])
    return sc, f, q, v


@pytest.mark.parametrize("kind", ["disk", "wall"])
def test_tangential_force_dissipates(kind):
    """The power of the tangential force (with friction minus without) is <= 0 for any contact state."""
    powers = []
    for seed in range(200):
        sc, f, q, v = _random_contacts(seed, 0.5, kind)
        _, f0, _, _ = _random_contacts(seed, 0.0, kind)
        f0.friction = True  # same code path, mu = 0: only the normal force
        da = f(0.0, q, v) - f0(0.0, q, v)
        p = (sc.mass * (da[:, :2] * v[:, :2]).sum() + sc.inertia * (da[:, 2] * v[:, 2]).sum())
        powers.append(p)
    powers = np.array(powers)
    assert (powers <= 1e-9 * np.abs(powers).max()).all()
    assert (powers < 0).mean() > 0.9  # and it really acts


def test_pair_forces_are_equal_and_opposite():
    sc, f, q, v = _random_contacts(3, 0.5, "disk")
    a = f(0.0, q, v)
    assert np.allclose(a[0, :2] + a[1, :2], 0.0, atol=1e-12 * np.abs(a).max())
    assert a[0, 2] == pytest.approx(a[1, 2])  # both torques are -r F_T

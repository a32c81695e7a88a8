"""Integrators of the reference engine: conservation laws, measured orders, stability limits."""

from __future__ import annotations

import numpy as np
import pytest

from reference_dem import DemConfig, Scene, StabilityError, simulate
from reference_dem.dem.impacts import harmonic_pair, slope
from reference_dem.dem.integrators import INTEGRATORS, make_integrator
from reference_dem.dem.stability import dt_limit, spectral_radius


def _energy(scene: Scene, pos: np.ndarray, vel: np.ndarray) -> np.ndarray:
    """Kinetic + elastic energy (T,) of frames, static dish centred at 0, no spins."""
    ke = 0.5 * scene.mass * (vel**2).sum(axis=(1, 2))
    r = scene.disk_radius
    rad = np.sqrt((pos**2).sum(-1))
    xi_w = np.maximum(rad + r - scene.dish_radius, 0.0)
    d = pos[:, :, None, :] - pos[:, None, :, :]
    dist = np.sqrt((d**2).sum(-1))
    iu = np.triu_indices(scene.n, 1)
    xi_p = np.maximum(2 * r - dist[:, iu[0], iu[1]], 0.0)
    return ke + 0.5 * scene.stiffness * ((xi_w**2).sum(1) + (xi_p**2).sum(1))


@pytest.mark.parametrize("integrator", ["verlet", "gear5"])
def test_energy_conserved_without_dissipation(integrator):
    scene = Scene(n=8, amplitude=0.0, gamma_n=0.0, gamma_t=0.0, mu_disk=0.0, mu_wall=0.0)
    rng = np.random.default_rng(4)
    from reference_dem.placement import initial_state

    pos, _ = initial_state(scene, 4)
    vel = rng.normal(scale=30.0, size=pos.shape)
    # Undamped, gear5 is stable only for w0 dt < 0.104 (dt < 3.4e-5 s here; the guard allows 0.6 of that):
    # t_c/dt = 57 for both.
    dt = 2.0e-5
    cfg = DemConfig(integrator=integrator, dt=dt)
    tr = simulate(scene, cfg, periods=10_000 * dt / scene.period, sample_every=10,
                  initial={"pos": pos, "vel": vel}, fields=("vel",))
    assert tr.info["steps"] == 10_000
    e = _energy(scene, tr.pos, tr.vel)
    rel = np.abs(e - e[0]) / e[0]
    # Collisions happened (the kinetic energy was converted to springs and back many times) ...
    ke = 0.5 * scene.mass * (tr.vel**2).sum(axis=(1, 2))
    assert (ke < 0.995 * e[0]).sum() > 20
    # ... yet the energy error stays bounded (measured: 8e-4 verlet, 6e-4 gear5 max over 1e4 steps; each
    # contact start/end between steps adds an O(dt^2) error of random sign, no systematic drift).
    assert rel.max() < 1.2e-3


@pytest.mark.parametrize("integrator", ["verlet", "gear5"])
def test_momentum_of_free_disks_conserved(integrator):
    """A cluster of colliding disks (friction, damping) far from the wall: total momentum is constant."""
    scene = Scene(n=9, amplitude=0.0, dish_radius=100.0)
    g = np.arange(3) * 1.25
    pos = np.stack(np.meshgrid(g, g), -1).reshape(-1, 2)
    rng = np.random.default_rng(1)
    vel = rng.normal(scale=20.0, size=pos.shape)
    spin = rng.normal(scale=20.0, size=9)
    cfg = DemConfig(integrator=integrator, dt=1.5e-5)
    tr = simulate(scene, cfg, periods=10_000 * 1.5e-5 / scene.period, sample_every=100,
                  initial={"pos": pos, "vel": vel, "spin": spin})
    p = tr.vel.sum(1)
    scale = np.abs(vel).sum()
    assert np.abs(p - p[0]).max() < 1e-12 * scale
    ke = (tr.vel**2).sum(axis=(1, 2))
    assert ke[-1] < 0.9 * ke[0]  # collisions really dissipated


@pytest.mark.parametrize("gamma_n", [0.0, 200.0])
def test_harmonic_pair_orders(gamma_n):
    """Smooth problem: verlet is 2nd order; gear5 (with its start-up derivatives) is ~5th order."""
    dts = np.array([4e-5, 2e-5, 1e-5])
    s_v = slope(dts, [harmonic_pair("verlet", dt, gamma_n=gamma_n) for dt in dts])
    s_g = slope(dts, [harmonic_pair("gear5", dt, gamma_n=gamma_n) for dt in dts])
    assert 1.8 < s_v < 2.3
    assert s_g > 4.5


@pytest.mark.parametrize(("integrator", "lo", "hi"), [("verlet", 1.6, 2.2), ("gear5", 0.7, 1.3)])
def test_order_through_impact(integrator, lo, hi, impacts):
    """Through a real impact the high order is lost: the phase-averaged restitution error is ~2nd order
    for verlet and ~1st order for gear5 (the worst phase is 1st order for both, see test_dem_contact)."""
    ratios = np.array([50.37, 100.37, 200.37])
    errs = [impacts("wall", integrator, r)["e_err_phase_mean"] for r in ratios]
    assert lo < slope(1 / ratios, errs) < hi


@pytest.mark.parametrize("name", sorted(INTEGRATORS))
def test_stability_limit_is_real(name):
    """Just below the computed limit the linear test problem stays bounded, just above it blows up."""
    w0, c = 3000.0, 800.0
    lim = dt_limit(name, w0, c)
    assert spectral_radius(name, 0.98 * lim, w0, c) <= 1 + 1e-9
    for factor, grows in ((0.98, False), (1.05, True)):
        integ = make_integrator(name, lambda t, q, v: -w0 * w0 * q - c * v, factor * lim)
        integ.start(0.0, np.array([1.0]), np.array([0.0]))
        with np.errstate(all="ignore"):
            for _ in range(3000):
                integ.step()
            blown = not np.isfinite(integ.q[0]) or abs(integ.q[0]) > 10
        assert blown == grows


def test_stability_report_and_refusal():
    scene = Scene()
    rep = DemConfig().stability(scene)
    assert rep["stiffest_contact"] == "disk"
    assert rep["contact_time"] == pytest.approx(scene.contact_time("disk"))
    assert rep["tc_over_dt"] == pytest.approx(scene.contact_time("disk") / 5e-5)
    assert rep["tangential"]["slip_decay_rate"] == pytest.approx(3 * scene.gamma_t)
    assert rep["stable"]
    cfg = DemConfig(integrator="gear5", dt=5e-5)  # past gear's viscous tangential limit (~1.8e-5 s)
    with pytest.raises(StabilityError, match=r"dt = 5e-05 s exceeds the gear5 stability limit 1\.8\d*e-05"):
        cfg.validate(scene)
    with pytest.raises(StabilityError):
        simulate(scene, cfg, periods=0.1)
    with pytest.warns(RuntimeWarning):
        DemConfig(integrator="gear5", dt=5e-5, force=True).validate(scene)
    # Without friction the tangential limit does not apply.
    assert DemConfig(integrator="gear5", dt=5e-5).stability(scene.replace(mu_disk=0.0, mu_wall=0.0))["stable"]

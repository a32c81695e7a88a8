"""Contact physics of the MuJoCo engine: restitution by impact phase, Coulomb sliding, slip, rolling. CGS units.

Tolerances come from the measured spread: the damping is fitted so that the *phase-averaged* head-on
restitution is the Scene's (swirl_mujoco.contact), single impacts scatter around it by the spread printed by
``head_on_phases`` (measured at the default dt: 0.047 disk-disk, 0.031 disk-wall).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("mujoco", reason="engine 'mujoco' needs the optional package mujoco: pip install 'swirl[mujoco]'")

from reference_dem import Scene  # noqa: E402
from reference_dem import observables as obs  # noqa: E402
from swirl_mujoco import MujocoConfig, simulate  # noqa: E402
from swirl_mujoco.contact import fitted_damping, head_on, stiffness  # noqa: E402
from swirl_mujoco.engine import MujocoSystem  # noqa: E402
from swirl_mujoco.impacts import head_on_phases, oblique_wall  # noqa: E402
from swirl_mujoco.model import ring_geometry  # noqa: E402
from tests.helpers import locked_radius, locked_single_disk  # noqa: E402

CFG = MujocoConfig()


@pytest.mark.parametrize("kind", ["disk", "wall"])
def test_head_on_restitution_phase_average_is_the_scenes(kind):
    """In the full model (two disks, or a disk and the capsule ring), 8 impact phases: the mean is the
    Scene's e (the fit was made in a one-row probe with 16 phases, so this checks the mapping), single
    impacts scatter by a few per cent, and the scatter is real (the reason the fit averages phases)."""
    e = head_on_phases(CFG, kind)
    ref = Scene().restitution(kind)
    assert e.mean() == pytest.approx(ref, rel=0.01)
    assert 0.005 < e.std() < 0.1 * ref


def test_fit_is_needed_the_clamped_contact_restitutes_more_than_the_paper_law():
    """With b = gamma_N the contact restitutes more than exp(-gamma_N t_c / 2): MuJoCo never pulls, so the
    attractive tail of the paper's law is missing; the phase average then exceeds the Scene's e even at a
    fine step (dt = 5e-5 s, t_c/dt = 20), and the fitted damping is larger than gamma_N."""
    sc = Scene()
    for kind in ("disk", "wall"):
        k = stiffness(sc, kind)
        e_fine = head_on(k, sc.gamma_n, 5e-5, CFG.impedance).mean()
        assert e_fine > sc.restitution(kind) * 1.02
        assert fitted_damping(k, sc.restitution(kind), CFG.dt, CFG.impedance) > sc.gamma_n


def test_restitution_spread_shrinks_with_dt():
    sc = Scene()
    k = stiffness(sc, "disk")
    spread = [head_on(k, sc.gamma_n, dt, CFG.impedance).std() for dt in (2e-4, 5e-5)]
    assert spread[1] < 0.5 * spread[0]


def _sliding_on_straight_wall(config: MujocoConfig, steps: int = 300):
    """A disk pressed (100 m dyn) against the middle of a 13 cm capsule of a 200 cm dish, sliding at 20 cm/s:
    (tangential velocities after the first 50 steps, their times, radial offsets from touching)."""
    sc = Scene(n=1, amplitude=0.0, dish_radius=200.0)
    system = MujocoSystem(sc, config)
    phi = math.pi / config.wall_segments
    u = np.array([math.cos(phi), math.sin(phi)])
    t_hat = np.array([-u[1], u[0]])
    touch = sc.dish_radius - ring_geometry(sc, config)[2] - sc.disk_radius
    system.set((touch * u)[None], (20.0 * t_hat)[None])
    system.data.qfrc_applied[2:4] = 100.0 * sc.mass * u
    v, t, off = [], [], []
    for k in range(steps):
        system.step(1)
        q, qd = system.disks()
        if k >= 50:
            v.append(qd[0, :2] @ t_hat)
            t.append(k * config.dt)
            off.append(q[0, :2] @ u - touch)
    return np.array(v), np.array(t), np.array(off)


def test_coulomb_sliding_at_the_wall():
    """Sliding throughout (slip ~20 cm/s, far from rolling): the disk decelerates at mu F / m, plus an excess
    that grows with the friction rows' damping: the soft cone turns the tangential demand (damping times
    slip, far outside the cone) into extra normal force. Measured decel / (mu F / m): 1.006 at
    friction_damping = 300 1/s, 1.055 at the default (b ~ 890), 1.26 at 1500; the contact stays at the wall."""
    ratios = {}
    for fd in (300.0, None):
        v, t, off = _sliding_on_straight_wall(MujocoConfig(friction_damping=fd))
        ratios[fd] = -np.polyfit(t, v, 1)[0] / 50.0
        assert np.abs(off).max() < 0.01
    assert ratios[300.0] == pytest.approx(1.0, abs=0.01)
    assert ratios[300.0] < ratios[None] < 1.1


def test_strong_friction_damping_pushes_a_sliding_disk_off_the_wall():
    """Finding: at friction_damping = 3000 1/s (the most the guard allows at dt = 2e-4 s) the same sliding
    contact does not stay: the cone's middle zone turns the tangential demand into normal push, and the disk
    leaves the wall (by 0.26-0.59 mm measured) although 100 m dyn press it on."""
    _, _, off = _sliding_on_straight_wall(MujocoConfig(friction_damping=3000.0))
    assert off.max() < -0.01


def test_sliding_impact_rebounds_higher_than_head_on_and_more_with_friction_damping():
    """A sliding oblique wall impact (v_t = 4 v_n): the friction impulse is mu times the normal one (Coulomb) once
    the friction rows can saturate, but the normal rebound exceeds the head-on e and grows with friction_damping
    (measured 0.622, 0.648, 0.762 at 300, default, 3000 1/s; head-on 0.557)."""
    e_head = head_on_phases(CFG, "wall").mean()
    e_n = {fd: oblique_wall(MujocoConfig(friction_damping=fd), 10.0, 40.0) for fd in (300.0, None, 3000.0)}
    assert e_n[None]["ratio"] == pytest.approx(0.5, rel=0.01)
    assert e_head < e_n[300.0]["e_n"] < e_n[None]["e_n"] < e_n[3000.0]["e_n"]
    assert e_n[None]["e_n"] > 1.1 * e_head


def test_sticking_impact_leaves_slip_that_friction_damping_removes():
    """A stuck impact (slip 1 cm/s, far inside the cone) keeps part of its slip: MuJoCo's friction decays it at
    the friction rows' damping rate during the contact, exp(-b t_c) ~ 0.27 at the defaults (measured 0.31);
    0.69 is left at 300 1/s, 0.003 at 3000."""
    left = {fd: oblique_wall(MujocoConfig(friction_damping=fd), 10.0, 1.0)["slip_out"] for fd in (300.0, None, 3000.0)}
    assert 0.2 < left[None] < 0.4
    assert left[300.0] > 1.5 * left[None] and left[3000.0] < 0.05 * left[None]


def test_guard_refuses_friction_damping_the_explicit_rows_cannot_take():
    from reference_dem import StabilityError

    with pytest.raises(StabilityError, match=r"friction_damping=9000 1/s.*<= 3000 1/s"):
        MujocoConfig(friction_damping=9000.0).validate(Scene())


@pytest.mark.parametrize("sense", [1, -1])
def test_single_disk_rolling_locked_to_the_drive_spins_at_its_rolling_rate(sense):
    """The wall's contacts see its velocity: a disk rolling with the drive keeps the drive's angular velocity
    and spins at -omega rho / r. (A wall whose contacts saw it at rest would brake the spin to the disk's
    own sliding on a still wall.) Measured: omega within 0.1 %, spin within 0.6 %."""
    scene = Scene(n=1, sense=sense)
    init, rho = locked_single_disk(scene), locked_radius(scene)
    tr = simulate(scene, CFG, periods=6, settle=1, initial=init)
    w = obs.block_average(obs.omega_dish_series(tr, wall_only=False), tr.t, min_block_s=scene.period)
    assert w.value == pytest.approx(sense * scene.omega, rel=3e-3)
    rolling = -sense * scene.omega * rho / scene.disk_radius
    np.testing.assert_allclose(np.median(tr.spin[:, 0]), rolling, rtol=0.01)
    assert abs(obs.phase_lag(tr).value) < 0.08  # the faceted ring's trailing angle, ~4/M (pymunk's: 0.040)

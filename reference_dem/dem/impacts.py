"""Analytic two-body checks of the contact law and the integrators (used by tests and studies). CGS units.

All set-ups use a static dish (amplitude 0, centred at the origin) and drive the engine's own
:class:`ContactForces` with a registered integrator, step by step.

Head-on impacts: before and after the contact the motion is ballistic, which both integrators reproduce
exactly, so the contact's start and end times are found by extrapolating the free flights to zero gap
(sub-step resolution); the duration and the restitution -u_after/u_before are compared with
Scene.contact_time / Scene.restitution (the law as written: contact ends when xi returns to 0).

Oblique wall impacts (tangential-to-normal ratio s = |slip_0| / |v_n0|, with k = I/(m r^2)):
  * sliding regime, s > (1 + 1/k) mu (1 + e): the slip never reaches zero, F_T = mu |F_N| throughout and
    the tangential velocity changes by mu J_n / m (J_n = integral of |F_N|, = m (1 + e) |v_n0| when F_N
    is clipped >= 0), the spin by -r m dv_t / I (torque -r F_T);
  * rolling regime, s small: the slip vanishes during the contact and the disk leaves rolling, with
    dv_t = -slip_0 / (1 + 1/k) (the slip changes (1 + 1/k) times as fast as v_t).
"""

from __future__ import annotations

import math

import numpy as np

from ..scene import Scene
from .contact import ContactForces
from .integrators import make_integrator


def _integrate(scene: Scene, q0, v0, integrator: str, dt: float, steps: int, clip: bool = False,
               record=None, dish_radius: float | None = None, tangential: str = "viscous", config=None):
    """``config`` (a DemConfig, default the defaults) gives the laws' other settings (e.g. the spring's)."""
    forces = ContactForces([scene], config, clip_attraction=clip, skin=0.1, tangential=tangential)
    if dish_radius is not None:  # a wall tighter than Scene allows (harmonic_pair): patch the force
        inner = dish_radius - scene.disk_radius
        forces.inner, forces.inner2, forces.escape2 = inner, inner * inner, dish_radius**2
    dim = 3 if forces.friction else 2
    q = np.zeros((scene.n, dim))
    v = np.zeros((scene.n, dim))
    q0, v0 = np.asarray(q0, float), np.asarray(v0, float)
    q[:, : q0.shape[1]] = q0[:, :dim]
    v[:, : v0.shape[1]] = v0[:, :dim]
    integ = make_integrator(integrator, forces, dt)
    integ.start(0.0, q, v)
    for _ in range(steps):
        integ.step()
        forces.commit()  # accepted step: stateful laws (the tangential spring) store their state
        if record is not None:
            record(integ)
    return integ


def impact_scene(kind: str, **changes) -> Scene:
    base = dict(n=2 if kind == "disk" else 1, amplitude=0.0, dish_radius=20.0, mu_disk=0.0, mu_wall=0.0)
    base.update(changes)
    return Scene(**base)


def head_on(kind: str, integrator: str, tc_over_dt: float, phase: float = 0.37, v0: float = 10.0,
            scene: Scene | None = None, clip: bool = False, tangential: str = "viscous") -> dict:
    """Head-on disk-disk (``kind="disk"``) or disk-wall impact; relative errors of e and t_c."""
    scene = impact_scene(kind) if scene is None else scene
    tc = scene.contact_time(kind)
    dt = tc / tc_over_dt
    r = scene.disk_radius
    g0 = v0 * dt * (3 + phase)  # the contact starts `phase` of the way into step 4
    t_start = g0 / v0
    steps = int(math.ceil((t_start + 2.0 * tc) / dt)) + 3
    if kind == "disk":
        q0 = [[-(r + g0 / 2), 0.0], [r + g0 / 2, 0.0]]
        vv = [[v0 / 2, 0.0], [-v0 / 2, 0.0]]
    else:
        q0 = [[scene.dish_radius - r - g0, 0.0]]
        vv = [[v0, 0.0]]
    integ = _integrate(scene, q0, vv, integrator, dt, steps, clip, tangential=tangential)
    q, v, t = integ.q, integ.v, integ.t
    if kind == "disk":
        gap = q[1, 0] - q[0, 0] - 2 * r
        u = v[1, 0] - v[0, 0]
    else:
        gap = scene.dish_radius - r - q[0, 0]
        u = -v[0, 0]
    if gap <= 0:
        raise RuntimeError("contact not over at the end of the run")
    t_end = t - gap / u
    e = u / v0
    e_exact = scene.restitution(kind)
    return {
        "kind": kind,
        "integrator": integrator,
        "tc_over_dt": tc_over_dt,
        "dt": dt,
        "e": e,
        "e_exact": e_exact,
        "e_rel_err": abs(e - e_exact) / e_exact,
        "tc": t_end - t_start,
        "tc_exact": tc,
        "tc_rel_err": abs(t_end - t_start - tc) / tc,
    }


def oblique_wall(integrator: str, vn: float, slip: float, tc_over_dt: float = 200.0, clip: bool = True,
                 scene: Scene | None = None, tangential: str = "viscous", config=None) -> dict:
    """A disk hits the wall (at +x) with normal speed ``vn`` and tangential velocity ``slip`` (+y), no spin.

    Returns the changes of the normal and tangential velocity (along t = (0, -1) for the contact at +x)
    and of the spin, and the slip before/after.
    """
    # A huge dish: the wall's curvature must not turn n during the sliding contact.
    scene = impact_scene("wall", mu_wall=0.5, dish_radius=1e4) if scene is None else scene
    tc = scene.contact_time("wall")
    dt = tc / tc_over_dt
    r = scene.disk_radius
    g0 = vn * dt * 3.37
    steps = int(math.ceil((g0 / vn + 2.0 * tc) / dt)) + 3
    q0 = [[scene.dish_radius - r - g0, 0.0, 0.0]]
    v0 = [[vn, slip, 0.0]]
    integ = _integrate(scene, q0, v0, integrator, dt, steps, clip, tangential=tangential, config=config)
    v = integ.v[0]
    # At the contact (+x side): n = (-1, 0), t = z x n = (0, -1); slip = v.t - r W.
    vt0, vt1 = -slip, -v[1]
    slip0 = vt0
    slip1 = vt1 - r * v[2]
    return {
        "dt": dt,
        "dvn": abs(v[0] - vn),
        "dvt": vt1 - vt0,
        "dspin": v[2],
        "slip0": slip0,
        "slip1": slip1,
        "k": scene.inertia_factor,
        "mu": scene.mu_wall,
        "e": abs(v[0]) / vn,
    }


def harmonic_pair(integrator: str, dt: float, t_end: float = 4e-3, gamma_n: float = 200.0,
                  u0: float = 1e-4, s0: float = 5e-5) -> float:
    """Error at ``t_end`` of two disks squeezed in line inside a dish of radius 2r - delta.

    All three contacts (wall-disk-disk-wall) stay overlapping, so the force is linear and smooth. With
    positions x_1 = a + u + s, x_2 = -(a + u) + s (a = r - delta/3 the equilibrium) the breathing mode
    obeys u'' = -3 Y/m u - 2 gamma_N u' and the sliding mode s'' = -Y/m s - gamma_N s'. Returns the
    max abs error of both disks' x [cm] against the closed form.
    """
    r = 0.6115
    delta = 0.01
    # Scene refuses a dish this tight (placement), so the wall radius is patched into the force.
    scene = Scene(n=2, amplitude=0.0, dish_radius=20.0, gamma_n=gamma_n, mu_disk=0.0, mu_wall=0.0)
    a = r - delta / 3
    q0 = [[a + u0 + s0, 0.0], [-(a + u0) + s0, 0.0]]
    steps = int(round(t_end / dt))
    integ = _integrate(scene, q0, [[0.0, 0.0], [0.0, 0.0]], integrator, dt, steps, dish_radius=2 * r - delta)
    t = integ.t
    m, y = scene.mass, scene.stiffness

    def damped(x0, w2, g):
        wd = math.sqrt(w2 - (g / 2) ** 2)
        return x0 * math.exp(-g * t / 2) * (math.cos(wd * t) + g / (2 * wd) * math.sin(wd * t))

    u = damped(u0, 3 * y / m, 2 * gamma_n)
    s = damped(s0, y / m, gamma_n)
    exact = np.array([a + u + s, -(a + u) + s])
    return float(np.max(np.abs(integ.q[:, 0] - exact)))


def slope(dts, errs) -> float:
    """Least-squares slope of log(err) against log(dt)."""
    return float(np.polyfit(np.log(dts), np.log(errs), 1)[0])


def impact_errors(kind: str, integrator: str, tc_over_dt: float, n_phase: int = 16, **kw) -> dict:
    """Errors of e and t_c over ``n_phase`` contact-onset phases spread uniformly within a step.

    The dashpot force jumps by m_eff gamma_N |v_n| when a contact opens and closes; a fixed step misplaces
    each jump by a fraction of dt, so the worst-phase restitution error is first order, about
    gamma_N dt / 2, with a sign that depends on the phase. Averaged over phases it cancels to higher order,
    and when t_c/dt is an integer the start and end phases coincide and cancel too (so integer ratios
    flatter the worst case). The contact time is not affected at first order.
    """
    phases = (np.arange(n_phase) + 0.5) / n_phase
    res = [head_on(kind, integrator, tc_over_dt, phase=p, **kw) for p in phases]
    signed = np.array([(r["e"] - r["e_exact"]) / r["e_exact"] for r in res])
    return {
        "kind": kind,
        "integrator": integrator,
        "tc_over_dt": tc_over_dt,
        "dt": res[0]["dt"],
        "e_exact": res[0]["e_exact"],
        "e_err_phase_mean": float(abs(signed.mean())),
        "e_err_worst": float(np.abs(signed).max()),
        "tc_exact": res[0]["tc_exact"],
        "tc_err_worst": float(max(r["tc_rel_err"] for r in res)),
    }


def probe(config, stiffness: float | None = None) -> dict[str, float]:
    """The engine's two-body impact probe at ``config`` (its ``integrator`` and ``dt`` [s]). CGS units.

    Head-on disk-disk and disk-wall impacts (10 cm/s, onset phase 0.37) at stiffness ``stiffness`` [dyn/cm]
    (default the paper's Y): ``e_disk``, ``e_wall`` and their relative errors ``e_disk_err``, ``e_wall_err``
    against exp(-gamma_N t_c / 2); and ``spin`` [rad/s], the spin left by an oblique wall impact (v_n =
    10 cm/s, slip 1 cm/s, mu_wall = 0.5, unclipped normal force). A blow-up (non-finite e, a contact that
    does not end) gives an infinite error (and e) or a NaN spin instead of raising.
    """
    stiffness = Scene().stiffness if stiffness is None else stiffness
    integrator, dt = config.integrator, config.dt
    # The probe runs the config's tangential law (its default coefficients): dem-spring's spin is the spring's.
    law = getattr(config, "tangential", "viscous")
    out: dict[str, float] = {}
    with np.errstate(all="ignore"):
        for kind in ("disk", "wall"):
            sc = impact_scene(kind, stiffness=stiffness)
            try:
                r = head_on(kind, integrator, sc.contact_time(kind) / dt, scene=sc, tangential=law)
                out[f"e_{kind}_err"] = float(r["e_rel_err"]) if np.isfinite(r["e"]) else math.inf
                out[f"e_{kind}"] = float(r["e"])
            except (RuntimeError, FloatingPointError, ValueError):
                out[f"e_{kind}_err"] = math.inf
                out[f"e_{kind}"] = math.inf
        sc = impact_scene("wall", mu_wall=0.5, dish_radius=1e4, stiffness=stiffness)
        try:
            r = oblique_wall(integrator, 10.0, 1.0, sc.contact_time("wall") / dt, clip=False, scene=sc, tangential=law)
            out["spin"] = float(r["dspin"])
        except (RuntimeError, FloatingPointError, ValueError):
            out["spin"] = math.nan
    return out


def sticking_slip(scene: Scene, config, kind: str) -> dict[str, float]:
    """Closed form of a sticking Cundall-Strack impact (mu -> inf, where both Coulomb rules coincide). CGS.

    Derivation, 2-D disks of mass m, radius r, I = k m r^2 (k = 1/2 for uniform disks): a tangential force F
    on disk i along t (and -F on its partner j), with torques -r F on each, changes the contact point's
    relative surface velocity u = (v_i - v_j) . t - r W_i - r W_j at du/dt = F / m_t with
    1/m_t = 1/m_i + 1/m_j + r^2/I_i + r^2/I_j: for the wall (m_j, I_j -> inf) m_t = m k / (1 + k), for a
    pair m_t = (m/2) k / (1 + k), i.e. m_t = m_eff k / (1 + k) in both cases (not m_eff / (1 + m_eff r^2/I)
    for the pair: both disks turn). While the contact sticks, zeta' = u and
    m_t u' = -k_t zeta - c_t u (c_t = m_eff gamma_t): u'' + g u' + omega_t^2 u = 0 with omega_t^2 = k_t / m_t,
    g = c_t / m_t = gamma_t (1 + 1/k), from u(0) = u0, zeta(0) = 0, so u'(0) = -g u0:

        u(t) = u0 exp(-g t / 2) [cos(w_d t) - g / (2 w_d) sin(w_d t)],   w_d = sqrt(omega_t^2 - g^2 / 4),

    for the normal contact's duration t_c = Scene.contact_time(kind) (the normal motion is not coupled to
    the tangential one while the cap is not reached; for a pair the line of centres turns during the contact,
    a correction of relative order v_n / (2 r omega_t)). Returns ``ratio`` = u(t_c) / u0, ``du_ratio`` =
    u'(t_c) / u0 [1/s] (the tangential force at the end, m_t u'), ``g`` [1/s], ``omega_t`` [rad/s],
    ``m_t`` [g] and ``t_c`` [s]; the disk's spin change follows from W' = -r F / I.
    """
    k = scene.inertia_factor
    m_t = scene.m_eff(kind) * k / (1.0 + k)
    k_t = config.tangential_stiffness_ratio * scene.stiffness
    g = scene.m_eff(kind) * config.tangential_damping_ratio * scene.gamma_n / m_t
    w_t = math.sqrt(k_t / m_t)
    w_d = math.sqrt(w_t * w_t - g * g / 4.0)
    tc = scene.contact_time(kind)
    decay = math.exp(-g * tc / 2.0)
    c, s = math.cos(w_d * tc), math.sin(w_d * tc)
    return {"ratio": decay * (c - g / (2.0 * w_d) * s), "du_ratio": decay * (-g * c + (g * g / (4.0 * w_d) - w_d) * s),
            "g": g, "omega_t": w_t, "m_t": m_t, "t_c": tc}

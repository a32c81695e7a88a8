"""A minimal hand-written numba loop of the soft-disk engine's laws: the yardstick of ``swirl bench kernel``. CGS.

What a researcher would write by hand for one system in the swirled dish, nothing more: structure-of-arrays
state (x, y, angle; vx, vy, spin), scalar coefficients (one disk size, one mass), its own Verlet list
(pairs within 2 r + skin, rebuilt when some disk moved more than skin/2 in the dish frame: the engine's rule,
so the same pairs are listed at the same steps), a cell list to build it, one pass over the pairs that adds
each force to both disks, one wall row per disk, velocity Verlet. No guards, no recording, no batching, no
per-disk coefficient arrays.

The laws are the paper's (``viscous``: F_N = Y xi - m_eff gamma_N v_n, F_T = -sign(v_rel) min(m_eff gamma_T
|v_rel|, mu |F_N|)) and Cundall-Strack's (``spring``: reference_dem.dem.laws.cundall_strack, the "total"
Coulomb rule), written out with the same expressions as reference_dem.dem.laws, so that the forces equal the
engine's to round-off (the benchmark checks it). ``coef`` is the float array of :data:`COEF` names.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from reference_dem.kernel_cache import njit_cached

# Cached on disk as the engine's kernels are: torn cache files removed, none under a code-changing NUMBA_* setting.
jit = njit_cached(numba, error_model="numpy", fastmath=False)
inline = njit_cached(numba, error_model="numpy", inline="always")

#: The coefficient vector's entries, in order (see :func:`coefficients`).
COEF = ("r", "inner", "inv_m", "inv_i", "y", "cn_d", "cn_w", "ct_d", "ct_w", "mu_d", "mu_w", "kt", "dt", "skin",
        "amp", "samp", "omega")
R, INNER, INV_M, INV_I, Y, CN_D, CN_W, CT_D, CT_W, MU_D, MU_W, KT, DT, SKIN, AMP, SAMP, OMEGA = range(len(COEF))


def coefficients(scene, config, tangential_coef) -> np.ndarray:  # noqa: ANN001
    """The coefficient vector of one Scene under a DemConfig (the engine's own expressions: Scene.m_eff,
    the laws' ``coefficients``); ``tangential_coef(kind)`` gives the tangential law's dict per kind."""
    d, w = tangential_coef("disk"), tangential_coef("wall")
    c = np.zeros(len(COEF))
    c[R], c[INNER] = scene.disk_radius, scene.dish_radius - scene.disk_radius
    c[INV_M], c[INV_I] = 1.0 / scene.mass, 1.0 / scene.inertia
    c[Y], c[CN_D], c[CN_W] = scene.stiffness, scene.m_eff("disk") * scene.gamma_n, scene.m_eff("wall") * scene.gamma_n
    c[CT_D], c[CT_W], c[MU_D], c[MU_W] = d["c_t"], w["c_t"], d["mu"], w["mu"]
    c[KT], c[DT], c[SKIN] = d.get("k_t", 0.0), config.dt, config.skin
    c[AMP], c[SAMP], c[OMEGA] = scene.amplitude, scene.sense * scene.amplitude, scene.omega
    return c


@jit
def build(x, y, xd, yd, c, refx, refy, pi, pj):
    """Pairs within 2 r + skin (cell list, cells of that size); dish-frame reference positions stored.
    Returns the pair count (-1 if pi/pj are too short)."""
    n = len(x)
    reach = 2.0 * c[R] + c[SKIN]
    xmin, ymin, xmax, ymax = 1e300, 1e300, -1e300, -1e300
    for i in range(n):
        refx[i], refy[i] = x[i] - xd, y[i] - yd
        xmin, xmax = min(xmin, refx[i]), max(xmax, refx[i])
        ymin, ymax = min(ymin, refy[i]), max(ymax, refy[i])
    nx = max(1, int((xmax - xmin) / reach) + 1)
    ny = max(1, int((ymax - ymin) / reach) + 1)
    head = np.full(nx * ny, -1, np.int64)
    nxt = np.empty(n, np.int64)
    cell = np.empty(n, np.int64)
    for i in range(n):
        a = min(int((refx[i] - xmin) / reach), nx - 1)
        b = min(int((refy[i] - ymin) / reach), ny - 1)
        cell[i] = a * ny + b
        nxt[i] = head[cell[i]]
        head[cell[i]] = i
    r2 = reach * reach
    k = 0
    for i in range(n):
        a0, b0 = cell[i] // ny, cell[i] % ny
        for a in range(max(a0 - 1, 0), min(a0 + 2, nx)):
            for b in range(max(b0 - 1, 0), min(b0 + 2, ny)):
                j = head[a * ny + b]
                while j >= 0:
                    if j > i:
                        dx, dy = refx[i] - refx[j], refy[i] - refy[j]
                        if dx * dx + dy * dy < r2:
                            if k >= len(pi):
                                return -1
                            pi[k], pj[k] = i, j
                            k += 1
                    j = nxt[j]
    return k


@jit
def _dish(t, c):
    co, sn = math.cos(c[OMEGA] * t), math.sin(c[OMEGA] * t)
    return c[AMP] * co, c[SAMP] * sn, -(c[AMP] * c[OMEGA]) * sn, c[SAMP] * c[OMEGA] * co


@jit
def _stale(x, y, xd, yd, refx, refy, lim2):
    for i in range(len(x)):
        dx, dy = x[i] - xd - refx[i], y[i] - yd - refy[i]
        if dx * dx + dy * dy > lim2:
            return True
    return False


@jit
def viscous_forces(t, x, y, vx, vy, w, ax, ay, aw, c, refx, refy, pi, pj, npairs):
    """Accelerations of the paper's laws into ax, ay, aw (list checked and rebuilt first). Returns the pair
    count (changed by a rebuild: pi, pj are refilled in place)."""
    xd, yd, vxd, vyd = _dish(t, c)
    n = len(x)
    if _stale(x, y, xd, yd, refx, refy, (0.5 * c[SKIN]) ** 2):
        npairs = build(x, y, xd, yd, c, refx, refy, pi, pj)
    r, yy, cn, ct, mu = c[R], c[Y], c[CN_D], c[CT_D], c[MU_D]
    touch2 = 4.0 * r * r
    for i in range(n):
        ax[i], ay[i], aw[i] = 0.0, 0.0, 0.0
    for p in range(npairs):
        i, j = pi[p], pj[p]
        dx, dy = x[i] - x[j], y[i] - y[j]
        d2 = dx * dx + dy * dy
        if d2 < touch2:
            dist = math.sqrt(d2)
            xi = 2.0 * r - dist
            nx, ny = dx / dist, dy / dist
            dvx, dvy = vx[i] - vx[j], vy[i] - vy[j]
            vn = dvx * nx + dvy * ny
            fn = yy * xi - cn * vn
            vt = dvy * nx - dvx * ny - r * (w[i] + w[j])
            cap = mu * abs(fn)
            ft = min(max(-ct * vt, -cap), cap)
            fx, fy = fn * nx - ft * ny, fn * ny + ft * nx
            ax[i] += fx
            ay[i] += fy
            ax[j] -= fx
            ay[j] -= fy
            aw[i] += (-r) * ft
            aw[j] += (-r) * ft
    cn, ct, mu, inner = c[CN_W], c[CT_W], c[MU_W], c[INNER]
    for i in range(n):
        dx, dy = xd - x[i], yd - y[i]
        d2 = dx * dx + dy * dy
        if d2 > inner * inner:
            dist = math.sqrt(d2)
            xi = dist - inner
            nx, ny = dx / dist, dy / dist
            dvx, dvy = vx[i] - vxd, vy[i] - vyd
            vn = dvx * nx + dvy * ny
            fn = yy * xi - cn * vn
            vt = dvy * nx - dvx * ny - r * w[i]
            cap = mu * abs(fn)
            ft = min(max(-ct * vt, -cap), cap)
            ax[i] += fn * nx - ft * ny
            ay[i] += fn * ny + ft * nx
            aw[i] += (-r) * ft
        ax[i] *= c[INV_M]
        ay[i] *= c[INV_M]
        aw[i] *= c[INV_I]
    return npairs


@inline
def _drift(x, y, th, vx, vy, w, ax, ay, aw, pvx, pvy, pw, dt):
    """Verlet's first half: q += dt v + dt^2/2 a and the predicted velocity v + dt a (the engine's expressions)."""
    h = 0.5 * dt * dt
    for i in range(len(x)):
        x[i] += dt * vx[i] + h * ax[i]
        y[i] += dt * vy[i] + h * ay[i]
        th[i] += dt * w[i] + h * aw[i]
        pvx[i], pvy[i], pw[i] = vx[i] + dt * ax[i], vy[i] + dt * ay[i], w[i] + dt * aw[i]


@inline
def _kick(vx, vy, w, ax, ay, aw, bx, by, bw, dt):
    """Verlet's second half: v += dt/2 (a + a_new), a = a_new."""
    hd = 0.5 * dt
    for i in range(len(vx)):
        vx[i] += hd * (ax[i] + bx[i])
        vy[i] += hd * (ay[i] + by[i])
        w[i] += hd * (aw[i] + bw[i])
        ax[i], ay[i], aw[i] = bx[i], by[i], bw[i]


@jit
def viscous_run(k0, k1, x, y, th, vx, vy, w, ax, ay, aw, c, refx, refy, pi, pj, npairs):
    """Velocity-Verlet steps k0+1..k1 (a holds a(t_k0) on entry, as in the engine). Returns the pair count."""
    n, dt = len(x), c[DT]
    pvx, pvy, pw, bx, by, bw = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for k in range(k0 + 1, k1 + 1):
        _drift(x, y, th, vx, vy, w, ax, ay, aw, pvx, pvy, pw, dt)
        npairs = viscous_forces(k * dt, x, y, pvx, pvy, pw, bx, by, bw, c, refx, refy, pi, pj, npairs)
        _kick(vx, vy, w, ax, ay, aw, bx, by, bw, dt)
    return npairs


@jit
def viscous_repeat(reps, t, x, y, vx, vy, w, ax, ay, aw, c, refx, refy, pi, pj, npairs):
    """``reps`` force evaluations at one state (the benchmark's force-only timing)."""
    for _ in range(reps):
        npairs = viscous_forces(t, x, y, vx, vy, w, ax, ay, aw, c, refx, refy, pi, pj, npairs)
    return npairs


# ---- Cundall-Strack (``spring``, the "total" Coulomb rule) ------------------------------------------------
@jit
def _spring(vt, disp, fn, xi, vn, zeta, touch, dt, kt, ct, mu):
    """reference_dem.dem.laws.cundall_strack written out: (F_T, new zeta)."""
    z = zeta + disp * max(touch, xi / max(vn * -dt, xi))
    cap = mu * abs(fn)
    dash = ct * vt
    z = min(max(z, (-cap - dash) / kt), (cap - dash) / kt)
    return min(max(-kt * z - dash, -cap), cap), z


@jit
def spring_remap(n, pi, pj, npairs, st, ni, nj, nnew, nst):
    """The state rows (zeta, touching) of the old pairs carried to the new list by (i, j); new pairs get 0.
    Both lists are grouped by i in increasing order (the cell list's loop), so each disk's old rows are a run."""
    start = np.full(n + 1, -1, np.int64)
    for p in range(npairs - 1, -1, -1):
        start[pi[p]] = p
    for b in range(nnew):
        nst[b, 0], nst[b, 1] = 0.0, 0.0
        p = start[ni[b]]
        if p >= 0:
            while p < npairs and pi[p] == ni[b]:
                if pj[p] == nj[b]:
                    nst[b, 0], nst[b, 1] = st[p, 0], st[p, 1]
                    break
                p += 1


@jit
def spring_forces(t, x, y, th, vx, vy, w, ax, ay, aw, c, refx, refy, pi, pj, npairs, st, wst, xc, yc, thc,
                  dcur, write):
    """Accelerations of the spring-dashpot normal law and Cundall-Strack's tangential law; ``st`` (P, 2) /
    ``wst`` (N, 2) the pairs' / walls' committed (zeta, touching), ``xc, yc, thc`` and ``dcur`` = (xd, yd) the
    positions at the last accepted evaluation; ``write``: this evaluation is accepted (state and positions
    stored). Returns the pair count; the pair and state arrays are refilled in place at a rebuild."""
    xd, yd, vxd, vyd = _dish(t, c)
    n = len(x)
    if _stale(x, y, xd, yd, refx, refy, (0.5 * c[SKIN]) ** 2):
        oi, oj, ost = pi[:npairs].copy(), pj[:npairs].copy(), st[:npairs].copy()
        nn = build(x, y, xd, yd, c, refx, refy, pi, pj)
        spring_remap(n, oi, oj, npairs, ost, pi, pj, nn, st)
        npairs = nn
    r, yy, cn, ct, mu, kt, dt = c[R], c[Y], c[CN_D], c[CT_D], c[MU_D], c[KT], c[DT]
    touch2 = 4.0 * r * r
    for i in range(n):
        ax[i], ay[i], aw[i] = 0.0, 0.0, 0.0
    for p in range(npairs):
        i, j = pi[p], pj[p]
        dx, dy = x[i] - x[j], y[i] - y[j]
        d2 = dx * dx + dy * dy
        xi = -1.0
        if d2 < touch2:
            dist = math.sqrt(d2)
            xi = 2.0 * r - dist
        if xi > 0:
            nx, ny = dx / dist, dy / dist
            dvx, dvy = vx[i] - vx[j], vy[i] - vy[j]
            vn = dvx * nx + dvy * ny
            fn = yy * xi - cn * vn
            vt = dvy * nx - dvx * ny - r * (w[i] + w[j])
            ddx, ddy = (x[i] - xc[i]) - (x[j] - xc[j]), (y[i] - yc[i]) - (y[j] - yc[j])
            disp = ddy * nx - ddx * ny - r * ((th[i] - thc[i]) + (th[j] - thc[j]))
            ft, z = _spring(vt, disp, fn, xi, vn, st[p, 0], st[p, 1], dt, kt, ct, mu)
            if write:
                st[p, 0], st[p, 1] = z, 1.0
            fx, fy = fn * nx - ft * ny, fn * ny + ft * nx
            ax[i] += fx
            ay[i] += fy
            ax[j] -= fx
            ay[j] -= fy
            aw[i] += (-r) * ft
            aw[j] += (-r) * ft
        elif write:
            st[p, 0], st[p, 1] = 0.0, 0.0
    cn, ct, mu, inner = c[CN_W], c[CT_W], c[MU_W], c[INNER]
    for i in range(n):
        dx, dy = xd - x[i], yd - y[i]
        d2 = dx * dx + dy * dy
        xi = -1.0
        if d2 > inner * inner:
            dist = math.sqrt(d2)
            xi = dist - inner
        if xi > 0:
            nx, ny = dx / dist, dy / dist
            dvx, dvy = vx[i] - vxd, vy[i] - vyd
            vn = dvx * nx + dvy * ny
            fn = yy * xi - cn * vn
            vt = dvy * nx - dvx * ny - r * w[i]
            ddx, ddy = (x[i] - xc[i]) - (xd - dcur[0]), (y[i] - yc[i]) - (yd - dcur[1])
            disp = ddy * nx - ddx * ny - r * (th[i] - thc[i])
            ft, z = _spring(vt, disp, fn, xi, vn, wst[i, 0], wst[i, 1], dt, kt, ct, mu)
            if write:
                wst[i, 0], wst[i, 1] = z, 1.0
            ax[i] += fn * nx - ft * ny
            ay[i] += fn * ny + ft * nx
            aw[i] += (-r) * ft
        elif write:
            wst[i, 0], wst[i, 1] = 0.0, 0.0
        ax[i] *= c[INV_M]
        ay[i] *= c[INV_M]
        aw[i] *= c[INV_I]
    if write:
        for i in range(n):
            xc[i], yc[i], thc[i] = x[i], y[i], th[i]
        dcur[0], dcur[1] = xd, yd
    return npairs


@jit
def spring_run(k0, k1, x, y, th, vx, vy, w, ax, ay, aw, c, refx, refy, pi, pj, npairs, st, wst, xc, yc, thc,
               dcur):
    """Velocity-Verlet steps k0+1..k1 of the spring law (every step accepted). Returns the pair count."""
    n, dt = len(x), c[DT]
    pvx, pvy, pw, bx, by, bw = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for k in range(k0 + 1, k1 + 1):
        _drift(x, y, th, vx, vy, w, ax, ay, aw, pvx, pvy, pw, dt)
        npairs = spring_forces(k * dt, x, y, th, pvx, pvy, pw, bx, by, bw, c, refx, refy, pi, pj, npairs, st, wst,
                               xc, yc, thc, dcur, True)
        _kick(vx, vy, w, ax, ay, aw, bx, by, bw, dt)
    return npairs


@jit
def spring_repeat(reps, t, x, y, th, vx, vy, w, ax, ay, aw, c, refx, refy, pi, pj, npairs, st, wst, xc, yc, thc,
                  dcur):
    """``reps`` trial force evaluations (state not written) at one state."""
    for _ in range(reps):
        npairs = spring_forces(t, x, y, th, vx, vy, w, ax, ay, aw, c, refx, refy, pi, pj, npairs, st, wst, xc, yc,
                               thc, dcur, False)
    return npairs

"""The compiled floor: :mod:`..floor`'s 3-D contacts and Verlet loop as numba kernels. CGS units.

The same model and laws as the numpy floor (its module docstring): the kernels call the registered laws'
pointwise functions compiled by numba (the normal law, the viscous law on |u|, the Cundall-Strack scalar rule
along the trial force for the tangential and the sds rolling springs), so there is one law set.

Pairs come from the planar engine's Verlet neighbour list (:mod:`.pairs`: ``build_pairs``, its brute force /
cell list switch, and ``remap_state``, which carries each pair's spring state by its key (i, j) through a
rebuild), with the numpy floor's rule: built from the in-plane positions in the dish frame, every pair with
|d_xy| < R_i + R_j + skin, rebuilt when some sphere moved more than skin / 2 in the plane since the last build.
In-plane distances suffice and the skin needs no margin for z: |d| >= |d_xy| for any two centres, so a pair
touching in 3-D (|d| < R_i + R_j) has |d_xy| < R_i + R_j and is listed, whatever the spheres' heights (a hop
only takes a listed pair out of contact). The list is a superset of the touching pairs, sorted by (i, j), so
the forces are the all-pairs loop's to the bit (tests/dem/test_floor_compiled.py: the default skin, a skin
rebuilding every few steps, and one that lists every pair of the dish, over a run of forming and breaking
contacts with the spring's history).

Each sphere's forces are summed in its rows' order (its pairs by (i, j), then wall, then floor), not
:func:`numpy.bincount`'s, so the compiled and numpy floors agree to round-off, not bit for bit. The per-row
arithmetic is in helpers of scalars only (``row`` and ``history``): a helper taking the state arrays is a call
that passes every array's fields, which cost 60-150 ns a row at N = 37 (bench_floor.md).

This file is a template, as :mod:`.rowloop` is for the plane: :mod:`.floor_build` writes one module per law set
(normal law, tangential law, and the flags SPRING, ROLLING, FRICTION) made of this file's text with the block
between the ``# ---- law set`` markers replaced, and numba caches its compiled kernels on disk (the planar
kernels' :func:`.build.cache_dir`), so only the first process on a machine compiles them. The stubs below are
never compiled.

Arrays: q, v, a (M, 6) = (x, y, z, theta) and (v, w); per kind (0 pair, 1 wall, 2 floor) and sphere the law
coefficients ``co`` (3, 6, M) = (Y, c_n, c_t, mu, k_t, R); the rolling spring's ``ro`` (3, M) = (k_r, c_r, mu_r);
the list: pi, pj (P_cap,) int, ``ref`` (M, 2) the in-plane dish-frame positions at the last build, ``nl`` =
[listed pairs, builds, built (0/1)]; spring state (2, P_cap, 4) per listed pair and (2, M, 4) per wall, floor
and rolling row = elongation xyz, touching, the halves [parity] committed and [1 - parity] trial, swapped
after each accepted step; ``qc`` (M, 6) and ``dc`` (S, 2) the accepted step's bodies.
"""

from __future__ import annotations

import math

import numpy as np

from reference_dem.dem.compiled.kernels import dish_all
from reference_dem.dem.compiled.pairs import BRUTE_MAX_N, build_pairs, remap_state

#: Guard codes (0: all well), in the numpy floor's order.
NAN, OFF_FLOOR, FLOOR_DEEP, ESCAPE, WALL_DEEP, PAIR_DEEP = 1, 2, 3, 4, 5, 6

# ---- law set (replaced per law set by floor_build.py) ----
#: The tangential law is the Cundall-Strack spring (else the viscous law), the sds rolling spring is on, some
#: row has friction: compile-time constants (numba freezes a module's globals), so a law set compiles only its
#: own branches.
SPRING = ROLLING = FRICTION = False
#: Gravity [cm/s^2] along -z (..floor_config.GRAVITY, written into the generated module as a number).
GRAVITY = 981.0


def jit(fn):  # noqa: ANN001, ANN201 - the stub: the generated module's is numba.njit(cache=True, error_model="numpy")
    return fn


#: The stub of the generated module's jit with inline="always" (inlined in numba's IR: no call, the same numbers).
inline = jit


#: The laws' compiled pointwise functions (normal law, viscous law on |u|, the spring's scalar Coulomb rule).
normal = tangential = rule = None
# ---- end law set ----


@jit
def history(z0x, z0y, z0z, touch, nx, ny, nz, ux, uy, uz, dx, dy, dz, fn, xi, vn, k, c, mu, dt):
    # laws of floor.history_step, one row: turn, add the displacement, cap along the trial force
    zn = z0x * nx + z0y * ny + z0z * nz
    px, py, pz = z0x - zn * nx, z0y - zn * ny, z0z - zn * nz
    lp = math.sqrt(px * px + py * py + pz * pz)
    sc = math.sqrt(z0x * z0x + z0y * z0y + z0z * z0z) / lp if lp > 0 else 0.0
    dn = dx * nx + dy * ny + dz * nz
    frac = max(touch, xi / max(vn * -dt, xi))
    zx, zy, zz = px * sc + (dx - dn * nx) * frac, py * sc + (dy - dn * ny) * frac, pz * sc + (dz - dn * nz) * frac
    tx, ty, tz = -k * zx - c * ux, -k * zy - c * uy, -k * zz - c * uz
    size = math.sqrt(tx * tx + ty * ty + tz * tz)
    inv = 1.0 / size if size > 0 else 0.0
    ex, ey, ez = tx * inv, ty * inv, tz * inv
    ze = zx * ex + zy * ey + zz * ez
    fe, zen = rule(ux * ex + uy * ey + uz * ez, 0.0, fn, xi, vn, ze, 1.0, dt, k, c, mu)
    return fe * ex, fe * ey, fe * ez, zx + (zen - ze) * ex, zy + (zen - ze) * ey, zz + (zen - ze) * ez

@jit
def history_floor(z0x, z0y, touch, ux, uy, dx, dy, fn, xi, vn, k, c, mu, dt):
    # history() at n = e_z with the terms that are exact zeros dropped (a floor row's elongation and u have
    # no z component: history() itself writes them 0), so the same numbers: no turn (|z0| / |z0| = 1)
    frac = max(touch, xi / max(vn * -dt, xi))
    zx, zy = z0x + dx * frac, z0y + dy * frac
    tx, ty = -k * zx - c * ux, -k * zy - c * uy
    size = math.sqrt(tx * tx + ty * ty)
    inv = 1.0 / size if size > 0 else 0.0
    ex, ey = tx * inv, ty * inv
    ze = zx * ex + zy * ey
    fe, zen = rule(ux * ex + uy * ey, 0.0, fn, xi, vn, ze, 1.0, dt, k, c, mu)
    return fe * ex, fe * ey, zx + (zen - ze) * ex, zy + (zen - ze) * ey

@jit
def floor_row(xi, dvx, dvy, dvz, rwx, rwy, ddx, ddy, ax, ay, z0x, z0y, touch, y, c_n, c_t, mu, k_t, dt):
    """row() at n = e_z (exact zeros dropped): (F (3), n x F_T (2; its z is 0), elongation (2), F_N, v_n)."""
    vn = dvz
    fn = normal(xi, vn, y, c_n)
    fx, fy, fz = 0.0, 0.0, fn
    kx = ky = zx = zy = 0.0
    if FRICTION:
        ux, uy = dvx - rwy, dvy + rwx
        if SPRING:
            gx, gy, zx, zy = history_floor(z0x, z0y, touch, ux, uy, ddx - ay, ddy + ax, fn, xi, vn, k_t, c_t,
                                           mu, dt)
        else:
            size = math.sqrt(ux * ux + uy * uy)
            mag = tangential(size, fn, c_t, mu)
            s = mag / size if size > 0 else 0.0
            gx, gy = ux * s, uy * s
        fx, fy = gx, gy
        kx, ky = -gy, gx
    return fx, fy, fz, kx, ky, zx, zy, fn, vn

@jit
def row(nx, ny, nz, xi, dvx, dvy, dvz, rwx, rwy, rwz, ddx, ddy, ddz, ax, ay, az, z0x, z0y, z0z, touch, y, c_n,
        c_t, mu, k_t, dt):
    """One touching row: (F on i (3), n x F_T (3), the spring's new elongation (3), F_N). ``dv`` v_i - v_j,
    ``rw`` R_i w_i + R_j w_j, ``dd`` the centres' relative displacement and ``a`` R_i dtheta_i + R_j dtheta_j
    since the accepted step, ``z0``, ``touch`` the committed spring; coefficients of the row's kind."""
    vn = dvx * nx + dvy * ny + dvz * nz
    fn = normal(xi, vn, y, c_n)
    fx, fy, fz = fn * nx, fn * ny, fn * nz
    kx = ky = kz = zx = zy = zz = 0.0
    if FRICTION:
        cx = dvx - (rwy * nz - rwz * ny)
        cy = dvy - (rwz * nx - rwx * nz)
        cz = dvz - (rwx * ny - rwy * nx)
        cn = cx * nx + cy * ny + cz * nz
        ux, uy, uz = cx - cn * nx, cy - cn * ny, cz - cn * nz
        if SPRING:
            gx, gy, gz, zx, zy, zz = history(z0x, z0y, z0z, touch, nx, ny, nz, ux, uy, uz,
                                             ddx - (ay * nz - az * ny), ddy - (az * nx - ax * nz),
                                             ddz - (ax * ny - ay * nx), fn, xi, vn, k_t, c_t, mu, dt)
        else:
            size = math.sqrt(ux * ux + uy * uy + uz * uz)
            mag = tangential(size, fn, c_t, mu)
            s = mag / size if size > 0 else 0.0
            gx, gy, gz = ux * s, uy * s, uz * s
        fx, fy, fz = fx + gx, fy + gy, fz + gz
        kx, ky, kz = ny * gz - nz * gy, nz * gx - nx * gz, nx * gy - ny * gx  # n x F_T
    return fx, fy, fz, kx, ky, kz, zx, zy, zz, fn, vn

@inline
def add_row(out, i, ri, fx, fy, fz, kx, ky, kz, st, r, zx, zy, zz):
    """A touching pair or wall row r of sphere i: its spring's new elongation z and touching flag into st[r],
    its force F and torque -R_i n x F_T onto out[i] (a pair's partner j gets its own share after)."""
    if SPRING:
        st[r, 0], st[r, 1], st[r, 2], st[r, 3] = zx, zy, zz, 1.0
    out[i, 0] += fx
    out[i, 1] += fy
    out[i, 2] += fz
    out[i, 3] += -ri * kx
    out[i, 4] += -ri * ky
    out[i, 5] += -ri * kz


@jit
def accel(q, v, out, offsets, inv_m, inv_i, inner, dish, pi, pj, nl, co, ro, dt, qc, dc,
          pold, pnew, wold, wnew, fold, fnew, rold, rnew):
    """a(t, q, v) into ``out`` (M, 6); ``dish`` (S, 4) the dishes at t (kernels.dish_all); the springs' trial
    state into the ``new`` halves."""
    out[:] = 0.0
    # ---- the listed pairs (sorted by (i, j): each sphere's pairs come before its wall and floor rows) ----
    for p in range(nl[0]):
        i, j = pi[p], pj[p]
        dx, dy, dz = q[i, 0] - q[j, 0], q[i, 1] - q[j, 1], q[i, 2] - q[j, 2]
        ri, rj = co[0, 5, i], co[0, 5, j]
        rs = ri + rj
        d2 = dx * dx + dy * dy + dz * dz
        if d2 >= rs * rs:
            if SPRING:  # an open pair's spring is deleted (only the spring reads the pair state)
                pnew[p, 0] = pnew[p, 1] = pnew[p, 2] = pnew[p, 3] = 0.0
            continue
        dist = math.sqrt(d2)
        ddx = ddy = ddz = ax = ay = az = 0.0
        if SPRING:
            ddx = (q[i, 0] - qc[i, 0]) - (q[j, 0] - qc[j, 0])
            ddy = (q[i, 1] - qc[i, 1]) - (q[j, 1] - qc[j, 1])
            ddz = (q[i, 2] - qc[i, 2]) - (q[j, 2] - qc[j, 2])
            ax = ri * (q[i, 3] - qc[i, 3]) + rj * (q[j, 3] - qc[j, 3])
            ay = ri * (q[i, 4] - qc[i, 4]) + rj * (q[j, 4] - qc[j, 4])
            az = ri * (q[i, 5] - qc[i, 5]) + rj * (q[j, 5] - qc[j, 5])
        fx, fy, fz, kx, ky, kz, zx, zy, zz, _, _ = row(
            dx / dist, dy / dist, dz / dist, rs - dist, v[i, 0] - v[j, 0], v[i, 1] - v[j, 1], v[i, 2] - v[j, 2],
            ri * v[i, 3] + rj * v[j, 3], ri * v[i, 4] + rj * v[j, 4], ri * v[i, 5] + rj * v[j, 5], ddx, ddy, ddz,
            ax, ay, az, pold[p, 0], pold[p, 1], pold[p, 2], pold[p, 3], co[0, 0, i], co[0, 1, i], co[0, 2, i],
            co[0, 3, i], co[0, 4, i], dt)
        add_row(out, i, ri, fx, fy, fz, kx, ky, kz, pnew, p, zx, zy, zz)
        out[j, 3] -= rj * kx
        out[j, 4] -= rj * ky
        out[j, 5] -= rj * kz
        out[j, 0] -= fx
        out[j, 1] -= fy
        out[j, 2] -= fz
    # ---- per sphere: the wall (horizontal normal, moving with the dish), then the floor (n = e_z) ----
    for s in range(len(offsets) - 1):
        xd, yd, vdx, vdy = dish[s, 0], dish[s, 1], dish[s, 2], dish[s, 3]
        ddx, ddy = xd - dc[s, 0], yd - dc[s, 1]
        for i in range(offsets[s], offsets[s + 1]):
            ri = co[1, 5, i]
            sx = sy = sz = 0.0
            if SPRING or ROLLING:
                sx, sy, sz = q[i, 3] - qc[i, 3], q[i, 4] - qc[i, 4], q[i, 5] - qc[i, 5]
            rx, ry = xd - q[i, 0], yd - q[i, 1]
            rho = math.sqrt(rx * rx + ry * ry)
            xi = rho - inner[i]
            if xi > 0:
                fx, fy, fz, kx, ky, kz, zx, zy, zz, _, _ = row(
                    rx / rho, ry / rho, 0.0, xi, v[i, 0] - vdx, v[i, 1] - vdy, v[i, 2] - 0.0,
                    ri * v[i, 3] + 0.0 * 0.0, ri * v[i, 4] + 0.0 * 0.0, ri * v[i, 5] + 0.0 * 0.0,
                    (q[i, 0] - qc[i, 0]) - ddx, (q[i, 1] - qc[i, 1]) - ddy, (q[i, 2] - qc[i, 2]) - 0.0,
                    ri * sx + 0.0 * 0.0, ri * sy + 0.0 * 0.0, ri * sz + 0.0 * 0.0,
                    wold[i, 0], wold[i, 1], wold[i, 2], wold[i, 3], co[1, 0, i], co[1, 1, i], co[1, 2, i],
                    co[1, 3, i], co[1, 4, i], dt)
                add_row(out, i, ri, fx, fy, fz, kx, ky, kz, wnew, i, zx, zy, zz)
            else:
                wnew[i, 0] = wnew[i, 1] = wnew[i, 2] = wnew[i, 3] = 0.0
            ri = co[2, 5, i]
            xi = ri - q[i, 2]
            if xi > 0:
                fx, fy, fz, kx, ky, zx, zy, fn, vn = floor_row(
                    xi, v[i, 0] - vdx, v[i, 1] - vdy, v[i, 2], ri * v[i, 3], ri * v[i, 4],
                    (q[i, 0] - qc[i, 0]) - ddx, (q[i, 1] - qc[i, 1]) - ddy, ri * sx, ri * sy,
                    fold[i, 0], fold[i, 1], fold[i, 3], co[2, 0, i], co[2, 1, i], co[2, 2, i], co[2, 3, i],
                    co[2, 4, i], dt)
                if SPRING:
                    fnew[i, 0], fnew[i, 1], fnew[i, 2], fnew[i, 3] = zx, zy, 0.0, 1.0
                tix, tiy = -ri * kx, -ri * ky
                if ROLLING and FRICTION:  # n = e_z: u_r = R w x n = R (w_y, -w_x, 0), the same for the turn
                    hx, hy, zx, zy = history_floor(rold[i, 0], rold[i, 1], rold[i, 3], ri * v[i, 4], ri * -v[i, 3],
                                                   ri * sy, ri * -sx, fn, xi, vn, ro[0, i], ro[1, i], ro[2, i], dt)
                    rnew[i, 0], rnew[i, 1], rnew[i, 2], rnew[i, 3] = zx, zy, 0.0, 1.0
                    tix += ri * -hy  # R n x F_r
                    tiy += ri * hx
                out[i, 0] += fx
                out[i, 1] += fy
                out[i, 2] += fz
                out[i, 3] += tix
                out[i, 4] += tiy
            else:
                fnew[i, 0] = fnew[i, 1] = fnew[i, 2] = fnew[i, 3] = 0.0
                rnew[i, 0] = rnew[i, 1] = rnew[i, 2] = rnew[i, 3] = 0.0
    for i in range(q.shape[0]):
        for c in range(3):
            out[i, c] *= inv_m[i]
            out[i, 3 + c] *= inv_i[i]
        out[i, 2] -= GRAVITY

@jit
def update_list(q, offsets, radius, dish, skin, ref, nl, pi, pj, pst, parity):
    """Rebuild the list if it was never built or some sphere moved more than skin / 2 in the plane of its
    dish's frame since the last build (the numpy NeighbourList's rule); the committed pair springs follow
    their pairs (``remap_state``), the trial half is rewritten by the next evaluation. Returns (pi, pj, pst)."""
    m = q.shape[0]
    if m < 2:
        return pi, pj, pst
    rebuild = nl[2] == 0
    lim2 = (0.5 * skin) ** 2
    for s in range(len(offsets) - 1):
        xd, yd = dish[s, 0], dish[s, 1]
        for i in range(offsets[s], offsets[s + 1]):
            dx, dy = q[i, 0] - xd - ref[i, 0], q[i, 1] - yd - ref[i, 1]
            if dx * dx + dy * dy > lim2:
                rebuild = True
    if not rebuild:
        return pi, pj, pst
    for s in range(len(offsets) - 1):
        for i in range(offsets[s], offsets[s + 1]):
            ref[i, 0], ref[i, 1] = q[i, 0] - dish[s, 0], q[i, 1] - dish[s, 1]
    ni, nj, nn = build_pairs(ref[:, 0], ref[:, 1], offsets, radius, skin, len(pi), BRUTE_MAX_N)
    if SPRING:
        kept = remap_state(pi, pj, nl[0], ni, nj, nn, pst[parity[0]], m)
        new = np.zeros((2, kept.shape[0], 4))
        new[parity[0]] = kept
        pst = new
    elif pst.shape[1] < len(ni):
        pst = np.zeros((2, len(ni), 4))
    nl[0], nl[2] = nn, 1
    nl[1] += 1
    return ni, nj, pst

@jit
def guard(t, q, v, offsets, drive, omega, escape2, inner, max_depth, radius, pi, pj, n_pairs):
    m = q.shape[0]
    for i in range(m):
        for c in range(6):
            if not (math.isfinite(q[i, c]) and math.isfinite(v[i, c])):
                return NAN, i, -1, 0.0
    for i in range(m):
        if abs(q[i, 2] - radius[i]) > radius[i]:
            return OFF_FLOOR, i, -1, q[i, 2]
    for i in range(m):
        if radius[i] - q[i, 2] > max_depth[i]:
            return FLOOR_DEEP, i, -1, radius[i] - q[i, 2]
    for check in (ESCAPE, WALL_DEEP):  # every sphere's escape first, then the walls (the numpy order)
        for s in range(len(omega)):
            xd, yd = drive[s, 0] * math.cos(omega[s] * t), drive[s, 1] * math.sin(omega[s] * t)
            for i in range(offsets[s], offsets[s + 1]):
                rx, ry = q[i, 0] - xd, q[i, 1] - yd
                if check == ESCAPE and rx * rx + ry * ry > escape2[i]:
                    return ESCAPE, i, -1, 0.0
                if check == WALL_DEEP and math.sqrt(rx * rx + ry * ry) - inner[i] > max_depth[i]:
                    return WALL_DEEP, i, -1, math.sqrt(rx * rx + ry * ry) - inner[i]
    for p in range(n_pairs):  # every overlapping pair is listed, in (i, j) order: the all-pairs order
        i, j = pi[p], pj[p]
        dx, dy, dz = q[i, 0] - q[j, 0], q[i, 1] - q[j, 1], q[i, 2] - q[j, 2]
        dep = radius[i] + radius[j] - math.sqrt(dx * dx + dy * dy + dz * dz)
        if dep > max_depth[i]:
            return PAIR_DEEP, i, j, dep
    return 0, -1, -1, 0.0

@jit
def run(k0, k1, dt, q, v, a, anew, vp, offsets, inv_m, inv_i, inner, escape2, max_depth, radius, drive, omega,
        skin, ref, nl, pi, pj, pst, co, ro, qc, dc, states, parity, check_every, every, pos_state, rec_pos,
        rec_vel, rec_ang, rec_spin, rec_z, rec_w, top, bottom, airborne):
    """Verlet steps k0+1..k1; returns (k, code, sphere, partner, value, pi, pj, pst) (the list's arrays are
    new after a rebuild)."""
    dish = np.empty((len(omega), 4))
    h, hd = 0.5 * dt * dt, 0.5 * dt
    # Flat views for the elementwise updates (as the planar run_verlet: faster than (i, c) loops).
    qf, vf, af, vpf, anf = q.reshape(q.size), v.reshape(v.size), a.reshape(a.size), vp.reshape(vp.size), \
        anew.reshape(anew.size)
    for k in range(k0 + 1, k1 + 1):
        t = k * dt
        for e in range(qf.size):
            qf[e] += dt * vf[e] + h * af[e]
            vpf[e] = vf[e] + dt * af[e]
        dish_all(t, drive, omega, dish)
        pi, pj, pst = update_list(q, offsets, radius, dish, skin, ref, nl, pi, pj, pst, parity)
        p = parity[0]
        accel(q, vp, anew, offsets, inv_m, inv_i, inner, dish, pi, pj, nl, co, ro, dt, qc, dc,
              pst[p], pst[1 - p], states[0 + p], states[1 - p], states[2 + p], states[3 - p], states[4 + p],
              states[5 - p])
        for e in range(qf.size):
            vf[e] += hd * (af[e] + anf[e])
            af[e] = anf[e]
        parity[0] = 1 - p  # the trial state is now the committed one
        qc[:] = q
        for s in range(len(omega)):
            dc[s, 0], dc[s, 1] = dish[s, 0], dish[s, 1]
        for i in range(q.shape[0]):
            z = q[i, 2]
            top[i] = max(top[i], z)
            bottom[i] = min(bottom[i], z)
            if z >= radius[i]:
                airborne[i] += 1
        rec = k == pos_state[1]
        if k % check_every == 0 or rec:
            code, disk, partner, value = guard(t, q, v, offsets, drive, omega, escape2, inner, max_depth, radius,
                                               pi, pj, nl[0])
            if code:
                return k, code, disk, partner, value, pi, pj, pst
        if rec:
            f = pos_state[0]
            rec_pos[f] = q[:, :2]
            if rec_vel.shape[0]:
                rec_vel[f] = v[:, :2]
            if rec_ang.shape[0]:
                rec_ang[f] = q[:, 5]
            if rec_spin.shape[0]:
                rec_spin[f] = v[:, 5]
            if rec_z.shape[0]:
                rec_z[pos_state[2]] = q[:, 2]
                rec_w[pos_state[2]] = v[:, 3:]
            pos_state[0] += 1
            pos_state[2] += 1
            pos_state[1] += every
            if pos_state[0] == rec_pos.shape[0]:
                return k, 0, -1, -1, 0.0, pi, pj, pst
    return k1, 0, -1, -1, 0.0, pi, pj, pst


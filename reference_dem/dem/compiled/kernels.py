"""numba kernels of the soft-disk engine: contact forces, guards, the Verlet loop (pairs: :mod:`.pairs`). CGS.

The laws are not written here: the kernels call the pointwise functions of :mod:`..laws` compiled by
``numba.njit`` (one source per law). Everything else mirrors the numpy path operation for operation, so the
two agree to the last bit in practice (tests/dem/test_numba_backend.py):

* contact rows: the listed pairs (i < j, sorted by (i, j)), then one wall row per disk; the same geometry
  expressions (n = d / |d|, xi = 2 r_i - |d| or |x_i - x_d| - (R_d - r_i), v_n, v_rel);
* summation: each disk's force is accumulated in :func:`numpy.bincount`'s order -- its pair rows as i,
  then as j, then its wall row -- so a system in a batch gets the sums it gets alone;
* Verlet: q += dt v + dt^2/2 a; a(t + dt, q, v + dt a); v += dt/2 (a + a_new);
* neighbour list: the numpy rebuild rule (some disk moved more than skin/2 in its dish frame since the last
  build) and predicate (|d| < r_i + r_j + skin), built by brute force per system up to ``BRUTE_MAX_N``
  disks and by a cell list above; per-pair law state follows (i, j) through rebuilds;
* guards: NaN, escape, wall and pair deep overlap, first offending disk in the numpy order (codes below;
  the messages are formatted by :mod:`.engine` with the numpy path's text).

Array layout (M disks, S systems, P listed pairs): q, v, a (M, dim), dim = 3 with friction (x, y, angle),
else 2; ``system`` (M,) int; ``offsets`` (S + 1,) int; per-disk float arrays radius, inv_m, inv_i, inner =
R_d - r, escape2 = R_d^2, max_depth; ``drive`` (S, 4) = (A, sense A, -A w, sense A w) and ``omega`` (S,);
law coefficients ``cn`` (2, 2, M) and ``ct`` (2, 4, M): [kind (0 disk, 1 wall), parameter in the law's
``params`` order, disk]; pair arrays pi, pj (P_cap,), law state ``pstate`` (P_cap, 2) and ``wstate`` (M, 2),
scratch ``fbuf`` (P_cap, 4).
"""

from __future__ import annotations

import math

import numpy as np

from .. import laws
from .pairs import BRUTE_MAX_N, build_pairs, jit, remap_state

__all__ = ["BRUTE_MAX_N", "accel", "build_pairs", "guard", "remap_state", "run_verlet"]


#: Tangential law codes of the kernel (``laws.TANGENTIAL_LAWS`` names) and the ``params`` order it reads;
#: the spring law's Coulomb rules (``laws.COULOMB_RULES``) are codes 1 ("total") and 2 ("spring_only").
TANGENTIAL_CODES = {"viscous": 0, "spring": 1}
SPRING_RULE_CODES = {"total": 1, "spring_only": 2}
TANGENTIAL_PARAMS = {"viscous": ("c_t", "mu"), "spring": ("k_t", "c_t", "mu", "dt")}
NORMAL_PARAMS = ("y", "c_n")

#: Guard codes (0: all well).
NAN, ESCAPE, WALL_DEEP, PAIR_DEEP = 1, 2, 3, 4


def _no_law(vt, disp, fn, xi, vn, zeta, touch, dt, k_t, c_t, mu):  # pragma: no cover - placeholder
    return 0.0, 0.0


normal_plain = jit(laws.spring_dashpot)
normal_clipped = jit(laws.spring_dashpot_clipped)
tangential_viscous = jit(laws.viscous_coulomb)
# The spring law arrived with issue 12; a checkout without it compiles a placeholder never called
# (the backend selection offers only the laws in TANGENTIAL_LAWS).
tangential_spring = jit(getattr(laws, "cundall_strack", _no_law))
tangential_spring_only = jit(getattr(laws, "cundall_strack_spring_only", _no_law))


# ---- forces ----------------------------------------------------------------------------------------
@jit
def dish_at(t, drive, omega, s):
    """(xd, yd, vxd, vyd) of system s at time t, with the numpy path's expressions."""
    c = math.cos(omega[s] * t)
    sn = math.sin(omega[s] * t)
    return drive[s, 0] * c, drive[s, 1] * sn, drive[s, 2] * sn, drive[s, 3] * c


@jit
def dish_all(t, drive, omega, dish):
    """(xd, yd, vxd, vyd) of every system into ``dish`` (S, 4); cos and sin once per distinct drive frequency
    in a row (the same numbers as per system: a batch shares one schedule)."""
    c = sn = 0.0
    for s in range(len(omega)):
        if s == 0 or omega[s] != omega[s - 1]:
            c = math.cos(omega[s] * t)
            sn = math.sin(omega[s] * t)
        dish[s, 0], dish[s, 1], dish[s, 2], dish[s, 3] = drive[s, 0] * c, drive[s, 1] * sn, drive[s, 2] * sn, \
            drive[s, 3] * c


@jit
def accel(t, q, v, out, system, offsets, radius, uniform_r, inv_m, inv_i, inner, drive, omega, ncode, tcode,
          cn, ct, skin, ref, nl, pi, pj, pstate, wstate, fbuf, qc, dc, write_state):
    """Accelerations a(t, q, v) into ``out`` (M, dim); rebuilds the neighbour list if needed.

    ``nl`` = [listed pairs, builds, reference set (0/1), committed positions set (0/1)] (int64, updated in
    place); ``ref`` (M, 2) the dish-frame positions at the last build. The spring law (tcode 1, 2) reads its
    state (zeta, touching) per row from pstate (P_cap, 2) / wstate (M, 2) and the contact point's tangential
    displacement since the last accepted evaluation from q - qc (M, 3) and the dish's d - dc (S, 2) (the
    first evaluation counts as accepted, as in ContactForces). ``write_state``: this evaluation is the
    accepted step's: store the law state and qc, dc. Returns (pi, pj, pstate, fbuf), new after a rebuild.
    """
    m, dim = q.shape[0], q.shape[1]
    fric = dim == 3
    n_sys = len(offsets) - 1
    dish = np.empty((n_sys, 4))
    dish_all(t, drive, omega, dish)
    spring = tcode >= 1 and fric
    if spring and nl[3] == 0:
        for i in range(m):
            qc[i, 0], qc[i, 1], qc[i, 2] = q[i, 0], q[i, 1], q[i, 2]
        for s in range(n_sys):
            dc[s, 0], dc[s, 1] = dish[s, 0], dish[s, 1]
        nl[3] = 1
    # ---- neighbour list: rebuild when some disk moved more than skin/2 in its dish frame ----
    if m > 1:
        rebuild = nl[2] == 0
        if not rebuild:
            lim2 = (0.5 * skin) ** 2
            for i in range(m):
                dx = q[i, 0] - dish[system[i], 0] - ref[i, 0]
                dy = q[i, 1] - dish[system[i], 1] - ref[i, 1]
                if dx * dx + dy * dy > lim2:
                    rebuild = True
                    break
        if rebuild:
            for i in range(m):
                ref[i, 0] = q[i, 0] - dish[system[i], 0]
                ref[i, 1] = q[i, 1] - dish[system[i], 1]
            ni, nj, nn = build_pairs(ref[:, 0], ref[:, 1], offsets, radius, skin, len(pi), BRUTE_MAX_N)
            if tcode >= 1:
                pstate = remap_state(pi, pj, nl[0], ni, nj, nn, pstate, m)
            if len(fbuf) < len(ni):
                fbuf = np.empty((len(ni), 4))
            pi, pj = ni, nj
            nl[0], nl[2] = nn, 1
            nl[1] += 1
    outf = out.reshape(out.size)
    for e in range(outf.size):
        outf[e] = 0.0
    # ---- pair rows: the force on i (accumulated now) and kept for j ----
    r0 = radius[0]
    for p in range(nl[0]):
        i, j = pi[p], pj[p]
        dx = q[i, 0] - q[j, 0]
        dy = q[i, 1] - q[j, 1]
        dist = math.sqrt(dx * dx + dy * dy)
        xi = 2.0 * radius[i] - dist
        if not xi > 0:
            if spring and write_state:
                pstate[p, 0], pstate[p, 1] = 0.0, 0.0
            fbuf[p, 3] = 0.0  # not touching: pass 2 skips it
            continue
        nx, ny = dx / dist, dy / dist
        dvx, dvy = v[i, 0] - v[j, 0], v[i, 1] - v[j, 1]
        vn = dvx * nx + dvy * ny
        if ncode == 0:
            fn = normal_plain(xi, vn, cn[0, 0, i], cn[0, 1, i])
        else:
            fn = normal_clipped(xi, vn, cn[0, 0, i], cn[0, 1, i])
        if fric:
            if uniform_r:
                vt = dvy * nx - dvx * ny - r0 * (v[i, 2] + v[j, 2])
            else:
                vt = dvy * nx - dvx * ny - (radius[i] * v[i, 2] + radius[j] * v[j, 2])
            if tcode == 0:
                ft = tangential_viscous(vt, fn, ct[0, 0, i], ct[0, 1, i])
            else:
                ddx = (q[i, 0] - qc[i, 0]) - (q[j, 0] - qc[j, 0])
                ddy = (q[i, 1] - qc[i, 1]) - (q[j, 1] - qc[j, 1])
                if uniform_r:
                    turn = r0 * ((q[i, 2] - qc[i, 2]) + (q[j, 2] - qc[j, 2]))
                else:
                    turn = radius[i] * (q[i, 2] - qc[i, 2]) + radius[j] * (q[j, 2] - qc[j, 2])
                disp = ddy * nx - ddx * ny - turn
                if tcode == 1:
                    ft, z = tangential_spring(vt, disp, fn, xi, vn, pstate[p, 0], pstate[p, 1], ct[0, 3, i],
                                              ct[0, 0, i], ct[0, 1, i], ct[0, 2, i])
                else:
                    ft, z = tangential_spring_only(vt, disp, fn, xi, vn, pstate[p, 0], pstate[p, 1], ct[0, 3, i],
                                                   ct[0, 0, i], ct[0, 1, i], ct[0, 2, i])
                if write_state:
                    pstate[p, 0], pstate[p, 1] = z, 1.0
            px = fn * nx - ft * ny
            py = fn * ny + ft * nx
            out[i, 2] += (-radius[i]) * ft
            fbuf[p, 2] = (-radius[j]) * ft
        else:
            px = fn * nx
            py = fn * ny
            fbuf[p, 2] = 0.0
        out[i, 0] += px
        out[i, 1] += py
        fbuf[p, 0], fbuf[p, 1], fbuf[p, 3] = px, py, 1.0
    for p in range(nl[0]):
        if fbuf[p, 3] != 0.0:  # touching
            j = pj[p]
            out[j, 0] += -fbuf[p, 0]
            out[j, 1] += -fbuf[p, 1]
            if fric:
                out[j, 2] += fbuf[p, 2]
    # ---- wall rows: partner the dish (infinitely heavy, moving with v_d, no spin) ----
    for i in range(m):
        s = system[i]
        dx = dish[s, 0] - q[i, 0]
        dy = dish[s, 1] - q[i, 1]
        dist = math.sqrt(dx * dx + dy * dy)
        xi = dist - inner[i]
        if xi > 0:
            nx, ny = dx / dist, dy / dist
            dvx, dvy = v[i, 0] - dish[s, 2], v[i, 1] - dish[s, 3]
            vn = dvx * nx + dvy * ny
            if ncode == 0:
                fn = normal_plain(xi, vn, cn[1, 0, i], cn[1, 1, i])
            else:
                fn = normal_clipped(xi, vn, cn[1, 0, i], cn[1, 1, i])
            if fric:
                if uniform_r:
                    vt = dvy * nx - dvx * ny - r0 * (v[i, 2] + 0.0)
                else:
                    vt = dvy * nx - dvx * ny - (radius[i] * v[i, 2] + 0.0)
                if tcode == 0:
                    ft = tangential_viscous(vt, fn, ct[1, 0, i], ct[1, 1, i])
                else:
                    # the partner is the dish: its displacement since the last accepted step, no turn
                    ddx = (q[i, 0] - qc[i, 0]) - (dish[s, 0] - dc[s, 0])
                    ddy = (q[i, 1] - qc[i, 1]) - (dish[s, 1] - dc[s, 1])
                    if uniform_r:
                        turn = r0 * ((q[i, 2] - qc[i, 2]) + 0.0)
                    else:
                        turn = radius[i] * (q[i, 2] - qc[i, 2]) + 0.0
                    disp = ddy * nx - ddx * ny - turn
                    if tcode == 1:
                        ft, z = tangential_spring(vt, disp, fn, xi, vn, wstate[i, 0], wstate[i, 1], ct[1, 3, i],
                                                  ct[1, 0, i], ct[1, 1, i], ct[1, 2, i])
                    else:
                        ft, z = tangential_spring_only(vt, disp, fn, xi, vn, wstate[i, 0], wstate[i, 1],
                                                       ct[1, 3, i], ct[1, 0, i], ct[1, 1, i], ct[1, 2, i])
                    if write_state:
                        wstate[i, 0], wstate[i, 1] = z, 1.0
                out[i, 0] += fn * nx - ft * ny
                out[i, 1] += fn * ny + ft * nx
                out[i, 2] += (-radius[i]) * ft
            else:
                out[i, 0] += fn * nx
                out[i, 1] += fn * ny
        elif spring and write_state:
            wstate[i, 0], wstate[i, 1] = 0.0, 0.0
        out[i, 0] *= inv_m[i]  # disk i's sum is complete (pairs as i, as j, then its wall row)
        out[i, 1] *= inv_m[i]
        if fric:
            out[i, 2] *= inv_i[i]
    if spring and write_state:
        for i in range(m):
            qc[i, 0], qc[i, 1], qc[i, 2] = q[i, 0], q[i, 1], q[i, 2]
        for s in range(n_sys):
            dc[s, 0], dc[s, 1] = dish[s, 0], dish[s, 1]
    return pi, pj, pstate, fbuf


# ---- guards ----------------------------------------------------------------------------------------
@jit
def guard(t, q, v, system, drive, omega, escape2, inner, max_depth, radius, pi, pj, n_pairs):
    """(code, disk, partner, value) of the first bad disk in the numpy order (NaN, escape, wall, pair)."""
    m, dim = q.shape[0], q.shape[1]
    for i in range(m):
        for c in range(dim):
            if not (math.isfinite(q[i, c]) and math.isfinite(v[i, c])):
                return NAN, i, -1, 0.0
    rx = np.empty(m)
    ry = np.empty(m)
    dish = np.empty((len(omega), 4))
    dish_all(t, drive, omega, dish)
    for i in range(m):
        rx[i], ry[i] = q[i, 0] - dish[system[i], 0], q[i, 1] - dish[system[i], 1]
    for i in range(m):
        if rx[i] * rx[i] + ry[i] * ry[i] > escape2[i]:
            return ESCAPE, i, -1, 0.0
    for i in range(m):
        deep = math.sqrt(rx[i] * rx[i] + ry[i] * ry[i]) - inner[i] - max_depth[i]
        if deep > 0:
            return WALL_DEEP, i, -1, deep + max_depth[i]
    for p in range(n_pairs):
        i, j = pi[p], pj[p]
        dx, dy = q[i, 0] - q[j, 0], q[i, 1] - q[j, 1]
        depth = 2.0 * radius[i] - math.sqrt(dx * dx + dy * dy)
        if depth > max_depth[i]:
            return PAIR_DEEP, i, j, depth
    return 0, -1, -1, 0.0


# ---- the Verlet loop -------------------------------------------------------------------------------
@jit
def run_verlet(k0, k1, dt, q, v, a, system, offsets, radius, uniform_r, inv_m, inv_i, inner, escape2, max_depth,
               drive, omega, ncode, tcode, cn, ct, skin, ref, nl, pi, pj, pstate, wstate, fbuf, qc, dc, check_every,
               every,
               pos_state, rec_pos, rec_vel, rec_ang, rec_spin, ang0, spin0):
    """Verlet steps k0+1..k1 with checks and recording (``pos_state`` = [frame, next_rec], updated in place).

    Returns (k, code, disk, partner, value, pi, pj, pstate, fbuf): k the last step done, code 0 or the guard's.
    """
    m, dim = q.shape[0], q.shape[1]
    h = 0.5 * dt * dt
    hd = 0.5 * dt
    vp = np.empty_like(v)
    a_new = np.empty_like(a)
    want_vel, want_ang, want_spin = rec_vel.shape[0] > 0, rec_ang.shape[0] > 0, rec_spin.shape[0] > 0
    # Flat views for the elementwise updates (4x faster than (i, c) loops over a short, runtime-sized dim).
    qf, vf, af, vpf, anf = q.reshape(q.size), v.reshape(v.size), a.reshape(a.size), vp.reshape(vp.size), \
        a_new.reshape(a_new.size)
    for k in range(k0 + 1, k1 + 1):
        for e in range(qf.size):
            qf[e] = qf[e] + (dt * vf[e] + h * af[e])
            vpf[e] = vf[e] + dt * af[e]
        t = k * dt
        pi, pj, pstate, fbuf = accel(t, q, vp, a_new, system, offsets, radius, uniform_r, inv_m, inv_i, inner,
                                     drive, omega, ncode, tcode, cn, ct, skin, ref, nl, pi, pj, pstate, wstate,
                                     fbuf, qc, dc, True)
        for e in range(qf.size):
            vf[e] = vf[e] + hd * (af[e] + anf[e])
            af[e] = anf[e]
        record = k == pos_state[1]
        if k % check_every == 0 or record:
            code, disk, partner, value = guard(t, q, v, system, drive, omega, escape2, inner, max_depth, radius,
                                               pi, pj, nl[0])
            if code:
                return k, code, disk, partner, value, pi, pj, pstate, fbuf
        if record:
            f = pos_state[0]
            for i in range(m):
                rec_pos[f, i, 0], rec_pos[f, i, 1] = q[i, 0], q[i, 1]
                if want_vel:
                    rec_vel[f, i, 0], rec_vel[f, i, 1] = v[i, 0], v[i, 1]
                if want_ang:
                    rec_ang[f, i] = q[i, 2] if dim == 3 else ang0[i] + spin0[i] * t
                if want_spin:
                    rec_spin[f, i] = v[i, 2] if dim == 3 else spin0[i]
            pos_state[0] = f + 1
            pos_state[1] += every
    return k1, 0, -1, -1, 0.0, pi, pj, pstate, fbuf


# ---- repeated calls for the benchmark's cost split (studies/bench/backend.py) ---------------------------
@jit
def repeat_accel(reps, t, q, v, out, system, offsets, radius, uniform_r, inv_m, inv_i, inner, drive, omega, ncode,
                 tcode, cn, ct, skin, ref, nl, pi, pj, pstate, wstate, fbuf, qc, dc):
    """``reps`` trial force evaluations at one state (the list check included, no rebuild after the first)."""
    for _ in range(reps):
        pi, pj, pstate, fbuf = accel(t, q, v, out, system, offsets, radius, uniform_r, inv_m, inv_i, inner, drive,
                                     omega, ncode, tcode, cn, ct, skin, ref, nl, pi, pj, pstate, wstate, fbuf, qc, dc,
                                     False)
    return out[0, 0]


@jit
def repeat_guard(reps, t, q, v, system, drive, omega, escape2, inner, max_depth, radius, pi, pj, n_pairs):
    code = 0
    for _ in range(reps):
        code += guard(t, q, v, system, drive, omega, escape2, inner, max_depth, radius, pi, pj, n_pairs)[0]
    return code


@jit
def repeat_build(reps, relx, rely, offsets, radius, skin, cap, brute_max):
    n = 0
    for _ in range(reps):
        n += build_pairs(relx, rely, offsets, radius, skin, cap, brute_max)[2]
    return n

"""The row loop of the compiled soft-disk engine, a template for one (normal law, tangential law) pair. CGS.

HOOMD's evaluator pattern: :mod:`.build` writes one module per law pair made of this file's text with the
block between the ``# ---- laws`` markers replaced by the pair's evaluators (``normal_row``,
``tangential_row``, generated from the laws' pointwise functions and declared parameters) and its two flags,
then compiles it with numba (cached on disk). This file itself is never run as a kernel: its evaluators are
stubs. Everything outside the law block mirrors the numpy path operation for operation (see
:mod:`.kernels` for the conventions and array layout; ``cn`` (2, P_n, M) and ``ct`` (2, P_t, M) hold each
law's coefficients in its ``params`` order, per kind 0 disk / 1 wall).
"""

from __future__ import annotations

import math

import numpy as np

from reference_dem.dem.compiled.kernels import BRUTE_MAX_N, build_pairs, dish_all, guard, jit, remap_state

# ---- laws (replaced per law pair by build.py) ----
#: The tangential law wants the contact point's displacement since the last accepted step (``disp``).
NEEDS_DISP = False
#: The tangential law keeps per-contact state (pstate / wstate columns: its state, then touching).
STATEFUL = False


@jit
def normal_row(xi, vn, cn, k, i):  # pragma: no cover - stub
    """F_N [dyn] of a row of kind k (0 disk, 1 wall) of disk i."""
    return 0.0


@jit
def tangential_row(vt, disp, fn, xi, vn, st, r, ct, k, i, write):  # pragma: no cover - stub
    """F_T [dyn] of row r (state st[r]) of kind k of disk i; ``write``: store the new state."""
    return 0.0
# ---- end laws ----


# ---- forces ----------------------------------------------------------------------------------------
@jit
def accel(t, q, v, out, system, offsets, radius, uniform_r, inv_m, inv_i, inner, drive, omega,
          cn, ct, skin, ref, nl, pi, pj, pstate, wstate, fbuf, qc, dc, write_state):
    """Accelerations a(t, q, v) into ``out`` (M, dim); rebuilds the neighbour list if needed.

    ``nl`` = [listed pairs, builds, reference set (0/1), committed positions set (0/1)] (int64, updated in
    place); ``ref`` (M, 2) the dish-frame positions at the last build. A stateful tangential law reads its
    state (its ``state_names``, then touching) per row from pstate (P_cap, S + 1) / wstate (M, S + 1); one
    that wants ``disp`` gets the contact point's tangential displacement since the last accepted evaluation
    from q - qc (M, 3) and the dish's d - dc (S, 2) (the first evaluation counts as accepted, as in
    ContactForces). ``write_state``: this evaluation is the
    accepted step's: store the law state and qc, dc. Returns (pi, pj, pstate, fbuf), new after a rebuild.
    """
    m, dim = q.shape[0], q.shape[1]
    fric = dim == 3
    n_sys = len(offsets) - 1
    dish = np.empty((n_sys, 4))
    dish_all(t, drive, omega, dish)
    track = NEEDS_DISP and fric  # positions at the last accepted evaluation, for the displacement
    stateful = STATEFUL and fric
    if track and nl[3] == 0:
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
            if STATEFUL:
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
            if stateful and write_state:
                for c in range(pstate.shape[1]):
                    pstate[p, c] = 0.0
            fbuf[p, 3] = 0.0  # not touching: pass 2 skips it
            continue
        nx, ny = dx / dist, dy / dist
        dvx, dvy = v[i, 0] - v[j, 0], v[i, 1] - v[j, 1]
        vn = dvx * nx + dvy * ny
        fn = normal_row(xi, vn, cn, 0, i)
        if fric:
            if uniform_r:
                vt = dvy * nx - dvx * ny - r0 * (v[i, 2] + v[j, 2])
            else:
                vt = dvy * nx - dvx * ny - (radius[i] * v[i, 2] + radius[j] * v[j, 2])
            disp = 0.0
            if NEEDS_DISP:
                ddx = (q[i, 0] - qc[i, 0]) - (q[j, 0] - qc[j, 0])
                ddy = (q[i, 1] - qc[i, 1]) - (q[j, 1] - qc[j, 1])
                if uniform_r:
                    turn = r0 * ((q[i, 2] - qc[i, 2]) + (q[j, 2] - qc[j, 2]))
                else:
                    turn = radius[i] * (q[i, 2] - qc[i, 2]) + radius[j] * (q[j, 2] - qc[j, 2])
                disp = ddy * nx - ddx * ny - turn
            ft = tangential_row(vt, disp, fn, xi, vn, pstate, p, ct, 0, i, write_state)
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
            fn = normal_row(xi, vn, cn, 1, i)
            if fric:
                if uniform_r:
                    vt = dvy * nx - dvx * ny - r0 * (v[i, 2] + 0.0)
                else:
                    vt = dvy * nx - dvx * ny - (radius[i] * v[i, 2] + 0.0)
                disp = 0.0
                if NEEDS_DISP:
                    # the partner is the dish: its displacement since the last accepted step, no turn
                    ddx = (q[i, 0] - qc[i, 0]) - (dish[s, 0] - dc[s, 0])
                    ddy = (q[i, 1] - qc[i, 1]) - (dish[s, 1] - dc[s, 1])
                    if uniform_r:
                        turn = r0 * ((q[i, 2] - qc[i, 2]) + 0.0)
                    else:
                        turn = radius[i] * (q[i, 2] - qc[i, 2]) + 0.0
                    disp = ddy * nx - ddx * ny - turn
                ft = tangential_row(vt, disp, fn, xi, vn, wstate, i, ct, 1, i, write_state)
                out[i, 0] += fn * nx - ft * ny
                out[i, 1] += fn * ny + ft * nx
                out[i, 2] += (-radius[i]) * ft
            else:
                out[i, 0] += fn * nx
                out[i, 1] += fn * ny
        elif stateful and write_state:
            for c in range(wstate.shape[1]):
                wstate[i, c] = 0.0
        out[i, 0] *= inv_m[i]  # disk i's sum is complete (pairs as i, as j, then its wall row)
        out[i, 1] *= inv_m[i]
        if fric:
            out[i, 2] *= inv_i[i]
    if track and write_state:
        for i in range(m):
            qc[i, 0], qc[i, 1], qc[i, 2] = q[i, 0], q[i, 1], q[i, 2]
        for s in range(n_sys):
            dc[s, 0], dc[s, 1] = dish[s, 0], dish[s, 1]
    return pi, pj, pstate, fbuf



# ---- the Verlet loop -------------------------------------------------------------------------------
@jit
def run_verlet(k0, k1, dt, q, v, a, system, offsets, radius, uniform_r, inv_m, inv_i, inner, escape2, max_depth,
               drive, omega, cn, ct, skin, ref, nl, pi, pj, pstate, wstate, fbuf, qc, dc, check_every, every,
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
                                     drive, omega, cn, ct, skin, ref, nl, pi, pj, pstate, wstate, fbuf, qc,
                                     dc, True)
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
def repeat_accel(reps, t, q, v, out, system, offsets, radius, uniform_r, inv_m, inv_i, inner, drive, omega, cn,
                 ct, skin, ref, nl, pi, pj, pstate, wstate, fbuf, qc, dc):
    """``reps`` trial force evaluations at one state (the list check included, no rebuild after the first)."""
    for _ in range(reps):
        pi, pj, pstate, fbuf = accel(t, q, v, out, system, offsets, radius, uniform_r, inv_m, inv_i, inner, drive,
                                     omega, cn, ct, skin, ref, nl, pi, pj, pstate, wstate, fbuf, qc, dc, False)
    return out[0, 0]

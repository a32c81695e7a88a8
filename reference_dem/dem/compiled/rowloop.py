"""The row loop of the compiled soft-disk engine, a template for one (normal law, tangential law) pair. CGS.

HOOMD's evaluator pattern: :mod:`.build` writes one module per law pair (and friction: spins integrated or
not) made of this file's text with the block between the ``# ---- laws`` markers replaced by the pair's
evaluators (``normal_coef``/``normal_row``, ``tangential_coef``/``tangential_row``, generated from the laws'
pointwise functions and declared parameters) and its flags, then compiles it with numba (cached on disk).
This file itself is never run as a kernel: its evaluators are stubs. Everything outside the law block mirrors
the numpy path operation for operation (see :mod:`.kernels` for the conventions and array layout; ``cn``
(2, P_n, M) and ``ct`` (2, P_t, M) hold each law's coefficients in its ``params`` order, per kind 0 disk / 1 wall).

Where the time goes (issue 32, ``swirl bench kernel``, studies/results/bench/dem/bench_kernel.md): the force
loop is inlined into its drivers (its call, with this many array arguments, cost ~80 ns, a third of a 2-disk
evaluation), runs one system at a time with the system's radius, coefficients (a tuple loaded once) and dish
in scalars, takes the sqrt only for rows that can touch, and keeps the touching rows' j shares in a compact
list for the second pass that bincount's order needs (that pass keeps the numpy path's sums bit for bit; a
one-pass variant measured ~10 % faster at N = 37). The spring law's extra distance to its minimal loop
(studies/results/bench/dem/bench_kernel_spring.md) was its clamp chain, five np.maximum / np.minimum per row
that numba compiles to three compares and three selects each (numpy's NaN rule): the laws are compiled with
``kernels.SCALAR_NP`` as their ``np`` (a compare-select each, the same numbers), and a row that stops
touching has its state cleared without a loop over the state's columns.
"""

from __future__ import annotations

import math

import numpy as np

from reference_dem.dem.compiled.kernels import BRUTE_MAX_N, build_pairs, dish_all, guard, jit, remap_state, scalar_law

# ---- laws (replaced per law pair by build.py) ----
#: The tangential law wants the contact point's displacement since the last accepted step (``disp``).
NEEDS_DISP = False
#: The tangential law keeps per-contact state (pstate / wstate columns: its state, then touching).
STATEFUL = False
#: The run integrates spins (q, v, a are (M, 3)): some contact can exert a tangential force. A compile-time
#: constant, not q.shape[1] == 3 at run time: its tests in the row loop cost ~6 % of the spring law's step at
#: N = 1000 (issue 32; a frictionless run compiles its own module, once).
FRIC = True
#: numba.njit(inline="always") in the generated module (the force loop is inlined into each driver).
inline = jit
#: The laws' pointwise functions as numba dispatchers (the generated module's; this template has none).
NORMAL = TANGENTIAL = None


@jit
def normal_coef(cn, k, i):  # pragma: no cover - stub
    """The normal law's coefficients of a row of kind k (0 disk, 1 wall) of disk i, a tuple in its params order."""
    return (0.0,)


@jit
def normal_row(xi, vn, c):  # pragma: no cover - stub
    """F_N [dyn] of a row with coefficients ``c`` (:func:`normal_coef`)."""
    return 0.0


@jit
def tangential_coef(ct, k, i):  # pragma: no cover - stub
    """The tangential law's coefficients of a row of kind k of disk i, a tuple in its params order."""
    return (0.0,)


@jit
def tangential_row(vt, disp, fn, xi, vn, st, r, c, write):  # pragma: no cover - stub
    """F_T [dyn] of row r (state st[r]) with coefficients ``c``; ``write``: store the new state."""
    return 0.0
# ---- end laws ----

if NORMAL is not None:  # the generated module: each law compiled with kernels.SCALAR_NP as its ``np``
    NORMAL, TANGENTIAL = scalar_law(NORMAL), scalar_law(TANGENTIAL)


@inline
def clear_row(st, r):
    """Zero row r of a law-state array (P, S + 1): the first and last columns (state, touching) written as
    such, a loop only for wider states (a loop of runtime length on every row that does not touch, at every
    step, measured a few per cent of the spring law's step)."""
    last = st.shape[1] - 1
    st[r, 0] = 0.0
    st[r, last] = 0.0
    for c in range(1, last):
        st[r, c] = 0.0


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
    dish = np.empty((len(offsets) - 1, 4))
    return accel_into(t, q, v, out, system, offsets, radius, uniform_r, inv_m, inv_i, inner, drive, omega, cn, ct,
                      skin, ref, nl, pi, pj, pstate, wstate, fbuf, qc, dc, write_state, dish)


@inline
def accel_into(t, q, v, out, system, offsets, radius, uniform_r, inv_m, inv_i, inner, drive, omega,
               cn, ct, skin, ref, nl, pi, pj, pstate, wstate, fbuf, qc, dc, write_state, dish):
    """:func:`accel` with the dish scratch (S, 4) given (the Verlet loop allocates it once, not per step)."""
    m, dim = q.shape[0], q.shape[1]
    fric = FRIC
    if (dim == 3) != fric:  # the arrays are not this module's (a frictionless run has its own, build.kernels_for)
        raise ValueError("the compiled kernel's friction flag does not match the state's width (3 with spins)")
    n_sys = len(offsets) - 1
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
            for s in range(n_sys):
                xd, yd = dish[s, 0], dish[s, 1]
                for i in range(offsets[s], offsets[s + 1]):
                    dx = q[i, 0] - xd - ref[i, 0]
                    dy = q[i, 1] - yd - ref[i, 1]
                    if dx * dx + dy * dy > lim2:
                        rebuild = True
                        break
                if rebuild:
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
    for i in range(m):  # (not through a flat view: reshape costs ~20 ns a call, a tenth of a 2-disk evaluation)
        out[i, 0] = 0.0
        out[i, 1] = 0.0
        if fric:
            out[i, 2] = 0.0
    # One system at a time: its disks share radius, mass and law coefficients (Layout fills them per Scene),
    # so they are read once per system, as a specialised loop would have them (HOOMD's per-type parameters).
    n_pairs = nl[0]
    p0 = 0
    for s in range(n_sys):
        lo, hi = offsets[s], offsets[s + 1]
        if hi == lo:
            continue
        r = radius[lo]
        reach = 2.0 * r
        # The sqrt only for rows that can touch: d2 >= fl(reach^2) gives |d| >= reach (sqrt is monotonic and
        # sqrt(fl(x * x)) == x), i.e. xi <= 0, so the numpy path's test xi > 0 decides the same rows.
        reach2 = reach * reach
        c_n, c_t = normal_coef(cn, 0, lo), tangential_coef(ct, 0, lo)
        # ---- pair rows (i < j, sorted by i: this system's are rows p0..p1): the force on i now, j's
        # share of each touching row kept in fbuf[:nt] = (px, py, torque on j, j) for after every i's ----
        p1 = n_pairs  # the last system's rows are the rest (no scan: a lone system is the common case)
        if s < n_sys - 1:
            p1 = p0
            while p1 < n_pairs and pi[p1] < hi:
                p1 += 1
        nt = 0
        for p in range(p0, p1):
            i, j = pi[p], pj[p]
            dx = q[i, 0] - q[j, 0]
            dy = q[i, 1] - q[j, 1]
            d2 = dx * dx + dy * dy
            xi = dist = -1.0
            if d2 < reach2:
                dist = math.sqrt(d2)
                xi = reach - dist
            if not xi > 0:
                if stateful and write_state:
                    clear_row(pstate, p)
                continue
            nx, ny = dx / dist, dy / dist
            dvx, dvy = v[i, 0] - v[j, 0], v[i, 1] - v[j, 1]
            vn = dvx * nx + dvy * ny
            fn = normal_row(xi, vn, c_n)
            if fric:
                # r (w_i + w_j) where the batch has one radius, r w_i + r w_j else: the numpy path's rounding
                if uniform_r:
                    vt = dvy * nx - dvx * ny - r * (v[i, 2] + v[j, 2])
                else:
                    vt = dvy * nx - dvx * ny - (r * v[i, 2] + r * v[j, 2])
                disp = 0.0
                if NEEDS_DISP:
                    ddx = (q[i, 0] - qc[i, 0]) - (q[j, 0] - qc[j, 0])
                    ddy = (q[i, 1] - qc[i, 1]) - (q[j, 1] - qc[j, 1])
                    if uniform_r:
                        turn = r * ((q[i, 2] - qc[i, 2]) + (q[j, 2] - qc[j, 2]))
                    else:
                        turn = r * (q[i, 2] - qc[i, 2]) + r * (q[j, 2] - qc[j, 2])
                    disp = ddy * nx - ddx * ny - turn
                ft = tangential_row(vt, disp, fn, xi, vn, pstate, p, c_t, write_state)
                px = fn * nx - ft * ny
                py = fn * ny + ft * nx
                out[i, 2] += (-r) * ft
                fbuf[p0 + nt, 2] = (-r) * ft
            else:
                px = fn * nx
                py = fn * ny
            out[i, 0] += px
            out[i, 1] += py
            fbuf[p0 + nt, 0], fbuf[p0 + nt, 1], fbuf[p0 + nt, 3] = px, py, j  # j as a float: exact below 2^53
            nt += 1
        # j's shares after every i's (numpy's bincount order: a disk's rows as i, then as j, then its wall row)
        for c in range(p0, p0 + nt):
            j = int(fbuf[c, 3])
            out[j, 0] += -fbuf[c, 0]
            out[j, 1] += -fbuf[c, 1]
            if fric:
                out[j, 2] += fbuf[c, 2]
        p0 = p1
        # ---- wall rows: partner the dish (infinitely heavy, moving with v_d, no spin) ----
        xd, yd, vxd, vyd = dish[s, 0], dish[s, 1], dish[s, 2], dish[s, 3]
        c_n, c_t = normal_coef(cn, 1, lo), tangential_coef(ct, 1, lo)
        rim = inner[lo]
        rim2 = rim * rim  # d2 <= fl(rim^2) gives xi <= 0, as for the pairs
        im, ii = inv_m[lo], inv_i[lo]
        for i in range(lo, hi):
            dx = xd - q[i, 0]
            dy = yd - q[i, 1]
            d2 = dx * dx + dy * dy
            xi = dist = -1.0
            if d2 > rim2:
                dist = math.sqrt(d2)
                xi = dist - rim
            if xi > 0:
                nx, ny = dx / dist, dy / dist
                dvx, dvy = v[i, 0] - vxd, v[i, 1] - vyd
                vn = dvx * nx + dvy * ny
                fn = normal_row(xi, vn, c_n)
                if fric:
                    vt = dvy * nx - dvx * ny - r * (v[i, 2] + 0.0)
                    disp = 0.0
                    if NEEDS_DISP:
                        # the partner is the dish: its displacement since the last accepted step, no turn
                        ddx = (q[i, 0] - qc[i, 0]) - (xd - dc[s, 0])
                        ddy = (q[i, 1] - qc[i, 1]) - (yd - dc[s, 1])
                        turn = r * ((q[i, 2] - qc[i, 2]) + 0.0)
                        disp = ddy * nx - ddx * ny - turn
                    ft = tangential_row(vt, disp, fn, xi, vn, wstate, i, c_t, write_state)
                    out[i, 0] += fn * nx - ft * ny
                    out[i, 1] += fn * ny + ft * nx
                    out[i, 2] += (-r) * ft
                else:
                    out[i, 0] += fn * nx
                    out[i, 1] += fn * ny
            elif stateful and write_state:
                clear_row(wstate, i)
            out[i, 0] *= im  # disk i's sum is complete (pairs as i, as j, then its wall row)
            out[i, 1] *= im
            if fric:
                out[i, 2] *= ii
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
    dish = np.empty((len(offsets) - 1, 4))
    want_vel, want_ang, want_spin = rec_vel.shape[0] > 0, rec_ang.shape[0] > 0, rec_spin.shape[0] > 0
    # Flat views for the elementwise updates (4x faster than (i, c) loops over a short, runtime-sized dim).
    qf, vf, af, vpf, anf = q.reshape(q.size), v.reshape(v.size), a.reshape(a.size), vp.reshape(vp.size), \
        a_new.reshape(a_new.size)
    for k in range(k0 + 1, k1 + 1):
        for e in range(qf.size):
            qf[e] = qf[e] + (dt * vf[e] + h * af[e])
            vpf[e] = vf[e] + dt * af[e]
        t = k * dt
        pi, pj, pstate, fbuf = accel_into(t, q, vp, a_new, system, offsets, radius, uniform_r, inv_m, inv_i,
                                          inner, drive, omega, cn, ct, skin, ref, nl, pi, pj, pstate, wstate, fbuf,
                                          qc, dc, True, dish)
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
    dish = np.empty((len(offsets) - 1, 4))
    for _ in range(reps):
        pi, pj, pstate, fbuf = accel_into(t, q, v, out, system, offsets, radius, uniform_r, inv_m, inv_i, inner,
                                          drive, omega, cn, ct, skin, ref, nl, pi, pj, pstate, wstate, fbuf, qc, dc,
                                          False, dish)
    return out[0, 0]

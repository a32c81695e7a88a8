"""numba kernels of the soft-disk engine shared by every law pair: dish, guards, benchmark loops. CGS.

The row loop that evaluates the laws (forces, the Verlet loop) is :mod:`.rowloop`, compiled per (normal
law, tangential law) pair by :mod:`.build` from the laws' own pointwise functions; pairs and the neighbour
list are :mod:`.pairs`. Everything mirrors the numpy path operation for operation, so the two agree to the
last bit in practice (tests/dem/test_numba_backend.py):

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
law coefficients ``cn`` (2, P_n, M) and ``ct`` (2, P_t, M): [kind (0 disk, 1 wall), parameter in the law's
``params`` order, disk]; pair arrays pi, pj (P_cap,), law state ``pstate`` (P_cap, S_t + 1) and ``wstate``
(M, S_t + 1) (the tangential law's ``state_names``, then touching), scratch ``fbuf`` (P_cap, 4). Per-disk
arrays are per system in fact (a Scene has one disk size, mass and set of coefficients; the row loop reads
them at the system's first disk).
"""

from __future__ import annotations

import math
import types

import numba
import numpy as np

from .pairs import BRUTE_MAX_N, build_pairs, jit, remap_state

__all__ = ["BRUTE_MAX_N", "SCALAR_NP", "build_pairs", "dish_all", "dish_at", "guard", "jit", "remap_state",
           "scalar_law"]


# ---- the laws' numpy calls on two floats ---------------------------------------------------------------
_inline = numba.njit(error_model="numpy", inline="always")


@_inline
def _maximum(a, b):
    """numba's np.maximum(a, b) of two floats, bit for bit: a >= b gives a, else b; NaN if either is (a when
    both are). One compare-select (x86 maxsd) and a NaN fix-up beside it, where numba's takes three of each."""
    m = b if b > a else a
    return b if b != b and a == a else m


@_inline
def _minimum(a, b):
    """numba's np.minimum(a, b) of two floats, bit for bit (a <= b gives a, else b; NaN as :func:`_maximum`)."""
    m = b if b < a else a
    return b if b != b and a == a else m


def _numpy_attribute(name: str):  # noqa: ANN202 - any numpy attribute
    return getattr(np, name)


#: The ``np`` a law's pointwise function sees in the kernel: numpy, with maximum and minimum of two floats
#: written as compare-selects (the same numbers, NaN included). Why: the Cundall-Strack law clamps in a chain of
#: five np.maximum / np.minimum per contact row, each compiled by numba to three compares and three selects for
#: numpy's NaN rule; that chain was the largest part of the spring step's distance to a minimal loop written
#: with min / max (issue 32; studies/results/bench/dem/bench_kernel_spring.md).
SCALAR_NP = types.ModuleType("swirl_scalar_numpy")
SCALAR_NP.maximum, SCALAR_NP.minimum = _maximum, _minimum
SCALAR_NP.__getattr__ = _numpy_attribute  # every other name is numpy's (np.abs, np.sqrt: already scalar)


def scalar_law(dispatcher):  # noqa: ANN001, ANN201 - a numba dispatcher of a pointwise law
    """The same numba dispatcher (same options) of the law's function with ``np`` bound to :data:`SCALAR_NP`.
    The law's own function is untouched: the numpy path lifts it over arrays as before."""
    fn = dispatcher.py_func
    scope = dict(fn.__globals__)
    scope["np"] = SCALAR_NP
    copy = types.FunctionType(fn.__code__, scope, fn.__name__, fn.__defaults__, fn.__closure__)
    copy.__qualname__, copy.__doc__ = fn.__qualname__, fn.__doc__
    options = {k: v for k, v in dispatcher.targetoptions.items() if k != "nopython"}  # njit's own (it warns)
    return numba.njit(**options)(copy)


#: Guard codes (0: all well).
NAN, ESCAPE, WALL_DEEP, PAIR_DEEP = 1, 2, 3, 4


# ---- dish ----------------------------------------------------------------------------------------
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

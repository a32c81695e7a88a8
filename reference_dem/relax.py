"""Overlap-energy minimisation (FIRE) of equal disks in a circular wall, O(n) per iteration. CGS units (cm).

Placement and the start protocols relax soft overlaps with the harmonic energy
E = sum_pairs (2a - d)^2 + sum_disks (|x| - (wall - a))^2 over overlapping pairs and disks past the wall,
minimised by FIRE (Bitzek et al. 2006; fixed step 0.1 and mixing 0.1, as the placement has always used).

Two implementations give the same iterates bit for bit (tests/core/test_relax.py):

- numpy: a Verlet neighbour list from the cell list (:func:`reference_dem.cells.close_pairs`) holds every
  overlapping pair; the forces are summed pair by pair in ``np.triu_indices`` order, so the iterates equal
  those of the all-pairs loop this replaced (every committed placement is unchanged);
- numba (when importable): the whole loop compiled, the same arithmetic in the same order, including
  numpy's pairwise summation of the three dot products. It pays from a handful of disks on: the numpy loop
  costs ~20 numpy calls per iteration and a placement runs thousands of iterations.
"""

from __future__ import annotations

import functools
import math

import numpy as np

# numba's on-disk cache of _fire_loop checks this file's content only, not cells.py's: a change to
# cells._close_pairs_loop (which _fire_loop calls compiled) must come with an edit here, the hash of its source
# on the next line (tests/core/test_placement_cache.py fails until it is, and this file's new text makes numba
# compile _fire_loop afresh). Last: its grid is bounded by the disk count, not the dish's area (issue 29).
# cells._close_pairs_loop sha256: be8f1d3a08a3cceb
from .cells import _close_pairs_loop, close_pairs, numba_module

#: Verlet-list skin of the relaxation, as a fraction of the pair distance 2a.
SKIN = 0.15


def _forces(x: np.ndarray, a: float, wall: float, iu: np.ndarray, ju: np.ndarray) -> tuple[np.ndarray, float]:
    """Harmonic overlap forces (n, 2) and energy for disks of radius ``a`` inside a wall of radius ``wall``.

    ``iu, ju`` are candidate pairs in the order of ``np.triu_indices`` (any superset of the overlapping
    pairs, e.g. a neighbour list): the overlap test is exact here, and the pair forces are summed in that
    order (first every disk's pairs as i, then as j, as two ``np.add.at`` passes would), so the forces do not
    depend on which superset was passed.
    """
    n = len(x)
    force = np.zeros_like(x)
    energy = 0.0
    if iu.size:
        d = x[iu] - x[ju]
        dist = np.sqrt((d * d).sum(1))
        over = 2 * a - dist
        m = over > 0
        if m.any():
            fd = d[m] / np.maximum(dist[m], 1e-300)[:, None] * over[m][:, None]
            idx = np.concatenate([iu[m], ju[m]])
            for axis in (0, 1):
                force[:, axis] = np.bincount(idx, np.concatenate([fd[:, axis], -fd[:, axis]]), minlength=n)
            energy += float((over[m] ** 2).sum())
    rad = np.sqrt((x * x).sum(1))
    out = rad - (wall - a)
    w = out > 0
    if w.any():
        force[w] -= x[w] / np.maximum(rad[w], 1e-300)[:, None] * out[w][:, None]
        energy += float((out[w] ** 2).sum())
    return force, energy


class _NeighbourList:
    """Verlet list: pairs closer than ``2 a (1 + SKIN)``, rebuilt (O(n) cell list) once any disk has moved
    ``a SKIN`` since the last build, so it always holds every overlapping pair."""

    def __init__(self, a: float) -> None:
        self.cutoff = 2 * a * (1 + SKIN)
        self.half_skin = a * SKIN
        self.ref: np.ndarray | None = None

    def pairs(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self.ref is None or ((x - self.ref) ** 2).sum(1).max() > self.half_skin**2:
            self.ref = x.copy()
            self.iu, self.ju = close_pairs(x, self.cutoff, compiled=False)
        return self.iu, self.ju


def _fire_numpy(x: np.ndarray, a: float, wall: float, iters: int) -> tuple[np.ndarray, float]:
    near = _NeighbourList(a)
    v = np.zeros_like(x)
    dt, alpha, energy = 0.1, 0.1, math.inf
    for _ in range(iters):
        force, energy = _forces(x, a, wall, *near.pairs(x))
        if energy == 0.0:
            break
        if (force * v).sum() > 0:
            fn = math.sqrt((force * force).sum())
            vn = math.sqrt((v * v).sum())
            v = (1 - alpha) * v + alpha * force / max(fn, 1e-300) * vn
        else:
            v[:] = 0.0
        v += force * dt
        x = x + v * dt
    return x, energy


# ---- compiled loop -------------------------------------------------------------------------------------


def _block_sum(a: np.ndarray, lo: int, n: int) -> float:
    """numpy's summation of a block a[lo:lo + n], n <= 128 (8 accumulators, then the tail in order)."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    while i < n - n % 8:
        r0 += a[lo + i]
        r1 += a[lo + i + 1]
        r2 += a[lo + i + 2]
        r3 += a[lo + i + 3]
        r4 += a[lo + i + 4]
        r5 += a[lo + i + 5]
        r6 += a[lo + i + 6]
        r7 += a[lo + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


def _pairwise_sum(a: np.ndarray) -> float:
    """numpy's pairwise summation of a 1-d array (halves, cut at a multiple of 8, down to blocks of <= 128),
    without recursion (numba's cache does not keep recursive functions): the tree is walked with a stack."""
    n = a.shape[0]
    if n <= 128:
        return _block(a, 0, n)
    # Post-order walk: each node (lo, n) is split in two; a leaf's sum is pushed on the value stack and an
    # inner node adds its two children's sums, left + right, exactly as the recursion would.
    nodes = np.empty((128, 3), dtype=np.int64)  # lo, n, state (0: children not yet done)
    values = np.empty(128)
    top, vtop = 0, 0
    nodes[0, 0], nodes[0, 1], nodes[0, 2] = 0, n, 0
    while top >= 0:
        lo, m, state = nodes[top, 0], nodes[top, 1], nodes[top, 2]
        if m <= 128:
            values[vtop] = _block(a, lo, m)
            vtop += 1
            top -= 1
            continue
        half = m // 2
        half -= half % 8
        if state == 0:
            nodes[top, 2] = 1
            top += 1
            nodes[top, 0], nodes[top, 1], nodes[top, 2] = lo + half, m - half, 0
            top += 1
            nodes[top, 0], nodes[top, 1], nodes[top, 2] = lo, half, 0
        else:
            left, right = values[vtop - 2], values[vtop - 1]
            vtop -= 2
            values[vtop] = left + right
            vtop += 1
            top -= 1
    return values[0]


def _fire_loop(x: np.ndarray, a: float, wall: float, iters: int) -> tuple[np.ndarray, float]:
    """:func:`_fire_numpy`'s arithmetic, statement for statement, as scalar loops (compiled by numba)."""
    n = x.shape[0]
    x = x.copy()
    v = np.zeros_like(x)
    force = np.zeros_like(x)
    prod = np.empty(2 * n)
    dt, alpha, energy = 0.1, 0.1, math.inf
    cutoff, half_skin2 = 2 * a * (1 + SKIN), (a * SKIN) ** 2
    ref = x.copy()
    iu, ju = _close(x, cutoff)
    fd = np.empty((len(iu), 2))
    hit = np.zeros(len(iu), dtype=np.bool_)
    two_a, room = 2 * a, wall - a
    for _ in range(iters):
        moved = 0.0
        for i in range(n):
            dx, dy = x[i, 0] - ref[i, 0], x[i, 1] - ref[i, 1]
            moved = max(moved, dx * dx + dy * dy)
        if moved > half_skin2:
            ref[:] = x
            iu, ju = _close(x, cutoff)
            fd = np.empty((len(iu), 2))
            hit = np.zeros(len(iu), dtype=np.bool_)
        force[:] = 0.0
        energy = 0.0
        for k in range(len(iu)):
            dx, dy = x[iu[k], 0] - x[ju[k], 0], x[iu[k], 1] - x[ju[k], 1]
            dist = math.sqrt(dx * dx + dy * dy)
            over = two_a - dist
            hit[k] = over > 0
            if hit[k]:
                den = max(dist, 1e-300)
                fd[k, 0] = dx / den * over
                fd[k, 1] = dy / den * over
                energy += over * over
        for k in range(len(iu)):  # the i pass, then the j pass: the order of the two np.bincount passes
            if hit[k]:
                force[iu[k], 0] += fd[k, 0]
                force[iu[k], 1] += fd[k, 1]
        for k in range(len(iu)):
            if hit[k]:
                force[ju[k], 0] += -fd[k, 0]
                force[ju[k], 1] += -fd[k, 1]
        for i in range(n):
            rad = math.sqrt(x[i, 0] * x[i, 0] + x[i, 1] * x[i, 1])
            out = rad - room
            if out > 0:
                den = max(rad, 1e-300)
                force[i, 0] -= x[i, 0] / den * out
                force[i, 1] -= x[i, 1] / den * out
                energy += out * out
        if energy == 0.0:
            break
        for i in range(n):
            prod[2 * i], prod[2 * i + 1] = force[i, 0] * v[i, 0], force[i, 1] * v[i, 1]
        if _psum(prod) > 0:
            for i in range(n):
                prod[2 * i], prod[2 * i + 1] = force[i, 0] * force[i, 0], force[i, 1] * force[i, 1]
            fn = math.sqrt(_psum(prod))
            for i in range(n):
                prod[2 * i], prod[2 * i + 1] = v[i, 0] * v[i, 0], v[i, 1] * v[i, 1]
            vn = math.sqrt(_psum(prod))
            den = max(fn, 1e-300)
            for i in range(n):
                for c in range(2):
                    v[i, c] = (1 - alpha) * v[i, c] + alpha * force[i, c] / den * vn
        else:
            v[:] = 0.0
        for i in range(n):
            for c in range(2):
                v[i, c] += force[i, c] * dt
                x[i, c] = x[i, c] + v[i, c] * dt
    return x, energy


# The compiled loop calls the compiled helpers through these module names (numba resolves globals when it
# compiles); without numba they stay the Python functions and only the numpy loop runs.
# They are bound at the first compiled call (numba is imported then, not with this module: its import is ~1.3 s
# of a loaded machine that the command line's first line should not wait for).
_psum, _close, _block = _pairwise_sum, _close_pairs_loop, _block_sum


@functools.cache
def _fire_compiled():  # noqa: ANN202 - the compiled FIRE loop (a numba dispatcher), or None without numba
    global _psum, _close, _block
    numba = numba_module()
    if numba is None:
        return None
    from .kernel_cache import njit_cached  # torn cache files removed; no disk cache under NUMBA_BOUNDSCHECK & co.

    jit = njit_cached(numba)
    _block = jit(_block_sum)
    _psum = jit(_pairwise_sum)
    _close = jit(_close_pairs_loop)
    return jit(_fire_loop)


def fire(x: np.ndarray, a: float, wall: float, iters: int, compiled: bool | None = None) -> tuple[np.ndarray, float]:
    """Minimise the overlap energy from positions ``x`` (n, 2) [cm] for disks of radius ``a`` [cm] inside a
    wall of radius ``wall`` [cm], at most ``iters`` FIRE iterations; returns positions (n, 2) and the final
    energy [cm^2] (0.0 exactly when no overlap is left).

    ``compiled``: the numba loop (True), the numpy loop (False), numba when importable (None); both give
    the same result bit for bit.
    """
    x = np.ascontiguousarray(x, dtype=float)
    if compiled is None:
        compiled = _fire_compiled() is not None
    if compiled:
        loop = _fire_compiled()
        if loop is None:
            raise ImportError("fire(compiled=True) needs numba")
        return loop(x, float(a), float(wall), int(iters))
    return _fire_numpy(x, float(a), float(wall), int(iters))

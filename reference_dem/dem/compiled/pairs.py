"""numba neighbour list of the compiled backend: pairs within r_i + r_j + skin per system, and the state remap.

The same predicate and order as :class:`..neighbours.NeighbourList` (pairs i < j sorted by (i, j), never across
systems), built by brute force for small systems and by a cell list for large ones (the switch measured in
studies/results/bench/dem/bench_backend.md). CGS units.
"""

from __future__ import annotations

import numba
import numpy as np

from ...kernel_cache import shared_cache

# error_model="numpy": a division by zero gives inf/nan as in numpy (no exception, no checks in the loop). Not
# cached on disk under a NUMBA_* setting that changes code (NUMBA_BOUNDSCHECK, NUMBA_OPT, ...): numba's cache of
# this file would ignore it, in both directions.
jit = numba.njit(cache=shared_cache(), error_model="numpy")

#: Systems up to this many disks are paired by brute force at a rebuild, larger ones by a cell list
#: (they cross between 32 and 48 disks: studies/results/bench/dem/bench_backend.md).
BRUTE_MAX_N = 48


@jit
def build_pairs(relx, rely, offsets, radius, skin, cap, brute_max):
    """Pairs (i < j, sorted by (i, j)) with |d| < r_i + r_j + skin inside each system; returns (pi, pj, n).

    Systems of up to ``brute_max`` disks by brute force, larger ones through a cell list. Arrays of ``cap``
    rows are filled; if more pairs are found they are reallocated and filled again (a fill loop that never
    reallocates keeps the arrays loop-invariant, which is 10x faster in numba than growing them inside it).
    """
    pi = np.empty(max(cap, 16), np.int64)
    pj = np.empty(max(cap, 16), np.int64)
    n = _fill_pairs(relx, rely, offsets, radius, skin, brute_max, pi, pj)
    if n > len(pi):
        pi = np.empty(2 * n, np.int64)
        pj = np.empty(2 * n, np.int64)
        n = _fill_pairs(relx, rely, offsets, radius, skin, brute_max, pi, pj)
    return pi, pj, n


@jit
def _fill_pairs(relx, rely, offsets, radius, skin, brute_max, pi, pj):
    """Write the pairs into pi, pj while they fit; return how many there are."""
    cap = len(pi)
    n = 0
    rmax = 0.0
    for d in range(len(radius)):
        rmax = max(rmax, radius[d])
    for s in range(len(offsets) - 1):
        lo, hi = offsets[s], offsets[s + 1]
        if hi - lo <= brute_max:
            for i in range(lo, hi):
                for j in range(i + 1, hi):
                    dx = relx[i] - relx[j]
                    dy = rely[i] - rely[j]
                    reach = radius[i] + radius[j] + skin
                    if dx * dx + dy * dy < reach * reach:
                        if n < cap:
                            pi[n], pj[n] = i, j
                        n += 1
            continue
        # Cell list: cells of side >= r_i + r_j + skin over the system's bounding box, linked lists per cell.
        xmin, xmax, ymin, ymax = relx[lo], relx[lo], rely[lo], rely[lo]
        for i in range(lo, hi):
            xmin, xmax = min(xmin, relx[i]), max(xmax, relx[i])
            ymin, ymax = min(ymin, rely[i]), max(ymax, rely[i])
        side = 2.0 * rmax + skin
        nx = max(1, min(int((xmax - xmin) / side) + 1, 4096))
        ny = max(1, min(int((ymax - ymin) / side) + 1, 4096))
        head = np.full(nx * ny, -1, np.int64)
        nxt = np.full(hi - lo, -1, np.int64)
        cx = np.empty(hi - lo, np.int64)
        cy = np.empty(hi - lo, np.int64)
        for i in range(hi - 1, lo - 1, -1):
            a = min(int((relx[i] - xmin) / side), nx - 1)
            b = min(int((rely[i] - ymin) / side), ny - 1)
            cx[i - lo], cy[i - lo] = a, b
            nxt[i - lo] = head[a * ny + b]
            head[a * ny + b] = i
        buf = np.empty(hi - lo, np.int64)
        for i in range(lo, hi):
            k = 0
            for a in range(max(cx[i - lo] - 1, 0), min(cx[i - lo] + 2, nx)):
                for b in range(max(cy[i - lo] - 1, 0), min(cy[i - lo] + 2, ny)):
                    j = head[a * ny + b]
                    while j >= 0:
                        if j > i:
                            dx = relx[i] - relx[j]
                            dy = rely[i] - rely[j]
                            reach = radius[i] + radius[j] + skin
                            if dx * dx + dy * dy < reach * reach:
                                buf[k] = j
                                k += 1
                        j = nxt[j - lo]
            for c in range(1, k):  # insertion sort (a handful of neighbours): sorted by (i, j), as numpy's
                key, e = buf[c], c - 1
                while e >= 0 and buf[e] > key:
                    buf[e + 1] = buf[e]
                    e -= 1
                buf[e + 1] = key
            for c in range(k):
                if n < cap:
                    pi[n], pj[n] = i, buf[c]
                n += 1
    return n


@jit
def remap_state(old_i, old_j, old_n, new_i, new_j, new_n, old_state, m):
    """Per-pair state rows carried from the old list to the new one by the key (i, j); new pairs get 0."""
    state = np.zeros((max(len(new_i), 1), old_state.shape[1]))
    a = 0
    for b in range(new_n):
        key = new_i[b] * m + new_j[b]
        while a < old_n and old_i[a] * m + old_j[a] < key:
            a += 1
        if a < old_n and old_i[a] * m + old_j[a] == key:
            state[b] = old_state[a]
    return state

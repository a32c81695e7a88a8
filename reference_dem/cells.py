"""Cell list over a batch of systems: candidate pairs of nearby disks in O(M). CGS units (cm).

Engine-neutral (numpy only): the soft-disk engine's neighbour list and pymunk's overlap check both use it.
Disks of different systems never pair: the cell key includes the system index. Positions are binned
relative to each system's dish centre in square cells, and each disk is paired with the disks of its own
cell (later in sorted order) and of 4 forward neighbour cells (half shell), so every pair is found once.
"""

from __future__ import annotations

import functools

import numpy as np

_OFFSETS = ((0, 0), (1, -1), (1, 0), (1, 1), (0, 1))


def _ranges(start: np.ndarray, count: np.ndarray) -> np.ndarray:
    """Concatenation of arange(start[k], start[k] + count[k]) for all k."""
    total = int(count.sum())
    if total == 0:
        return np.zeros(0, dtype=np.int64)
    ends = np.cumsum(count)
    base = np.repeat(start - (ends - count), count)
    return base + np.arange(total)


def cell_pairs(
    rel: np.ndarray, system: np.ndarray, n_systems: int, half_width: float, cell: float
) -> tuple[np.ndarray, np.ndarray]:
    """All candidate pairs (i < j, same system, same or adjacent cell) of positions ``rel`` (M, 2).

    ``rel`` are positions relative to each system's dish centre, inside [-half_width, half_width]^2
    (outside points are clamped to the border cells, which only adds candidates).
    """
    m = len(rel)
    nc = max(1, int(np.floor(2 * half_width / cell)))
    size = 2 * half_width / nc
    c = np.floor((rel + half_width) / size).astype(np.int64)
    np.clip(c, 0, nc - 1, out=c)
    cx, cy = c[:, 0], c[:, 1]
    sysk = system.astype(np.int64) * (nc * nc)
    key = sysk + cx * nc + cy
    order = np.argsort(key, kind="stable")
    skey = key[order]
    pos_in_sorted = np.empty(m, dtype=np.int64)
    pos_in_sorted[order] = np.arange(m)
    n_keys = n_systems * nc * nc
    # Where each cell's run of sorted disks starts: a dense table when it is small against the disks (O(M),
    # the usual case), else binary search; both give the same start/end.
    first = None
    if n_keys <= 4 * m + (1 << 16):
        first = np.zeros(n_keys + 2, dtype=np.int64)
        np.cumsum(np.bincount(skey, minlength=n_keys), out=first[1 : n_keys + 1])
        first[n_keys + 1] = m
    out_a, out_b = [], []
    for dx, dy in _OFFSETS:
        nx, ny = cx + dx, cy + dy
        valid = (nx >= 0) & (nx < nc) & (ny >= 0) & (ny < nc)
        nkey = sysk + nx * nc + ny
        if first is not None:
            safe = np.where(valid, nkey, n_keys)  # invalid neighbours (outside the grid) get an empty run
            start, end = first[safe], first[safe + 1]
        else:
            start = np.searchsorted(skey, nkey, "left")
            end = np.searchsorted(skey, nkey, "right")
        if dx == 0 and dy == 0:
            start = pos_in_sorted + 1
        count = np.where(valid, end - start, 0)
        count = np.maximum(count, 0)
        out_a.append(np.repeat(np.arange(m), count))
        out_b.append(order[_ranges(start, count)])
    a = np.concatenate(out_a)
    b = np.concatenate(out_b)
    return np.minimum(a, b), np.maximum(a, b)


# ---- pairs closer than a cutoff, in the order np.triu_indices lists them ------------------------------
#
# Callers that must reproduce an all-pairs computation bit for bit (placement's FIRE sums its pair forces in
# this order) get the pairs sorted lexicographically by (i, j): the same subsequence of np.triu_indices(n, 1)
# that an all-pairs mask would select. The search is compiled with numba when it is importable (it pays from
# a few hundred disks on; the numpy path builds the same set), else numpy.

def numba_module():  # noqa: ANN201 - the numba module or None
    """numba if it imports (an optional extra: the numpy search gives the same pairs), else None. Imported at
    the first compiled search, not with this module: numba's import is ~1.3 s of a loaded machine, and the
    command line imports this module before it says anything (its first-use note comes before the heavy imports,
    tests/studies/test_first_note.py)."""
    try:
        import numba
    except ImportError:  # pragma: no cover - exercised where numba is absent
        return None
    return numba


def _close_pairs_numpy(x: np.ndarray, cutoff: float) -> tuple[np.ndarray, np.ndarray]:
    half_width = float(np.abs(x).max()) + cutoff
    a, b = cell_pairs(x, np.zeros(len(x), dtype=np.int64), 1, half_width, cutoff)
    d = x[a] - x[b]
    near = np.sqrt((d * d).sum(1)) < cutoff
    a, b = a[near], b[near]
    order = np.lexsort((b, a))
    return a[order], b[order]


def _close_pairs_loop(x: np.ndarray, cutoff: float) -> tuple[np.ndarray, np.ndarray]:
    """Scalar cell-list search (compiled by numba); same result as :func:`_close_pairs_numpy`."""
    n = x.shape[0]
    x0 = x[:, 0].min()
    y0 = x[:, 1].min()
    # Cells of side >= cutoff (so the 3 x 3 cells around a disk hold every partner), but at most ~4 per disk:
    # a few disks spread over a wide dish (Scene(dish_radius=1e5)) must not allocate a grid of the dish's area
    # (215 GB there). Larger cells only add candidates; the pairs and their order are the same.
    side = cutoff
    while (int((x[:, 0].max() - x0) / side) + 1) * (int((x[:, 1].max() - y0) / side) + 1) > 4 * n + 65536:
        side *= 2.0
    nx = int((x[:, 0].max() - x0) / side) + 1
    ny = int((x[:, 1].max() - y0) / side) + 1
    cell = np.empty(n, dtype=np.int64)
    count = np.zeros(nx * ny + 1, dtype=np.int64)
    for i in range(n):
        cx = min(int((x[i, 0] - x0) / side), nx - 1)
        cy = min(int((x[i, 1] - y0) / side), ny - 1)
        cell[i] = cx * ny + cy
        count[cell[i] + 1] += 1
    start = np.cumsum(count)  # start[c]..start[c + 1]: the disks of cell c, ascending (stable fill)
    fill = start[:-1].copy()
    members = np.empty(n, dtype=np.int64)
    for i in range(n):
        members[fill[cell[i]]] = i
        fill[cell[i]] += 1
    cap = 8 * n + 16
    out_a = np.empty(cap, dtype=np.int64)
    out_b = np.empty(cap, dtype=np.int64)
    buf = np.empty(n, dtype=np.int64)
    k = 0
    c2 = cutoff * cutoff
    for i in range(n):
        cx, cy = cell[i] // ny, cell[i] % ny
        m = 0
        for gx in range(max(cx - 1, 0), min(cx + 2, nx)):
            for gy in range(max(cy - 1, 0), min(cy + 2, ny)):
                c = gx * ny + gy
                for s in range(start[c], start[c + 1]):
                    j = members[s]
                    if j > i:
                        dx = x[i, 0] - x[j, 0]
                        dy = x[i, 1] - x[j, 1]
                        if dx * dx + dy * dy < c2:
                            buf[m] = j
                            m += 1
        if k + m > cap:
            cap = 2 * (k + m)
            grown_a = np.empty(cap, dtype=np.int64)
            grown_b = np.empty(cap, dtype=np.int64)
            grown_a[:k] = out_a[:k]
            grown_b[:k] = out_b[:k]
            out_a, out_b = grown_a, grown_b
        found = np.sort(buf[:m])
        for q in range(m):
            out_a[k] = i
            out_b[k] = found[q]
            k += 1
    return out_a[:k], out_b[:k]


@functools.cache
def _close_pairs_compiled():  # noqa: ANN202 - the compiled search (a numba dispatcher) or None without numba
    numba = numba_module()
    from .kernel_cache import njit_cached  # torn cache files removed; no disk cache under NUMBA_BOUNDSCHECK & co.

    return None if numba is None else njit_cached(numba)(_close_pairs_loop)


#: Below this many disks the numpy search is used even with numba (compiling would not pay in one call).
COMPILED_MIN_N = 64


def close_pairs(x: np.ndarray, cutoff: float, compiled: bool | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (i, j), i < j, of positions ``x`` (n, 2) [cm] closer than ``cutoff`` [cm]: O(n) cell list.

    Returned as two int64 arrays (k,), sorted by (i, j): the subsequence of ``np.triu_indices(n, 1)`` whose
    distance ``sqrt(dx*dx + dy*dy)`` is below ``cutoff`` (up to the last bit of that distance, so callers
    that need an exact criterion apply it again to these candidates). ``compiled`` picks the numba search
    (True), the numpy one (False) or numba when importable and n >= :data:`COMPILED_MIN_N` (None).
    """
    x = np.ascontiguousarray(x, dtype=float)
    if len(x) < 2:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    if compiled is None:
        compiled = len(x) >= COMPILED_MIN_N and _close_pairs_compiled() is not None
    if compiled:
        search = _close_pairs_compiled()
        if search is None:
            raise ImportError("close_pairs(compiled=True) needs numba")
        return search(x, float(cutoff))
    return _close_pairs_numpy(x, float(cutoff))

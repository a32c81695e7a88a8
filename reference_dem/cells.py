"""Cell list over a batch of systems: candidate pairs of nearby disks in O(M). CGS units (cm).

Engine-neutral (numpy only): the soft-disk engine's neighbour list and pymunk's overlap check both use it.
Disks of different systems never pair: the cell key includes the system index. Positions are binned
relative to each system's dish centre in square cells, and each disk is paired with the disks of its own
cell (later in sorted order) and of 4 forward neighbour cells (half shell), so every pair is found once.
"""

from __future__ import annotations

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
    out_a, out_b = [], []
    for dx, dy in _OFFSETS:
        nx, ny = cx + dx, cy + dy
        valid = (nx >= 0) & (nx < nc) & (ny >= 0) & (ny < nc)
        nkey = sysk + nx * nc + ny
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

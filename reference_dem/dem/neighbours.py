"""Verlet neighbour list with a skin, built from a numpy cell list, over a batch of systems. CGS units.

Disks of different systems never pair: the cell key includes the system index. Positions are binned
relative to each system's dish centre, in cells of side >= max(r_i + r_j) + skin, and each disk is paired
with the disks of its own cell (later in sorted order) and of 4 forward neighbour cells (half shell), so
every pair is found once. Cost O(M) per build. Pairs are returned sorted by (i, j), i < j: the order in
which contact forces are summed then depends only on the pair indices inside a system, so a system in a
batch gets exactly the forces it gets alone.

Each build also gives the old->new pair map (``pair_map[k]``: the previous build's row of new pair k, or -1
for a pair that was not listed), so per-contact state keyed by the pair (i, j) survives rebuilds.
"""

from __future__ import annotations

import numpy as np

from ..cells import cell_pairs


class NeighbourList:
    """Pairs within r_i + r_j + skin, rebuilt when a disk moved more than skin/2 since the last build.

    Attributes:
        i, j: listed pairs (int arrays, i < j, sorted by (i, j)).
        keys: i * M + j of the listed pairs (sorted, unique).
        pair_map: after a build, the previous row of each listed pair, or -1 (int array like ``i``).
        builds: number of builds so far.
    """

    def __init__(self, system: np.ndarray, n_systems: int, radius: np.ndarray | float, half_width: float,
                 skin: float):
        self.system = np.asarray(system)
        self.n_systems = n_systems
        self.radius = radius
        self.rmax = float(np.max(radius))
        self.half_width = float(half_width)
        self.skin = float(skin)
        self.cell = 2 * self.rmax + self.skin
        self.builds = 0
        self.i = np.zeros(0, dtype=np.int64)
        self.j = np.zeros(0, dtype=np.int64)
        self.keys = np.zeros(0, dtype=np.int64)
        self.pair_map = np.zeros(0, dtype=np.int64)
        self.ref: np.ndarray | None = None
        self.limit2 = (0.5 * self.skin) ** 2
        self.m = len(self.system)

    def build(self, rel: np.ndarray) -> np.ndarray:
        """Rebuild from positions ``rel`` (M, 2) relative to the dish centres; returns :attr:`pair_map`."""
        self.ref = np.ascontiguousarray(rel, dtype=float).copy()
        self.builds += 1
        if self.m < 2:
            return self.pair_map
        a, b = cell_pairs(rel, self.system, self.n_systems, self.half_width, self.cell)
        d = rel[a] - rel[b]
        r2 = (d * d).sum(1)
        if np.ndim(self.radius):
            reach = self.radius[a] + self.radius[b] + self.skin
        else:
            reach = 2 * self.radius + self.skin
        keep = r2 < reach * reach
        a, b = a[keep], b[keep]
        keys = a * self.m + b
        order = np.argsort(keys, kind="stable")
        old = self.keys
        self.i, self.j, self.keys = a[order], b[order], keys[order]
        at = np.minimum(np.searchsorted(old, self.keys), max(len(old) - 1, 0))
        found = old[at] == self.keys if len(old) else np.zeros(len(self.keys), dtype=bool)
        self.pair_map = np.where(found, at, -1)
        return self.pair_map

    def update(self, rel: np.ndarray) -> bool:
        """Rebuild if needed from positions ``rel`` (M, 2) relative to the dish centres; return whether it did."""
        if self.ref is None:
            self.build(rel)
            return True
        d = rel - self.ref
        d *= d
        if (d[:, 0] + d[:, 1]).max() > self.limit2:
            self.build(rel)
            return True
        return False

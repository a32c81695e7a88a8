"""The impulse engines' safety check, fast path: one compiled pass that clears a state (every value finite,
every disk inside the dish, with ``pairs`` no two disks too close) or sends it to the engine's exact numpy test,
which names the problem. Shared by ``swirl_pymunk.guard`` and ``swirl_box2d.engine``. CGS units.

Why compiled: between two checks the loop runs the library, so a check's numpy calls start cold (~75 us at
N = 42 against ~20 us back to back for pymunk's; ~100 us for Box2D's isfinite/einsum/cell-list sequence on
the loaded 2-core machine); the compiled pass is one call (~2 us).
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np

#: The pass clears only states this much (relative, on squared distances) inside the limits: a state nearer
#: than that goes to the exact test, so the pass never clears one the exact test would refuse.
MARGIN = 1e-12


def clear_loop(rows: np.ndarray, c: int, wall_sq: float, closest_sq: float, pairs: bool) -> bool:
    """True when every entry of ``rows`` (bodies, columns) is finite, every disk centre (rows 1..N, columns
    c, c + 1 [cm]) lies within sqrt(wall_sq) of the dish's (row 0) and, with ``pairs``, no two are closer than
    sqrt(closest_sq) (all pairs: for small N). The same arithmetic as the engines' numpy tests."""
    m, w = rows.shape
    for i in range(m):
        for k in range(w):
            v = rows[i, k]
            if not v - v == 0.0:  # NaN or infinite
                return False
    x0, y0 = rows[0, c], rows[0, c + 1]
    for i in range(1, m):
        x, y = rows[i, c] - x0, rows[i, c + 1] - y0
        if x * x + y * y > wall_sq:
            return False
    if pairs:
        for i in range(1, m):
            xi, yi = rows[i, c] - x0, rows[i, c + 1] - y0
            for j in range(i + 1, m):
                dx, dy = xi - (rows[j, c] - x0), yi - (rows[j, c + 1] - y0)
                if dx * dx + dy * dy < closest_sq:
                    return False
    return True


@functools.cache
def compiled() -> Callable[..., bool] | None:
    """:func:`clear_loop` compiled (numba, cached on disk), or None without numba (an optional extra: the engines'
    numpy tests then run every time). numba is imported here, at the first check, not with this module: the
    command line imports the engines' configs before it says anything (tests/studies/test_first_note.py)."""
    from .cells import numba_module

    numba = numba_module()
    from .kernel_cache import njit_cached  # torn cache files removed; no disk cache under NUMBA_BOUNDSCHECK & co.

    return None if numba is None else njit_cached(numba)(clear_loop)


def limits(dish_radius: float, disk_radius: float, limit: float) -> tuple[float, float]:
    """(wall_sq, closest_sq) [cm^2] for :func:`clear`: a disk centre at most dish_radius - disk_radius + limit
    from the dish centre, two at least 2 disk_radius - limit apart, each MARGIN inside."""
    return ((dish_radius - disk_radius + limit) ** 2 * (1 - MARGIN),
            (2 * disk_radius - limit) ** 2 * (1 + MARGIN))

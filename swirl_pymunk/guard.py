"""The pymunk engine's safety check: NaN, a disk outside the dish, an overlap deeper than configured. CGS units.

Every check is O(N) or better on the fast path (no problem found):

* NaN/inf and the disk-wall test: one pass over the N disk rows (radius from the dish centre against the
  circle of ``Scene.dish_radius``);
* disk-disk: Chipmunk's own contacts first. Every pair of overlapping circles has an arbiter from the last
  step's collision detection, made at the positions the step leaves (Chipmunk moves bodies before it detects
  collisions and not after it solves), and its contact distance is |d| - 2r. So when no arbiter is deeper
  than the limit, no pair is; the arbiters are read in one ``pymunk.batch`` call (a few us at N = 10^4, where
  a cell-list search costs ~2 ms). Only when one is (or when no step has run since the state was set:
  ``contacts=False``), the pairs are compared exactly: all of them up to ``BRUTE_MAX_N`` disks, above that
  the pairs closer than the limit from the core's cell list (:func:`reference_dem.cells.close_pairs`). The
  exact test decides, so the check raises exactly when the exact search alone would (the arbiters only skip
  work; tests/pymunk/test_pymunk_guard.py runs both on the same states).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pymunk.batch as pb

from reference_dem.cells import close_pairs
from reference_dem.clear import compiled, limits
from reference_dem.errors import SimulationError

from .space import COLUMNS, PymunkSystem, _fast_reader

#: Up to this many disks the exact overlap check compares all pairs (numpy, no BLAS); above, a cell list
#: (compiled when numba is importable): the same crossover as the soft-disk kernel's brute-force pair search.
BRUTE_MAX_N = 48
#: Arbiters at most this much [cm] shallower than the limit still send the check to the exact test (Chipmunk's
#: |d| - 2r and ours differ by rounding, ~1e-15 cm).
CONTACT_MARGIN = 1e-9

_LAZY = object()
#: The compiled pass (:func:`reference_dem.clear.compiled`, looked up at each check: numba is imported at the
#: first); None runs the numpy test only (the tests set it so).
_clear: object = _LAZY

#: The space holds circles and segments only, and Chipmunk makes one contact point for a circle against either.
_ARBITER_FIELDS = pb.ArbiterFields.DISTANCE_1


@functools.lru_cache(maxsize=8)
def _all_pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    """np.triu_indices(n, 1), made once per n (it costs more than the check itself at N = 42)."""
    return np.triu_indices(n, 1)


def deepest_contact(system: PymunkSystem) -> float:
    """The most negative contact distance [cm] among the space's arbiters (overlap < 0; +inf with none).

    Read from Chipmunk's cached arbiters, which may include a few steps' stale ones (their old distances can
    only send the check to the exact test, never let a current overlap through)."""
    reader = system.__dict__.get("_arbiter_reader")
    if reader is None:
        buf = pb.Buffer()
        fast = _fast_reader(system.space, buf, "cpSpaceEachCachedArbiter", "pmSpaceArbiterIteratorFuncBatched",
                            _ARBITER_FIELDS, 1)

        def public() -> np.ndarray:
            buf.clear()
            pb.get_space_arbiters(system.space, _ARBITER_FIELDS, buf)
            return np.frombuffer(buf.float_buf(), dtype=np.float64)

        reader = system.__dict__["_arbiter_reader"] = fast or public
    d = reader().ravel()
    return float(d.min()) if d.size else math.inf


def check_state(system: PymunkSystem, rows: np.ndarray, t: float, brute_max_n: int | None = None,
                contacts: bool = False) -> None:
    """Raise SimulationError on NaN, a disk outside the dish or an overlap deeper than configured.

    ``rows``: :meth:`PymunkSystem.read` (N+1, 6); ``t`` [s] names the time in the error; ``brute_max_n``
    (default ``BRUTE_MAX_N``) the all-pairs limit of the exact disk-disk test; ``contacts``: the space's
    arbiters were made at these positions (a step ran since the state was set), so the exact test runs only
    when one of them is deeper than the limit (module docstring). :class:`Guard` with its set-up made each call.
    """
    Guard(system, len(rows) - 1, brute_max_n)(rows, t, contacts)


class Guard:
    """:func:`check_state` for one system and N, its set-up (limits, the compiled pass, the all-pairs choice)
    made once: the engine checks at every stop with one."""

    def __init__(self, system: PymunkSystem, n: int, brute_max_n: int | None = None) -> None:
        scene, cfg = system.scene, system.config
        self.system, self.r, self.big_r = system, scene.disk_radius, scene.dish_radius
        self.limit = cfg.max_overlap_fraction * self.r
        self.c = COLUMNS["pos"]
        self.brute = n <= (BRUTE_MAX_N if brute_max_n is None else brute_max_n)
        # The compiled pass clears a state a hair inside the limits (1e-12 relative); anything else, and every
        # state without numba, goes through the numpy test (:meth:`exact`), which names the problem or clears it
        # too. Between checks the loop runs Chipmunk, so a check's numpy calls start cold (~75 us at N = 42
        # against ~20 us back to back); the compiled pass is one call.
        self.fast = compiled() if _clear is _LAZY else _clear
        self.wall_sq, self.closest_sq = limits(self.big_r, self.r, self.limit)
        self.deep = -self.limit + CONTACT_MARGIN  # an arbiter at most this deep sends the check to the exact test

    def __call__(self, rows: np.ndarray, t: float, contacts: bool = False) -> None:
        """Check ``rows`` (N+1, 6) at time ``t`` [s] (:func:`check_state`)."""
        fast, brute = self.fast, self.brute
        if fast is not None and (brute or contacts) and fast(rows, self.c, self.wall_sq, self.closest_sq, brute) \
                and (brute or deepest_contact(self.system) > self.deep):
            return
        self.exact(rows, t, contacts)

    def exact(self, rows: np.ndarray, t: float, contacts: bool) -> None:
        """The numpy test: raise SimulationError naming the problem, or return."""
        r, big_r, limit, c, brute = self.r, self.big_r, self.limit, self.c, self.brute
        if not np.isfinite(rows).all():
            bad = ~np.isfinite(rows[1:]).all(axis=1)
            raise SimulationError("NaN or infinite disk state", disk=int(np.argmax(bad)), time=t)
        x = rows[1:, c] - rows[0, c]
        y = rows[1:, c + 1] - rows[0, c + 1]
        sq = x * x + y * y
        if sq.max() > (big_r - r + limit) ** 2:
            rad = np.sqrt(sq)
            i = int(np.argmax(rad))
            if rad[i] > big_r:
                raise SimulationError(
                    f"disk outside the dish (centre {rad[i]:.4g} cm from the dish centre, wall at "
                    f"{big_r} cm): tunnelled through the wall",
                    disk=i,
                    time=t,
                )
            raise SimulationError(
                f"disk-wall overlap {rad[i] + r - big_r:.4g} cm deeper than max_overlap_fraction*radius = "
                f"{limit:.4g} cm",
                disk=i,
                time=t,
            )
        n = len(x)
        if n < 2 or (not brute and contacts and deepest_contact(self.system) > self.deep):
            return
        closest = 2 * r - limit  # a pair closer than this overlaps too deeply
        if brute:
            ci, cj = _all_pairs(n)
        else:
            ci, cj = close_pairs(np.stack([x, y], axis=1), closest * (1 + 1e-12))  # candidates; exact test follows
            if not ci.size:
                return
        dx = np.take(x, ci) - np.take(x, cj)
        dy = np.take(y, ci) - np.take(y, cj)
        pair_d2 = dx * dx + dy * dy
        k = int(np.argmin(pair_d2))
        if pair_d2[k] < closest**2:
            i, j = int(ci[k]), int(cj[k])
            depth = 2 * r - math.sqrt(max(pair_d2[k], 0.0))
            raise SimulationError(
                f"disk-disk overlap {depth:.4g} cm between disks {i} and {j} deeper than "
                f"max_overlap_fraction*radius = {limit:.4g} cm",
                disk=i,
                time=t,
            )

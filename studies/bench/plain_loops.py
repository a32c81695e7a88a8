"""Each engine's plain stepping loop of its library: the benchmarks' cost floor (``swirl bench impulse-plain``,
``swirl bench scaling --only engines``). CGS units.

A plain loop steps the engine's own model (same scene, config, dt, solver settings and start) with nothing but
the library's step and the drive computed before: no checks, no reads, no recording. It is found, for a
registered engine, as

* the adapter's ``plain_loop_times(scene, config, initial, steps)`` (pymunk, Box2D: their engines' own plain
  loops), else
* a module-level ``plain_loop_times`` of the same signature in one of the adapter's ``benches`` modules: the
  engines whose adapter is left as it is (its code is part of the rows' physics fingerprint,
  ``studies.physics``) keep theirs in their benchmark (MuJoCo: ``studies.bench.mujoco_bench``; Bullet:
  ``studies.bench.bullet_bench``).

Either returns the (wall, CPU) seconds of ``steps`` steps from ``initial`` ({"pos" (N, 2) [cm], "vel" (N, 2)
[cm/s], optional "angle", "spin" (N,)}, lab frame, t = 0); the model's build is outside the timing.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

from reference_dem import Scene

#: (scene, config, initial, steps) -> (wall s, CPU s)
PlainLoop = Callable[[Scene, Any, dict, int], tuple[float, float]]


def plain_loop_times(name: str) -> PlainLoop | None:
    """Registered engine ``name``'s plain loop (module docstring), or None if it has none."""
    from studies import engines

    entry = engines.get(name)
    own = getattr(entry, "plain_loop_times", None)
    if callable(own):
        return own
    for module in getattr(entry, "benches", ()):
        found = getattr(importlib.import_module(module), "plain_loop_times", None)
        if callable(found):
            return found
    return None


def names() -> tuple[str, ...]:
    """The registered engines with a plain loop, in the registry's order."""
    from studies import engines

    return tuple(n for n in engines.names() if plain_loop_times(n) is not None)

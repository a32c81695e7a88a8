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

An engine whose build is the dear part of a point (MuJoCo's compiler: 31 s CPU at N = 10^4) may offer, the same
two ways, ``one_build()``: a context manager within which every build of a model already built in the block
reuses that build (a copy of it) instead of building it again; it yields a dict counting ``built`` and
``reused``. ``swirl bench scaling --only engines`` times one point inside it (:func:`one_build`).
"""

from __future__ import annotations

import contextlib
import importlib
from collections.abc import Callable
from typing import Any

from reference_dem import Scene

#: (scene, config, initial, steps) -> (wall s, CPU s)
PlainLoop = Callable[[Scene, Any, dict, int], tuple[float, float]]


def _hook(name: str, attr: str) -> Callable[..., Any] | None:
    """Registered engine ``name``'s ``attr``: the adapter's own, else a module-level one of its ``benches``."""
    from studies import engines

    entry = engines.get(name)
    own = getattr(entry, attr, None)
    if callable(own):
        return own
    for module in getattr(entry, "benches", ()):
        found = getattr(importlib.import_module(module), attr, None)
        if callable(found):
            return found
    return None


def plain_loop_times(name: str) -> PlainLoop | None:
    """Registered engine ``name``'s plain loop (module docstring), or None if it has none."""
    return _hook(name, "plain_loop_times")


def one_build(name: str) -> contextlib.AbstractContextManager[dict[str, int] | None]:
    """Registered engine ``name``'s ``one_build()`` context (module docstring), or one that yields None (every
    build is made afresh) for an engine without one."""
    hook = _hook(name, "one_build")
    return hook() if hook is not None else contextlib.nullcontext()


def names() -> tuple[str, ...]:
    """The registered engines with a plain loop, in the registry's order."""
    from studies import engines

    return tuple(n for n in engines.names() if plain_loop_times(n) is not None)

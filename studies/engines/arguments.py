"""The argument checks of :meth:`studies.engines.base.Engine.simulate`: each normalises one argument and
raises a one-line ValueError naming it (``scenes[k]``, ``seeds[k]``, ``initial[k]``, ``fields``) before work."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from reference_dem import Scene
from reference_dem.state import State, as_state
from reference_dem.trajectory import OPTIONAL_FIELDS


def scene_list(scenes: Any) -> list[Scene]:
    if isinstance(scenes, Scene):
        return [scenes]
    if isinstance(scenes, (str, bytes)) or not isinstance(scenes, Sequence):
        raise ValueError(f"scenes: expected a Scene or a sequence of Scenes, got {type(scenes).__name__}")
    out = list(scenes)
    if not out:
        raise ValueError("scenes: empty (simulate needs at least one Scene)")
    for k, sc in enumerate(out):
        if not isinstance(sc, Scene):
            raise ValueError(f"scenes[{k}]: expected a Scene, got {type(sc).__name__}")
    return out


def seed_list(seeds: Any, count: int) -> list[int]:
    if seeds is None:
        seeds = 0
    listed = [seeds] * count if isinstance(seeds, (int, np.integer)) and not isinstance(seeds, bool) else seeds
    if isinstance(listed, (str, bytes)) or not isinstance(listed, Sequence | np.ndarray):
        raise ValueError(f"seeds: expected an integer >= 0 or one per scene, got {type(seeds).__name__}")
    listed = list(listed)
    if len(listed) != count:
        raise ValueError(f"seeds: {len(listed)} seeds for {count} scenes")
    for k, sd in enumerate(listed):
        if isinstance(sd, bool) or not isinstance(sd, (int, np.integer)) or sd < 0:
            raise ValueError(f"seeds[{k}]: a seed is an integer >= 0, got {sd!r}")
    return [int(sd) for sd in listed]


def state_list(initial: Any, scenes: list[Scene]) -> list[State | None]:
    if initial is None:
        return [None] * len(scenes)
    if isinstance(initial, (State, Mapping)):
        initial = [initial]
    if isinstance(initial, (str, bytes)) or not isinstance(initial, Sequence):
        raise ValueError(f"initial: expected one State (or None) per scene, got {type(initial).__name__}")
    if len(initial) != len(scenes):
        raise ValueError(f"initial: {len(initial)} states for {len(scenes)} scenes")
    return [as_state(st, sc, f"initial[{k}]") for k, (st, sc) in enumerate(zip(initial, scenes, strict=True))]


def field_list(fields: Any) -> tuple[str, ...]:
    if isinstance(fields, str):
        fields = (fields,)
    out = tuple(fields)
    unknown = sorted(set(out) - set(OPTIONAL_FIELDS))
    if unknown:
        raise ValueError(f"fields: unknown {', '.join(map(repr, unknown))}; choose from {', '.join(OPTIONAL_FIELDS)}")
    return out

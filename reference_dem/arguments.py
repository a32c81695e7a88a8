"""Checks of the engines' Python API arguments, shared by every engine: a bad value raises one message that
names the argument and what it accepts (not numpy's or a reshape's message from deep inside a run)."""

from __future__ import annotations

import numbers
from collections.abc import Mapping
from typing import Any

import numpy as np


def check_seed(seed: Any, name: str = "seed") -> int:
    """``seed`` as an int >= 0 (numpy integers and integral floats such as 3.0 are accepted)."""
    if isinstance(seed, bool) or not isinstance(seed, numbers.Real):
        raise TypeError(f"{name} must be an integer >= 0, got {type(seed).__name__} {seed!r}")
    if not float(seed).is_integer():
        raise TypeError(f"{name} must be an integer >= 0, got {seed!r}")
    if seed < 0:
        raise ValueError(f"{name} must be an integer >= 0, got {seed!r}")
    return int(seed)


def check_seeds(seed: Any, count: int, name: str = "seed") -> list[int]:
    """One seed (used for all ``count`` systems) or a sequence of ``count`` seeds, each checked."""
    if isinstance(seed, (numbers.Real, np.integer, str, bytes)) or not hasattr(seed, "__iter__"):
        return [check_seed(seed, name)] * count
    try:
        seeds = list(seed)
    except TypeError:
        raise TypeError(f"{name} must be an integer >= 0 or a sequence of {count}, got {type(seed).__name__} "
                        f"{seed!r}") from None
    if len(seeds) != count:
        raise ValueError(f"{name}: got {len(seeds)} seeds for {count} scenes")
    return [check_seed(s, f"{name}[{k}]") for k, s in enumerate(seeds)]


#: The arrays of an initial state and their shapes for N disks.
INITIAL_SHAPES = {"pos": (2,), "vel": (2,), "angle": (), "spin": ()}


def check_initial(initial: Any, n: int, name: str = "initial") -> dict[str, np.ndarray]:
    """An initial state dict with ``pos`` (N, 2) [cm] and ``vel`` (N, 2) [cm/s] and optionally ``angle`` (N,)
    [rad] and ``spin`` (N,) [rad/s], as float arrays of those shapes; errors name the key and both shapes."""
    if not isinstance(initial, Mapping):
        raise TypeError(f"{name} must be a dict with 'pos' and 'vel' (and optionally 'angle', 'spin'), got "
                        f"{type(initial).__name__}")
    missing = [k for k in ("pos", "vel") if k not in initial]
    if missing:
        raise ValueError(f"{name} lacks {', '.join(repr(k) for k in missing)} (needs 'pos' and 'vel', each (N, 2))")
    out = {}
    for key, tail in INITIAL_SHAPES.items():
        if key not in initial or initial[key] is None:
            continue
        try:
            arr = np.asarray(initial[key], dtype=float)
        except (TypeError, ValueError):
            raise TypeError(f"{name}[{key!r}] must be an array of numbers, got {type(initial[key]).__name__}") from None
        if arr.shape != (n, *tail):
            raise ValueError(f"{name}[{key!r}] must have shape {(n, *tail)} for N = {n} disks, got {arr.shape}")
        if not np.isfinite(arr).all():
            raise ValueError(f"{name}[{key!r}] holds non-finite values")
        out[key] = arr
    return out

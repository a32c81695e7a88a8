"""Checks of the engines' Python API arguments, shared by every engine: a bad value raises one message that
names the argument and what it accepts (not numpy's message from deep inside a run). An initial state is
checked by ``reference_dem.state.as_state``."""

from __future__ import annotations

import numbers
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

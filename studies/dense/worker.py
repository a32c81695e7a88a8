"""The dense study's pool worker: one entry point for its three kinds of task. CGS units.

Kept apart from chains.py and long.py so that long runs may read chain states (long -> chains) without the
chains module importing the long runs back.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ..sweep import run_task
from .chains import Chain, run_chain
from .long import LongRun, run_long


def work(task: Any, report: Callable[[float], None] | None = None) -> list[dict[str, Any]]:
    """Pool worker of the dense study: a chain, a long run or a sweep task."""
    if isinstance(task, Chain):
        return run_chain(task, report)
    if isinstance(task, LongRun):
        return run_long(task, report)
    return run_task(task, report)

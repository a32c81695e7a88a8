"""Run a study's independent tasks: inline, on a local process pool (default), or on a Dask cluster.

A task is any picklable object (the studies' :class:`studies.sweep.Task`, or a dict); ``worker(task,
report)`` returns a list of result rows and calls ``report(fraction)`` now and then. Results reach
``on_done(task, rows)`` in the parent as each task finishes, so the caller can append them to its table at
once: an interruption loses only running tasks.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import signal
from collections.abc import Callable, Sequence
from typing import Any

from .progress import Progress

Worker = Callable[[Any, Callable[[float], None]], list[dict[str, Any]]]

#: The shared array of running fractions, one slot per task (set in each forked worker by :func:`_init`).
_FRACTIONS: Any = None
#: How often [s] the parent refreshes the bar while waiting for tasks.
POLL_S = 0.5


def _init(fractions: Any) -> None:
    """Pool worker start-up: Ctrl-C goes to the parent only (which stops the workers), so a worker never
    prints a KeyboardInterrupt traceback of its own."""
    global _FRACTIONS
    _FRACTIONS = fractions
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _report(key: int) -> Callable[[float], None]:
    def report(fraction: float) -> None:
        _FRACTIONS[key] = min(max(float(fraction), 0.0), 1.0)

    return report


def _call(worker: Worker, task: Any, key: int) -> list[dict[str, Any]]:
    return worker(task, _report(key))


def run_tasks(
    tasks: Sequence[Any],
    worker: Worker,
    on_done: Callable[[Any, list[dict[str, Any]]], None],
    *,
    jobs: int = 2,
    weights: Sequence[float] | None = None,
    label: str = "",
    scheduler: str | None = None,
) -> None:
    """Run ``tasks`` with ``jobs`` processes (1 = in this process), or on the Dask ``scheduler`` address.

    The bar is fed from one place (this function's loop): finished weight plus the running tasks' reported
    fractions. On Ctrl-C (KeyboardInterrupt) the workers are stopped and the interrupt re-raised; the rows
    of finished tasks have already reached ``on_done``.
    """
    if not tasks:
        return
    if jobs < 1:
        raise ValueError(f"--jobs must be an integer >= 1, got {jobs}")
    weights = list(weights) if weights is not None else [1.0] * len(tasks)
    bar = Progress(float(sum(weights)), label)
    try:
        if scheduler is not None:
            from .dask_executor import run_on_dask

            run_on_dask(tasks, worker, on_done, scheduler=scheduler, weights=weights, bar=bar)
        elif jobs == 1:
            done = 0.0
            for task, w in zip(tasks, weights, strict=True):
                rows = worker(task, lambda x, base=done, w=w: bar.update(base + w * min(max(x, 0.0), 1.0)))
                on_done(task, rows)
                done += w
                bar.update(done)
        else:
            _run_pool(tasks, worker, on_done, jobs, weights, bar)
    finally:
        bar.close()


def _run_pool(tasks: Sequence[Any], worker: Worker, on_done: Callable[[Any, list[dict[str, Any]]], None], jobs: int,
              weights: list[float], bar: Progress) -> None:
    ctx = mp.get_context("fork")
    fractions = ctx.Array("d", len(tasks), lock=False)  # inherited by the forked workers, no manager process
    before = set(mp.active_children())
    pool = cf.ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_init, initargs=(fractions,))
    try:
        futures = {pool.submit(_call, worker, task, k): k for k, task in enumerate(tasks)}
        pending = set(futures)
        done = 0.0
        while pending:
            finished, pending = cf.wait(pending, timeout=POLL_S, return_when=cf.FIRST_COMPLETED)
            for fut in finished:
                k = futures[fut]
                on_done(tasks[k], fut.result())
                done += weights[k]
            running = sum(weights[futures[f]] * fractions[futures[f]] for f in pending)
            bar.update(done + running)
    except BaseException:
        # Interrupted (or a task raised): drop the queue and stop the running workers now rather than wait
        # for them; only children started for this pool are stopped.
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in set(mp.active_children()) - before:
            proc.terminate()
        raise
    pool.shutdown(wait=True)


def balanced_chunks(items: Sequence[Any], costs: Sequence[float], n_chunks: int) -> list[list[Any]]:
    """Split ``items`` into ``n_chunks`` lists of similar total cost (greedy, largest first)."""
    n_chunks = max(1, min(n_chunks, len(items)))
    order = sorted(range(len(items)), key=lambda i: -costs[i])
    chunks: list[list[Any]] = [[] for _ in range(n_chunks)]
    load = [0.0] * n_chunks
    for i in order:
        j = min(range(n_chunks), key=lambda c: load[c])
        chunks[j].append(items[i])
        load[j] += costs[i]
    return [c for c in chunks if c]


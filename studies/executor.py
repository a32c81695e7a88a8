"""Run a study's independent tasks: inline, on a local process pool (default), or on a Dask cluster.

A task is any picklable object (the studies' :class:`studies.sweep.Task`, or a dict); ``worker(task,
report)`` returns a list of result rows and calls ``report(fraction)`` now and then. Results reach
``on_done(task, rows)`` in the parent as each task finishes, so the caller can append them to its table at
once: an interruption loses only running tasks.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import threading
from collections.abc import Callable, Sequence
from typing import Any

from .progress import Progress

Worker = Callable[[Any, Callable[[float], None]], list[dict[str, Any]]]


class _Reporter:
    """Picklable progress callback writing into a manager dict shared with the parent."""

    def __init__(self, shared: Any, key: int) -> None:
        self.shared, self.key = shared, key

    def __call__(self, fraction: float) -> None:
        self.shared[self.key] = float(fraction)


def _call(worker: Worker, task: Any, shared: Any, key: int) -> list[dict[str, Any]]:
    return worker(task, _Reporter(shared, key))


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
    """Run ``tasks`` with ``jobs`` processes (1 = in this process), or on the Dask ``scheduler`` address."""
    if not tasks:
        return
    weights = list(weights) if weights is not None else [1.0] * len(tasks)
    total = float(sum(weights))
    bar = Progress(total, label)
    done_weight = 0.0
    if scheduler is not None:
        from .dask_executor import run_on_dask

        run_on_dask(tasks, worker, on_done, scheduler=scheduler, weights=weights, bar=bar)
        bar.close()
        return
    if jobs <= 1:
        for task, w in zip(tasks, weights, strict=True):
            rows = worker(task, lambda x, base=done_weight, w=w: bar.update(base + w * x))
            on_done(task, rows)
            done_weight += w
            bar.update(done_weight)
        bar.close()
        return
    ctx = mp.get_context("fork")
    with ctx.Manager() as manager:
        shared = manager.dict()
        stop = threading.Event()

        def poll() -> None:
            while not stop.wait(1.0):
                running = sum(weights[k] * shared.get(k, 0.0) for k in list(pending_keys))
                bar.update(done_weight + running)

        with cf.ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
            futures = {pool.submit(_call, worker, task, shared, k): k for k, task in enumerate(tasks)}
            pending_keys = set(futures.values())
            poller = threading.Thread(target=poll, daemon=True)
            poller.start()
            try:
                for fut in cf.as_completed(futures):
                    k = futures[fut]
                    rows = fut.result()
                    pending_keys.discard(k)
                    on_done(tasks[k], rows)
                    done_weight += weights[k]
                    bar.update(done_weight)
            except BaseException:
                for fut in futures:
                    fut.cancel()
                raise
            finally:
                stop.set()
                poller.join(timeout=2.0)
    bar.close()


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


"""Run a study's tasks on a Dask distributed cluster (optional extra: ``pip install -e '.[dask]'``).

``studies.executor.run_tasks(..., scheduler="tcp://host:port")`` calls :func:`run_on_dask`. Each task is
submitted as one Dask future; as each finishes, its rows reach ``on_done`` in this (the client) process,
which appends them to the study's resumable table at once. So results stream into the same table as with
the local pool, and a worker that dies loses only the tasks it held: Dask reschedules them on the other
workers, and if a task cannot be finished (it raised, or killed too many workers), the other tasks still
complete and are saved, and the lost ones are named and redone by rerunning the same command (the table
only ever holds finished rows).

Workers must be able to import ``studies`` and the engines (install this package on every worker host).
Progress: the bar moves as tasks finish (per-task progress is not sent back over the network).
"""

from __future__ import annotations

import sys
import uuid
from collections.abc import Callable, Sequence
from typing import Any

from .executor import TasksLost, signals_deferred

__all__ = ["TasksLost", "check_scheduler", "run_on_dask"]


def _quiet(_fraction: float) -> None:
    return None


def _run_one(worker: Callable, task: Any) -> list[dict[str, Any]]:
    """Executed on a Dask worker."""
    return worker(task, _quiet)


def _runs(task: Any) -> int:
    """How many runs a task holds (a studies.sweep.Task, or a dict task with or without "points")."""
    points = task.get("points", []) if isinstance(task, dict) else getattr(task, "points", [])
    return len(points)


def _client_for(scheduler: Any):  # noqa: ANN202
    """A ``distributed.Client`` for an address string, a cluster object, or an existing Client."""
    try:
        from distributed import Client
    except ImportError as exc:  # pragma: no cover - the extra is installed in CI
        raise ValueError(
            "--scheduler needs the optional Dask extra: pip install -e '.[dask]' (package 'distributed')"
        ) from exc
    if isinstance(scheduler, Client):
        return scheduler, False
    address = scheduler if isinstance(scheduler, str) else getattr(scheduler, "scheduler_address", scheduler)
    try:
        return Client(address, timeout="20s"), True
    except OSError as exc:
        raise ValueError(f"cannot reach the Dask scheduler at {address!r}: {exc}") from exc


def check_scheduler(scheduler: str, timeout: str = "10s") -> None:
    """``--scheduler``: reach the cluster now (and let go), so an unreachable address fails before any work
    and before the study's settings are written; a ValueError naming the option."""
    try:
        from distributed import Client
    except ImportError:
        raise ValueError("--scheduler needs the optional Dask extra: pip install -e '.[dask]'") from None
    try:
        Client(scheduler, timeout=timeout).close()
    except (OSError, TimeoutError) as exc:
        raise ValueError(f"--scheduler {scheduler}: cannot reach the Dask scheduler ({' '.join(str(exc).split())})"
                         ) from None


def run_on_dask(
    tasks: Sequence[Any],
    worker: Callable[[Any, Callable[[float], None]], list[dict[str, Any]]],
    on_done: Callable[[Any, list[dict[str, Any]]], None],
    *,
    scheduler: Any,
    weights: Sequence[float] | None = None,
    bar: Any = None,
) -> None:
    """Submit every task to the cluster at ``scheduler``; call ``on_done(task, rows)`` as each finishes.

    ``scheduler`` is an address ("tcp://host:port"), a cluster with ``scheduler_address`` or a Client.
    ``bar`` (a :class:`studies.progress.Progress`) gets ``update(finished weight)``. Tasks that fail are
    reported on stderr and, once all others are done, raised together as :class:`TasksLost`.
    """
    from distributed import as_completed

    if not tasks:
        return
    weights = list(weights) if weights is not None else [1.0] * len(tasks)
    client, own = _client_for(scheduler)
    done_weight = 0.0
    lost: list[tuple[int, str]] = []
    try:
        futures = {}
        batch = uuid.uuid4().hex[:12]  # unique per call: keys never collide with another client's tasks
        for k, task in enumerate(tasks):
            fut = client.submit(_run_one, worker, task, pure=False, key=f"swirl-{batch}-task-{k}")
            futures[fut] = k
        for fut in as_completed(list(futures)):
            k = futures[fut]
            if fut.status == "finished":
                rows = fut.result()
                with signals_deferred():
                    on_done(tasks[k], rows)
                done_weight += weights[k]
                if bar is not None:
                    bar.update(done_weight)
            else:
                exc = fut.exception()
                msg = f"{type(exc).__name__}: {exc}"
                lost.append((k, msg))
                print(f"warning: task {k} ({_runs(tasks[k])} run(s)) lost on the cluster: {msg}", file=sys.stderr)
            fut.release()
    finally:
        if own:
            client.close()
    if lost:
        raise TasksLost(
            f"{len(lost)} of {len(tasks)} task(s) did not finish on the cluster (first: {lost[0][1]}); the "
            "finished runs are saved; rerun the same command to redo the lost ones"
        )

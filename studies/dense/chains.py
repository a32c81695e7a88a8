"""The dense study's runs: independent starts (crystal, compress) and continuation chains (pour, remove).
CGS units (times s, lengths cm).

Independent starts are ordinary sweep tasks (``studies.sweep.Task`` with ``start``). A chain is one task per
(engine, protocol), carrying every seed (a batched engine integrates the seeds' systems together): step by
step it continues each seed's previous state (``reference_dem.starts.drop_in`` / ``take_out``) through
``studies.sweep.run_task``, which saves the last :data:`studies.sweep.SNAPSHOT_PERIODS` periods as
``states/<start>/<engine>_N<n>_seed<k>.npz``; the step's table row then goes beside it as ``.row.json``.

A step has finished when its row is in ``runs.csv`` or in its ``.row.json``: a resumed chain starts after
the last finished step, and finished rows missing from ``runs.csv`` are appended from their ``.row.json``
(the chain task returns its rows only when it ends). A state is checked before it is continued (N, Scene,
engine, seed, engine config): a missing or foreign one is a one-line error naming ``--out``. A step that
fails (a protocol that cannot reach its N, or an engine error) ends that seed's chain with an "error: ..."
row. A complete chain needs no state files: a committed folder may keep only its tables.

Chain roots (not in ``runs.csv``): ``pour`` starts from a ``compress`` pack of ``n_lo - 1`` disks and
``remove`` from the ``crystal`` pack of ``min(n_hi + 1, placement.max_n)`` disks (the only packing at
N = 42 in the paper's dish), each run for ``settle`` + 2 periods.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from reference_dem import Scene, Trajectory, TrajectoryFileError, starts
from reference_dem.atomic import atomic_write_text
from reference_dem.placement import max_n

from .. import engines
from ..physics import fingerprint
from ..sweep import SNAPSHOT_PERIODS, Task, chunk, run_task
from ..table import ResultTable

#: Chained protocols: the direction of their N steps.
DIRECTION = {"pour": +1, "remove": -1}


@dataclass(frozen=True)
class Chain:
    """One protocol's continuation chains on one engine: ``steps`` N values in order, the first the root
    (not a table row); ``begin`` maps each seed to the index of its first unfinished step."""

    engine: str
    config: dict[str, Any]
    start: str
    steps: tuple[int, ...]
    begin: dict[int, int]
    periods: float
    settle: float
    out: str
    scene: dict[str, Any] = field(default_factory=dict)
    git_rev: str = "unknown"
    physics: str = ""  # the rows' physics fingerprint (studies.physics)


def chain_steps(start: str, ns: Sequence[int], scene: dict[str, Any]) -> tuple[int, ...]:
    """The N values of a ``start`` chain over ``ns``: root first."""
    lo, hi = min(ns), max(ns)
    if start == "pour":
        return tuple(range(lo - 1, hi + 1)) if lo > 1 else tuple(range(lo, hi + 1))
    top = min(hi + 1, max_n(Scene(**scene)))
    return tuple(range(top, lo - 1, -1))


def state_path(out: str | Path, start: str, engine: str, n: int, seed: int) -> Path:
    return Path(out) / "states" / start / f"{engine}_N{n}_seed{seed}.npz"


def _row_path(state: Path) -> Path:
    return state.with_suffix(".row.json")


def finished_row(out: str | Path, start: str, engine: str, n: int, seed: int) -> dict[str, Any] | None:
    """The stored row of a finished step, or None if the step has not finished."""
    p = _row_path(state_path(out, start, engine, n, seed))
    if not p.exists():
        return None
    try:
        return json.loads(p.read_text())
    except json.JSONDecodeError:
        return None  # cut short while written: the step reruns


def load_state(out: str | Path, start: str, engine: str, n: int, seed: int, config: dict[str, Any],
               scene: dict[str, Any]) -> Trajectory:
    """The checked state of a finished step; a one-line StartError naming ``--out`` if missing or foreign."""
    path = state_path(out, start, engine, n, seed)
    try:
        traj = Trajectory.load(path)
    except TrajectoryFileError as exc:
        raise starts.StartError(f"--out {out}: cannot continue the {start} chain: {exc}; its N={n} row must be "
                                "rerun (remove it from runs.csv and its .row.json) or choose another --out") from None
    want = {"n": n, "engine": engine, "seed": seed, "scene": Scene(n=n, **scene), "config": config}
    got = {"n": traj.scene.n, "engine": traj.engine, "seed": traj.seed, "scene": traj.scene, "config": traj.config}
    bad = [k for k in want if got[k] != want[k]]
    if bad:
        raise starts.StartError(f"--out {out}: {path} is a foreign state (its {', '.join(bad)} differ from this "
                                "study's); move it away or choose another --out folder")
    return traj


def _root_start(start: str) -> str:
    return "compress" if start == "pour" else "crystal"


def run_chain(chain: Chain, report: Callable[[float], None] | None = None) -> list[dict[str, Any]]:
    """Worker: run the chain's unfinished steps for every seed; returns the new table rows (root excluded)."""
    live = dict(chain.begin)  # seed -> next step index
    rows: list[dict[str, Any]] = []
    total = max(1, sum(len(chain.steps) - b for b in live.values()))
    done = 0
    for k, n in enumerate(chain.steps):
        seeds = [s for s, b in live.items() if b <= k and b < len(chain.steps)]
        if not seeds:
            continue
        inits, runnable, failed = [], [], []
        for s in seeds:
            if k == 0:
                inits.append(starts.initial(_root_start(chain.start), Scene(n=n, **chain.scene), s))
                runnable.append(s)
                continue
            prev = load_state(chain.out, chain.start, chain.engine, chain.steps[k - 1], s, chain.config, chain.scene)
            try:
                inits.append(starts.chained_initial(chain.start, Scene(n=n, **chain.scene), prev, s))
                runnable.append(s)
            except starts.StartError as exc:
                failed.append((s, exc))
        task = Task(chain.engine, chain.config, tuple((n, s) for s in runnable),
                    SNAPSHOT_PERIODS if k == 0 else chain.periods, chain.settle, chain.git_rev, dict(chain.scene),
                    save=tuple((n, s) for s in runnable), traj_dir=str(Path(chain.out) / "states" / chain.start),
                    start=chain.start, initial=tuple(inits), physics=chain.physics)
        new = run_task(task) if runnable else []
        for s, exc in failed:  # the protocol cannot reach N: the seed's chain ends with an error row
            new.append(_error_row(task, n, s, exc))
        for row in new:
            s = int(row["seed"])
            atomic_write_text(_row_path(state_path(chain.out, chain.start, chain.engine, n, s)),
                              json.dumps({**row, "root": k == 0}, default=_json))
            if k > 0:
                rows.append(row)
            if row["status"] != "ok":
                live[s] = len(chain.steps)  # the chain of this seed ends here
        done += len(seeds)
        if report is not None:
            report(done / total)
    return rows


def _error_row(task: Task, n: int, seed: int, exc: Exception) -> dict[str, Any]:
    """An "error: ..." row for a step that could not start (the same columns as run_task's rows)."""
    from ..sweep import BASE_COLUMNS
    from ..sweep_task import contact_words, task_scene

    row: dict[str, Any] = {c: math.nan for c in BASE_COLUMNS}
    row.update(engine=task.engine, engine_code=engines.get(task.engine).code,
               contact_model=contact_words(task.engine, task.config, task_scene(task, n)), n=n, seed=seed,
               status=f"error: {exc}", periods=task.periods, settle=task.settle, dt=task.config.get("dt"),
               wall_s=0.0, steps="", config=json.dumps(dict(task.config), sort_keys=True), git_rev=task.git_rev,
               start=task.start)  # fmt: skip
    return row


def _json(obj: Any) -> Any:
    try:
        return obj.item()
    except AttributeError:
        return str(obj)


def plan_chains(out: Path, table: ResultTable, start: str, engine: str, config: dict[str, Any], ns: Sequence[int],
                seeds: Sequence[int], periods: float, settle: float, scene: dict[str, Any],
                git_rev: str) -> Chain | None:
    """The chain task still to run (None if finished); finished rows missing from ``table`` are appended.

    A step has finished if its row is in ``table`` or beside its state (``.row.json``); the steps before a
    finished one have too (a chain is sequential), so a complete chain needs no state files (the committed
    folder keeps only the tables). To continue an unfinished chain, the last finished step's state is
    loaded and checked now (a missing or foreign one is a one-line error naming --out).
    """
    steps = chain_steps(start, ns, scene)
    stored = {table.key_of(r): r for r in table.rows}
    begin = {}
    for s in seeds:
        rows: dict[int, dict[str, Any]] = {}
        for k, n in enumerate(steps):
            key = table.key_of({"start": start, "engine": engine, "n": n, "seed": s})
            row = finished_row(out, start, engine, n, s)
            if row is not None:
                rows[k] = row
            elif k > 0 and key in stored:
                rows[k] = stored[key]
        last = max(rows, default=-1)
        for k in range(1, last + 1):
            if k in rows and table.key_of(rows[k]) not in stored:
                table.append({c: rows[k].get(c, "") for c in table.columns})
        failed = [k for k in rows if rows[k]["status"] != "ok"]
        begin[s] = len(steps) if failed or last == len(steps) - 1 else last + 1
        if begin[s] < len(steps) and last >= 0:
            load_state(out, start, engine, steps[last], s, config, scene)  # a missing or foreign state fails now
    if all(b >= len(steps) for b in begin.values()):
        return None
    return Chain(engine, dict(config), start, steps, begin, periods, settle, str(out), dict(scene), git_rev,
                 fingerprint(engine, config, scene, start, periods, settle))


def plan_independent(table: ResultTable, start: str, engine: str, config: dict[str, Any], ns: Sequence[int],
                     seeds: Sequence[int], periods: float, settle: float, scene: dict[str, Any], git_rev: str,
                     jobs: int, batch_disks: int) -> tuple[list[Task], list[float]]:
    """Sweep tasks (and their costs [CPU s]) of the rows of an engine-free start not yet in ``table``."""
    done = table.done()
    todo = [(n, s) for s in seeds for n in ns
            if table.key_of({"start": start, "engine": engine, "n": n, "seed": s}) not in done]
    if not todo:
        return [], []
    eng = engines.get(engine)
    cfg = eng.config_from_dict(config)
    cost = {n: eng.cost(Scene(n=n, **scene), cfg, periods, settle) for n in {n for n, _ in todo}}
    tasks, weights = [], []
    for points in chunk(eng, todo, [cost[n] for n, _ in todo], batch_disks, jobs):
        tasks.append(Task(engine, dict(config), tuple(points), periods, settle, git_rev, dict(scene), start=start,
                          physics=fingerprint(engine, config, scene, start, periods, settle)))
        weights.append(sum(cost[n] for n, _ in points))
    return tasks, weights


def chain_cost(chain: Chain) -> float:
    eng = engines.get(chain.engine)
    cfg = eng.config_from_dict(chain.config)
    return sum(eng.cost(Scene(n=n, **chain.scene), cfg, chain.periods, chain.settle)
               for s, b in chain.begin.items() for n in chain.steps[b:])

"""One task of a sweep (``studies.sweep``): what a worker runs and the rows it returns. CGS units (times s,
lengths cm, angular velocities rad/s).

A :class:`Task` is picklable (local pools and Dask workers): ``points`` (N, seed) of one cell on one engine.
:func:`run_task` simulates them through the engine's door and returns one row per point (columns
:data:`BASE_COLUMNS` after the cell's tags; a system the engine could not finish is a row with status
``error: <message>``); :func:`chunk` splits a sweep's missing points into tasks by ``Engine.cost``.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from reference_dem import Scene, Trajectory, observables, starts
from reference_dem import floor_contact as floor
from reference_dem.atomic import inside, safe_part
from reference_dem.schedule import make_schedule
from reference_dem.trajectory import legacy_engine_code

from . import engines
from .executor import balanced_chunks

#: Columns of every study table after the cell's tags (a contract: extend, never rename).
BASE_COLUMNS = [
    "engine", "n", "seed", "status", *observables.SUMMARY_KEYS,
    "periods", "settle", "dt", "wall_s", "steps", "config", "git_rev", "contact_model", "start", "engine_code",
    "physics",
]  # fmt: skip
#: The floor-contact columns of a floor run's row (``reference_dem.floor_contact.KEYS``: airborne_fraction [-],
#: max_hop, max_floor_penetration, mean_floor_penetration [cm], over the recorded frames): a study whose rows run
#: on a floor (``swirl study floor``) adds them after the observables (:func:`columns_with`); a planar run's row
#: has none of them (another study's table has no such columns).
FLOOR_COLUMNS = list(floor.KEYS)


def columns_with(extra: Sequence[str]) -> list[str]:
    """:data:`BASE_COLUMNS` with the columns ``extra`` after the observables (before ``periods``)."""
    at = BASE_COLUMNS.index("periods")
    return [*BASE_COLUMNS[:at], *extra, *BASE_COLUMNS[at:]]


#: Drive periods kept in the snapshot trajectories a sweep saves.
SNAPSHOT_PERIODS = 2.0
#: Largest estimated cost [CPU s, Engine.cost] of one batched task. An interruption loses the tasks in
#: progress, so this bounds the loss to about ``jobs`` x 20 CPU s whatever ``--batch-disks`` says; the price is
#: throughput (bench_scaling_batch.csv, compiled backend: 0.040 us per disk-step in a 318-disk batch, 0.034 in a
#: 903-disk one).
MAX_TASK_S = 20.0

Point = tuple[int, int]  # (N, seed)


@dataclass(frozen=True)
class Task:
    """Work for one worker: ``points`` (N, seed) of one cell on one engine (picklable, for pools and Dask).

    ``config`` is the engine config's ``to_dict()``; ``save`` lists points whose last
    :data:`SNAPSHOT_PERIODS` periods go to ``traj_dir/<engine>_N<n>_seed<k>.npz``. ``start`` names the
    start protocol (``reference_dem.starts``; "crystal", today's, lets the engine place the disks) and
    ``initial``, if given, the initial state dict of each point (for protocols that continue a run).
    ``physics`` is the rows' physics fingerprint (``studies.physics``), computed where the sweep is planned.
    """

    engine: str
    config: Mapping[str, Any]
    points: tuple[Point, ...]
    periods: float
    settle: float
    git_rev: str = "unknown"
    scene: Mapping[str, Any] = field(default_factory=dict)
    tags: Mapping[str, Any] = field(default_factory=dict)
    save: tuple[Point, ...] = ()
    traj_dir: str = ""
    start: str = "crystal"
    initial: tuple[dict | None, ...] = ()
    physics: str = ""

    def scenes(self) -> list[Scene]:
        return [Scene(n=n, **self.scene) for n, _ in self.points]


def fill_engine_code(rows: Sequence[dict[str, Any]]) -> None:
    """Rows written before the ``engine_code`` column get their entry's engine code (``engine`` has always
    named the registry entry, i.e. the model), so a resumed table is rewritten with the right values."""
    for row in rows:
        if not row.get("engine_code"):
            name = row.get("engine", "")
            row["engine_code"] = engines.get(name).code if name in engines.ENGINES else legacy_engine_code(name)


def contact_words(engine: str, config: Mapping[str, Any], scene: Scene | None = None) -> str:
    """The ``contact_model`` cell of a row of ``engine`` run with ``config`` (its ``to_dict()``) on ``scene``
    (None: not known): the law as run (``Engine.describe_contact_in``), so a non-default law parameter is never
    labelled as the default's, nor MuJoCo's frictionless condim 1 at mu = 0 as its friction cone."""
    entry = engines.get(engine)
    return described_contact(entry, entry.config_from_dict(dict(config)), scene)


def described_contact(entry: Any, config: Any, scene: Scene | None = None) -> str:
    """``entry``'s contact words of a run of the config object ``config`` on ``scene`` (None: not known); on the
    floor they name the floor's contact (``studies.labels.contact_words_of``)."""
    from .labels import contact_words_of

    return contact_words_of(entry, config, scene)


def contact_words_need_scene(engine: str, config: Mapping[str, Any]) -> bool:
    """True where the ``contact_model`` words of a row of ``engine`` with ``config`` depend on its Scene
    (MuJoCo's planar model with condim None: condim 1 where a friction coefficient is 0), so they cannot be
    remade from the row's config alone: the row's own words, written with its Scene, are its record."""
    entry = engines.get(engine)
    need = getattr(entry, "contact_words_need_scene", None)
    return need is not None and bool(need(entry.config_from_dict(dict(config))))


def task_scene(task: Task, n: int) -> Scene | None:
    """The Scene of ``task``'s system of N = ``n`` (its contact words may depend on it), None where it cannot be
    built (that row is an error row whatever its words)."""
    try:
        return Scene(n=n, **task.scene)
    except (TypeError, ValueError):
        return None


def _row(task: Task, point: Point, result: Trajectory | Exception, wall: float | None) -> dict[str, Any]:
    """The table row of one system: its observables, or status "error: ..." and NaN observables."""
    row: dict[str, Any] = {c: math.nan for c in BASE_COLUMNS}
    ok = isinstance(result, Trajectory)
    info = dict(result.info) if ok else {}
    if ok:
        row.update(observables.run_summary(result))
        if floor.recorded(result):  # a run on a floor: its hops and floor penetration (FLOOR_COLUMNS)
            row.update(floor.floor_contact(result))
    row.update(task.tags)
    row.update(
        engine=task.engine, engine_code=engines.get(task.engine).code,
        contact_model=contact_words(task.engine, task.config, task_scene(task, point[0])), n=point[0], seed=point[1],
        status="ok" if ok else f"error: {result}", periods=task.periods, settle=task.settle,
        dt=info.get("dt", task.config.get("dt")), wall_s=info.get("wall_s", math.nan) if wall is None else wall,
        steps=info.get("steps", ""), config=json.dumps(dict(task.config), sort_keys=True), git_rev=task.git_rev,
        start=task.start, physics=task.physics,
    )  # fmt: skip
    return row


def run_task(task: Task, report: Callable[[float], None] | None = None) -> list[dict[str, Any]]:
    """Worker: simulate ``task.points`` on ``task.engine``; one row per point, in order."""
    engine = engines.get(task.engine)
    config = engine.config_from_dict(dict(task.config))
    t0 = time.perf_counter()
    scenes = task.scenes()
    inits = list(task.initial) or [starts.initial(task.start, sc, s)
                                   for sc, (_, s) in zip(scenes, task.points, strict=True)]
    # Engines that can keep only the last frames do (the observables accumulate while they run): a row needs
    # the summary, and a saved point its last SNAPSHOT_PERIODS periods.
    stream = {}
    if engine.streams:
        sched = make_schedule(scenes[0].period, config.dt, task.periods, task.settle)
        frame_s = sched.sample_every * config.dt
        stream["keep_frames"] = int(math.ceil(SNAPSHOT_PERIODS * scenes[0].period / frame_s)) + 2
    results = engine.simulate(scenes, config, periods=task.periods, settle=task.settle,
                              seeds=[s for _, s in task.points], progress=report,
                              initial=None if all(i is None for i in inits) else inits, **stream)
    wall = time.perf_counter() - t0
    disks = sum(n for n, _ in task.points)
    rows = []
    for point, result in zip(task.points, results, strict=True):
        # A batch shares its wall time by disk count, so rows compare across engines; a lone run keeps the
        # engine's own timing (or the elapsed time if it failed).
        share = wall * point[0] / disks if len(task.points) > 1 else (None if isinstance(result, Trajectory)
                                                                     else wall)
        rows.append(_row(task, point, result, share))
        if point in task.save and isinstance(result, Trajectory):
            keep = result.after(result.t[-1] - SNAPSHOT_PERIODS * result.scene.period)
            name = safe_part(f"{task.engine}_N{point[0]}_seed{point[1]}.npz", "a trajectory's name")
            keep.save(inside(Path(task.traj_dir).parent, Path(task.traj_dir).name, name))  # never through a link
    return rows


def chunk(engine: engines.Engine, todo: Sequence[Point], costs: Sequence[float], batch_disks: int,
          min_chunks: int = 1, max_task_s: float = MAX_TASK_S) -> list[list[Point]]:
    """Split points into tasks: a batched engine gets at least ``min_chunks`` tasks of at most about
    ``batch_disks`` disks and ``max_task_s`` estimated CPU s each, balanced by ``costs``; another engine one
    point per task, dearest first."""
    if batch_disks < 1:
        raise ValueError(f"--batch-disks must be an integer >= 1, got {batch_disks}")
    if engine.batched:
        n_chunks = max(min_chunks, math.ceil(sum(n for n, _ in todo) / batch_disks),
                       math.ceil(sum(costs) / max_task_s))
        return balanced_chunks(list(todo), list(costs), n_chunks)
    order = sorted(range(len(todo)), key=lambda k: -costs[k])
    return [[todo[k]] for k in order]

"""The one sweep runner of the studies (reversal, ablation, phase): typed tasks, one chunking, one cost
model, one failure handling, one column list. CGS units (times s, lengths cm, angular velocities rad/s).

A :class:`Sweep` is a grid of :class:`Cell` s (Scene and per-engine config overrides, tagged by table
columns) x engines x N x seeds, run for ``settle + periods`` drive periods each. :meth:`Sweep.run` skips
the rows already in ``out/runs.csv``, splits the rest into :class:`Task` s (an engine with ``batched``
integrates many points in one task, sized by ``--batch-disks`` and balanced by ``Engine.cost``; another
runs one point per task), runs them on the local pool or a Dask cluster (``studies.executor``) with an ETA
weighted by ``Engine.cost``, and appends each task's rows (fsync'd) as it finishes. A system the engine
could not finish becomes a row with status ``error: <message>``; the others are kept.

A task, what a worker does with it and the rows it returns live in ``studies/sweep_task.py``; the grid
(:class:`Cell`, stored settings read forward by :func:`upgrade_cells`) in ``studies/sweep_grid.py`` (their names
are importable from here too); this module holds the runner (:class:`Sweep`: checks, plan, resume, budget, lock,
provenance).

Columns: the cell's tags, then :data:`BASE_COLUMNS` (with a study's ``extra_columns`` after the observables: the
floor study's hops and floor penetration, ``studies.sweep_task.FLOOR_COLUMNS``), whose observables are
``reference_dem.observables.SUMMARY_KEYS`` (so adding an observable adds a column, and older tables
resume with it empty, see ``studies.table``).
"""

from __future__ import annotations

import contextlib
import json
import math
import sys
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from reference_dem import Scene, StabilityError, starts
from reference_dem.arguments import check_seed
from reference_dem.placement import check_fits

from . import engines
from .engines.cost import point_share
from .executor import run_tasks
from .folder_lock import locked
from .options import cli_spelling, first_line, warn_unused
from .physics import check_physics, fingerprint
from .rows import RUN_KINDS, folder_grid, foreign_reason
from .study_options import check_scene
from .sweep_grid import Cell, upgrade_cells
from .sweep_task import (
    BASE_COLUMNS,
    MAX_TASK_S,
    SNAPSHOT_PERIODS,
    Point,
    Task,
    chunk,
    columns_with,
    fill_engine_code,
    run_task,
)
from .table import ResultTable, TableError, check_settings, format_cell, git_revision, provenance

#: Columns that identify a row after the cell's key tags.
KEY = ["engine", "n", "seed"]


# ---- the sweep ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Sweep:
    """A study's grid: ``cells`` x ``engines`` (run now) x ``n`` x the engine's ``seeds``.

    ``configs`` maps each engine to its config's ``to_dict()``; ``tag_columns`` are the cells' tag columns
    (table columns before :data:`BASE_COLUMNS`), ``key_tags`` those that identify a row.
    """

    label: str
    out: Path
    n: tuple[int, ...]
    seeds: Mapping[str, Sequence[int]]
    periods: float
    settle: float
    configs: Mapping[str, Mapping[str, Any]]
    engines: tuple[str, ...]
    cells: tuple[Cell, ...] = (Cell(),)
    tag_columns: tuple[str, ...] = ()
    key_tags: tuple[str, ...] = ()
    save: tuple[Point, ...] = ()
    batch_disks: int = 1000
    min_chunks: int = 1
    start: str = "crystal"
    #: Columns after the observables beyond BASE_COLUMNS (the floor study's FLOOR_COLUMNS), NaN in a row
    #: that has no value for them (an error row).
    extra_columns: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        # N and seeds as ints (integral floats accepted, as the engines accept them): a seed of 1.0, which an
        # engine runs as seed 1, was keyed "1.0" in runs.csv, a duplicate of seed 1 no rerun recognised.
        object.__setattr__(self, "n", tuple(check_seed(n, "N") for n in self.n))
        object.__setattr__(self, "seeds", {name: [check_seed(s, f"seed of {name}") for s in seeds]
                                           for name, seeds in self.seeds.items()})

    @property
    def columns(self) -> list[str]:
        return [*self.tag_columns, *columns_with(self.extra_columns)]

    def table(self) -> ResultTable:
        table = ResultTable(self.out / "runs.csv", self.columns, [*self.key_tags, *KEY], derived=["engine_code"],
                            kinds=RUN_KINDS)
        fill_engine_code(table.rows)
        return table

    def validate(self) -> None:
        """Fail before any work (and before settings.json is written) on an N or cell that does not fit, or
        an engine config that one of the scenes it will run refuses (e.g. a dt past a stability limit for
        one cell): every (cell, engine, N) of the plan is checked now, not when its first task starts."""
        for start in dict.fromkeys([self.start, *(c.start for c in self.cells if c.start)]):
            if starts.check_start(start) not in starts.ENGINE_FREE:
                raise ValueError(f"--start {start}: continues an engine run, which only `swirl study dense` "
                                 f"chains; a sweep takes {' or '.join(starts.ENGINE_FREE)}")
        notes: list[str] = []
        for c in self.cells:
            for n in self.n:
                check_fits(Scene(n=n, **c.scene))
            for name in self.engines:
                if not c.runs_on(name):
                    continue
                engine = engines.get(name)
                where = ", ".join(f"{k} {v}" for k, v in c.tags.items()) or "the paper's scene"
                warn_unused(engine, engine.config_from_dict({**self.configs[name], **c.config.get(name, {})}),
                            list(c.scene), lambda field: f"Scene.{field} (set by cells of this study)")
                for n in self.n:
                    try:
                        engine.config_from_dict({**self.configs[name], **c.config.get(name, {})}).validate(
                            Scene(n=n, **c.scene))
                    except (StabilityError, ValueError, TypeError) as exc:
                        raise ValueError(f"engine {name} (--dt-{name}/--set-{name}) at {where}, N = {n}: "
                                         + cli_spelling(first_line(exc), f"--set-{name}")) from None
                unstable = engine.unstable_dt_warning(Scene(n=self.n[0], **c.scene), engine.config_from_dict(
                    {**self.configs[name], **c.config.get(name, {})}), f"--dt-{name}")
                if unstable:
                    notes.append(f"{where}: {unstable}")
        # Warned only once every cell passed: a plan some cell refuses is said once, as that error.
        for note in notes:
            warnings.warn(note, stacklevel=2)

    def plan(self, table: ResultTable, git_rev: str) -> tuple[list[Task], list[float]]:
        """The tasks not yet in ``table`` (dearest first) and their estimated costs [CPU s]."""
        done = table.done()
        tasks, weights = [], []
        for c in self.cells:
            for name in self.engines:
                if not c.runs_on(name):
                    continue
                todo = [(n, s) for s in self.seeds[name] for n in c.ns(self.n)
                        if table.key_of({**c.tags, "engine": name, "n": n, "seed": s}) not in done]
                if not todo:
                    continue
                engine = engines.get(name)
                cfg = {**self.configs[name], **c.config.get(name, {})}
                config = engine.config_from_dict(cfg)
                start = c.start or self.start
                made_by = fingerprint(name, cfg, c.scene, start, self.periods, self.settle)
                # A point's share of a task (a batched engine's per-step overhead is the task's, not the
                # point's: Engine.batch_cost); a task's weight is what the whole task is estimated to cost.
                cost = {n: point_share(engine, Scene(n=n, **c.scene), config, self.periods, self.settle)
                        for n in sorted({n for n, _ in todo})}
                for points in chunk(engine, todo, [cost[n] for n, _ in todo], self.batch_disks, self.min_chunks):
                    tasks.append(Task(name, cfg, tuple(points), self.periods, self.settle, git_rev, dict(c.scene),
                                      dict(c.tags), tuple(p for p in self.save if p in points), str(self.out / "traj"),
                                      start, physics=made_by))
                    weights.append(engine.batch_cost([Scene(n=n, **c.scene) for n, _ in points], config,
                                                     self.periods, self.settle))
        order = sorted(range(len(tasks)), key=lambda k: -weights[k])  # the pool's last tasks are short ones
        return [tasks[k] for k in order], [weights[k] for k in order]

    def foreign_rows(self, table: ResultTable) -> list[str]:
        """Rows of ``table`` that the folder's records cannot have made (``studies.rows.foreign_reason``: an
        engine outside the registry or the folder's settings, an N, seed or cell outside its recorded grid) or
        made with other settings than this sweep's (run length, start, or, for the cells and engines of this
        sweep, a config field with another value), one description each, naming the row's line. A field a
        row does not record (added to the config since) is no conflict, as in ``check_settings``."""
        cells = {tuple(format_cell(c.tags.get(t, "")) for t in self.key_tags): c for c in self.cells}
        grid = folder_grid(self.out)
        bad = []
        for line, row in zip(table.lines, table.rows, strict=True):
            ident = ", ".join(f"{k} {row.get(k, '')}" for k in (*self.key_tags, *KEY))
            problem = self._other_settings(row, cells) or foreign_reason(row, grid)
            if problem:
                bad.append(f"line {line} ({ident}): {problem}")
        return bad

    def _other_settings(self, row: Mapping[str, str], cells: Mapping[tuple[str, ...], Cell]) -> str | None:
        """How ``row`` was made otherwise than this sweep would make it (run length, start, config), or None."""
        for name, want in (("periods", self.periods), ("settle", self.settle)):
            try:
                same = float(row.get(name, "")) == float(want)
            except ValueError:
                same = False
            if not same:
                return f"{name} {row.get(name)!r}, the folder's {want:g}"
        cell = cells.get(tuple(row.get(t, "") for t in self.key_tags))
        # A row of a cell not run now (--only) is checked against the folder's starts by foreign_reason (the
        # folder's grid: its own start and its cells'), not against this sweep's.
        start = (cell.start if cell is not None else None) or self.start
        if cell is not None and row.get("start", "") not in ("", start):
            return f"start {row['start']}, the folder's {start}"
        name = row.get("engine", "")
        if cell is None or name not in self.configs or not row.get("config"):
            return None
        try:
            made = json.loads(row["config"])
        except ValueError:
            return f"unreadable config {row['config'][:40]!r}"
        want = {**self.configs[name], **cell.config.get(name, {})}
        diff = [k for k in made if k in want and made[k] != want[k]]
        return f"{name} config {diff[0]} = {made[diff[0]]!r}, the folder's {want[diff[0]]!r}" if diff else None

    def memory(self, tasks: Sequence[Task], jobs: int) -> float:
        """Estimated peak memory [bytes] of running ``tasks`` on ``jobs`` local workers: each worker's process
        and the recorded frames of the dearest tasks running at once (``studies.budget``)."""
        from . import engines
        from .budget import PROCESS_BYTES, run_bytes
        from .sweep_task import SNAPSHOT_PERIODS

        # An engine that streams keeps the last SNAPSHOT_PERIODS of frames only (sweep_task.run_task).
        per_task = sorted((sum(run_bytes(sc.n, sc.period, float(t.config["dt"]), t.periods, t.settle,
                                         kept_periods=SNAPSHOT_PERIODS if engines.get(t.engine).streams else None)
                               for sc in t.scenes()) for t in tasks), reverse=True)
        return min(jobs, max(len(tasks), 1)) * PROCESS_BYTES + sum(per_task[:jobs])

    def run(self, settings: dict[str, Any], *, growable: Sequence[str] = (), extendable: Sequence[str] = (),
            jobs: int = 2,
            scheduler: str | None = None, yes: bool = True, estimate: bool = False,
            lower: str = "--n, --seeds, --periods or --engines",
            derive: Callable[[], object] | None = None, allow_mixed_physics: bool = False) -> ResultTable:
        """Check ``settings`` against ``out/settings.json`` (except the ``growable`` ones, which only add rows
        and are recorded in provenance.json; ``extendable``: lists that may gain items at their end,
        ``check_settings``' extend) and every stored row against them, then run every missing row,
        appending rows as tasks finish. The folder is locked meanwhile (``studies.folder_lock``); a run with
        nothing to do writes nothing. Before it starts it prints its estimated time and memory; above the
        thresholds of ``studies.budget`` it starts only with ``yes`` (the command line's ``--yes``) or a yes
        at a terminal, and otherwise refuses naming ``lower``, the options that make it smaller.

        ``derive`` writes the folder's derived tables (the N_c tables, through ``studies.derived``): it is
        called under the lock once the rows are complete, inside the runs' provenance entry (which then
        records the analysis settings and the files written), or, with nothing to run, on its own.

        Rows made by other physics (``studies.physics``: engine code or settings) than the ones to be added
        refuse the run in one line unless ``allow_mixed_physics`` (``--allow-mixed-physics``).

        ``estimate`` (``--estimate``): every check, the plan and the estimate are made and printed as for a run,
        then it returns without running, deriving or writing anything (no folder, lock, table or settings)."""
        self.validate()
        if isinstance(scheduler, str):
            from .dask_executor import check_scheduler

            check_scheduler(scheduler)

        # An estimate only reads: it takes no lock, which would make the folder and leave a lock file to race.
        with contextlib.nullcontext() if estimate else locked(self.out):
            # A folder holds one scene (none stored: the paper's).
            check_scene(self.out, settings.get("scene"), settings.get("study"))
            write_settings = check_settings(self.out, dict(settings), upgrade=upgrade_cells, defer=True,
                                            grow=growable, extend=extendable)
            fresh = not (self.out / "runs.csv").exists()
            table = self.table()
            if not estimate:  # under the lock: the file loses its torn/duplicated rows (an estimate writes nothing)
                table.repair()
            foreign = self.foreign_rows(table)
            if foreign:
                raise TableError(f"{table.path}: {len(foreign)} row(s) were made with other settings than "
                                 f"{self.out / 'settings.json'} or lie outside the folder's grid and engines (first: "
                                 f"{foreign[0]}); move them out of the table, or choose another --out folder")
            done = len(table.done())
            git_rev = git_revision()
            tasks, weights = self.plan(table, git_rev)
            n_runs = sum(len(t.points) for t in tasks)
            print(f"{self.label} study in {self.out}: {n_runs} runs to do, {done} already done, in {len(tasks)} "
                  f"tasks; jobs = {jobs}" + (f", scheduler {scheduler}" if scheduler else ""), file=sys.stderr)
            if not n_runs:
                if derive is not None and not estimate:
                    derive()
                return table
            physics = check_physics(table, {((*(format_cell(t.tags.get(k, "")) for k in self.key_tags),), t.engine):
                                            t.physics for t in tasks}, self.key_tags, allow_mixed_physics)
            from .budget import check_budget, wall_estimate

            try:
                check_budget(f"{self.label} study", sum(weights), wall_estimate(weights, jobs),
                             self.memory(tasks, jobs), jobs, yes, lower, estimate)
            except ValueError:
                if fresh:  # not started: leave no empty table behind
                    table.path.unlink(missing_ok=True)
                raise
            if estimate:
                return table
            warn_short(self.periods)
            engines.say_first_use({(t.engine, json.dumps(t.config, sort_keys=True)): t.config for t in tasks})
            write_settings()
            with provenance(self.out, git_rev=git_rev, runs=n_runs, physics=physics,
                            **({"allow_mixed_physics": True} if allow_mixed_physics else {}),
                            **{k: settings[k] for k in growable}) as entry:
                entry["finished_runs"] = 0

                def on_done(task: Task, rows: list[dict[str, Any]]) -> None:
                    for row in rows:
                        table.append({**dict.fromkeys(self.extra_columns, math.nan), **row})
                    entry["finished_runs"] += len(rows)

                run_tasks(tasks, run_task, on_done, jobs=jobs, weights=weights, label=self.label,
                          scheduler=scheduler)
                failed = None
                if derive is not None:
                    try:  # a table without a finished run has no N_c: said after the entry, which is complete
                        derive()
                    except ValueError as exc:
                        failed = exc
            if failed is not None:
                raise failed
        return table


# ---- command-line options, shared by the studies --------------------------------------------------------


def warn_short(periods: float) -> None:
    """One note on stderr when the runs are too short for error bars (block errors need 2 periods)."""
    if periods < 2:
        print(f"note: --periods {periods:g} < 2: the error columns (f_err, D_err, ...) will be nan, because each "
              "block average spans at least one drive period and an error needs >= 2 blocks", file=sys.stderr)


__all__ = ["BASE_COLUMNS", "KEY", "MAX_TASK_S", "SNAPSHOT_PERIODS", "Cell", "Point", "Sweep", "Task",
           "chunk", "fill_engine_code", "run_task", "upgrade_cells", "warn_short"]

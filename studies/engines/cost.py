"""What a run costs, from a measured table: the model behind ``Engine.cost`` (CPU seconds of one core) and so
behind every "estimated ~..." line and the 15-minute question of ``studies.budget``. CGS units, times in s.

The table, ``studies/results/bench/cost/engine_cost.csv`` (made by ``python -m studies.bench.cost_bench``, which names
its command and git revision in every row), holds per *cost variant* (an engine entry with the settings that
move its cost: the soft-disk backend, MuJoCo's floor and its friction; :meth:`Engine.cost_variant`) and N in
the paper's dish the process CPU seconds of one study task (``studies.sweep_task.run_task``: the start, the
engine, the observables), split into ``setup_s`` (what a run costs besides its steps) and ``step_s`` (one
step). A run of N disks at packing fraction phi (``Scene.packing_fraction``) for ``steps`` steps costs

    cpu = setup(N) + steps * (a + N * g(phi))

* ``a`` [s]: the per-step cost that does not grow with N (the engine's loop, its checks, the recording).
  For a batched engine the table also holds a ``kind = batch`` row, all its N in one task, whose per-step
  cost S pays ``a`` once where the K runs alone pay it K times: ``a = (sum s(N) - S) / (K - 1)``. Otherwise
  the intercept of the straight line through the per-step costs s(N) at N <= :data:`SPARSE_N` (few contacts
  there), kept within [0, min s] so that the model gives back every measured s(N);
* ``g(phi)`` [s]: the cost of one disk-step, ``(s(N) - a) / N`` at each measured N, linear in the packing
  fraction between them (contacts per disk grow with it: MuJoCo's per-step cost more than doubles from
  N = 37 to 42) and held at the ends (a large dish at the paper's density costs what the paper's dish does);
* ``setup(N)`` [s]: linear in N between the measured N, proportional to N beyond the largest.

The step count is ``(settle + periods) * period / dt`` at the config's own dt; a step's cost is taken as the
same at every dt. A batch (``Engine.batched``: one call integrates many systems) pays ``a`` once a step:
:func:`batch_cost`. An entry without rows in the table keeps the generic guess ``Engine.disk_step_cost``
per disk-step. What is not counted: starting Python and the libraries, and loading the compiled kernels
(seconds, once per process).
"""

from __future__ import annotations

import csv
import functools
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from reference_dem import Scene

#: The per-step cost that does not grow with N is read off the measured N up to this (few contacts).
SPARSE_N = 16
#: The measured table (package data: ``studies/results/bench/*/*.csv``).
TABLE = Path(__file__).resolve().parents[1] / "results" / "bench" / "cost" / "engine_cost.csv"

__all__ = ["TABLE", "CostModel", "batch_cost", "model", "point_share", "run_cost", "steps_of"]


@dataclass(frozen=True)
class CostModel:
    """The cost of one variant, read from the table: ``a`` [s per step], ``g`` [s per disk-step] at the
    packing fractions ``phi`` (ascending), ``setup`` [s] at the disk counts ``n`` (ascending)."""

    variant: str
    a: float
    phi: tuple[float, ...]
    g: tuple[float, ...]
    n: tuple[int, ...]
    setup: tuple[float, ...]

    def per_step(self, scene: Scene) -> float:
        """CPU seconds of one step of ``scene``."""
        return self.a + scene.n * self.disk_step(scene.packing_fraction)

    def disk_step(self, phi: float) -> float:
        """CPU seconds of one disk-step at packing fraction ``phi``."""
        return float(np.interp(phi, self.phi, self.g))

    def setup_s(self, n: int) -> float:
        """CPU seconds of one run of ``n`` disks besides its steps."""
        if n > self.n[-1]:
            return self.setup[-1] * n / self.n[-1]
        return float(np.interp(n, self.n, self.setup))


def steps_of(scene: Scene, config: Any, periods: float, settle: float) -> float:
    """Steps of a run of ``settle + periods`` drive periods at ``config.dt``."""
    return (periods + settle) * scene.period / config.dt


@functools.lru_cache(maxsize=4)
def _read(path: Path) -> dict[str, CostModel]:
    if not path.exists():
        return {}
    rows: dict[str, list[dict[str, str]]] = {}
    with path.open(newline="") as f:
        for row in csv.DictReader(f):
            rows.setdefault(row["variant"], []).append(row)
    out = {}
    for variant, rs in rows.items():
        runs = [r for r in rs if (r.get("kind") or "run") == "run"]
        by_n = {int(r["n"]): (float(r["phi"]), float(r["setup_s"]), float(r["step_s"])) for r in runs}
        ns = sorted(by_n)
        sparse = [n for n in ns if n <= SPARSE_N]
        if len(sparse) < 2:
            continue  # no split of the per-step cost: the generic guess prices it
        steps = [by_n[n][2] for n in ns]
        batch = [float(r["step_s"]) for r in rs if r.get("kind") == "batch"]
        if batch:
            # The measured N run alone and all together: the together run pays a once instead of K times. Not
            # capped at min s: a lone N = 1 skips the pair arrays a batch pays for once (numpy: 80 us a step
            # alone, a = 108 us), so it is priced a little high rather than every batch 1.5x.
            a = max((sum(steps) - batch[0]) / (len(ns) - 1), 0.0)
        else:
            a = min(max(float(np.polyfit(sparse, [by_n[n][2] for n in sparse], 1)[1]), 0.0), min(steps))
        phis = [by_n[n][0] for n in ns]
        g = [max(by_n[n][2] - a, 0.0) / n for n in ns]
        out[variant] = CostModel(variant, a, tuple(phis), tuple(g), tuple(ns),
                                 tuple(max(by_n[n][1], 0.0) for n in ns))
    return out


def model(variant: str, path: Path = TABLE) -> CostModel | None:
    """The cost model of ``variant`` from the table at ``path`` (None if the table has no rows for it)."""
    return _read(path).get(variant)


def run_cost(engine: Any, scene: Scene, config: Any, periods: float, settle: float = 0.0) -> float:
    """Estimated CPU seconds of one run of ``scene`` on ``engine`` with ``config``."""
    m = model(engine.cost_variant(config))
    steps = steps_of(scene, config, periods, settle)
    if m is None:
        return steps * max(scene.n, 1) * engine.disk_step_cost(config)
    return m.setup_s(scene.n) + steps * m.per_step(scene)


def batch_cost(engine: Any, scenes: Sequence[Scene], config: Any, periods: float, settle: float = 0.0) -> float:
    """Estimated CPU seconds of one task running ``scenes`` together: a batched engine's per-step cost ``a``
    is paid once a step for the whole batch, every other engine's runs one after the other."""
    m = model(engine.cost_variant(config))
    if m is None or not engine.batched or len(scenes) < 2:
        return sum(run_cost(engine, sc, config, periods, settle) for sc in scenes)
    steps = max(steps_of(sc, config, periods, settle) for sc in scenes)
    return (sum(m.setup_s(sc.n) for sc in scenes)
            + steps * (m.a + sum(sc.n * m.disk_step(sc.packing_fraction) for sc in scenes)))



def point_share(engine: Any, scene: Scene, config: Any, periods: float, settle: float = 0.0) -> float:
    """Estimated CPU seconds one run adds to a task of ``engine``: its whole cost, or in a batched engine's
    task its set-up and disk-steps only (the per-step overhead is the task's; :func:`batch_cost`)."""
    m = model(engine.cost_variant(config))
    if m is None or not engine.batched:
        # The engine's own cost: an entry may price a variant without rows from another's (Bullet's floor,
        # MuJoCo's condim-6 floor), which run_cost alone would price by the generic guess.
        return engine.cost(scene, config, periods, settle)
    return m.setup_s(scene.n) + steps_of(scene, config, periods, settle) * scene.n * m.disk_step(
        scene.packing_fraction)

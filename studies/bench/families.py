"""The vocabulary of the benchmarks' per-engine settings families (:class:`Family`, :class:`Setting`). CGS units.

Each engine's entry gives its :class:`Family` (``Engine.bench_family()``, in ``studies/engines/``); it says
which settings trade its cost for accuracy (reference: integrator x dt
from t_c/100 up to the stability limit; pymunk: dt, solver iterations, wall segments, spatial index), how
its impact error is measured, which much finer config is its short-horizon reference and which longer
run its converged observable reference. The benchmark code reads these and never branches on a name.

A vocabulary only: the adapters build their families from it, so it imports nothing of the registry
(``studies.bench.workprecision.family`` looks an engine's family up).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from reference_dem import Scene

TC = Scene().contact_time("disk")  # stiffest contact of the paper's parameters [s]

#: Short horizon [s]: 1/20 of a drive period. Position differences between two runs grow ~e-fold every
#: ~8-12 ms in the dense packs (measured: 4e-5 r at 0.025 T to 6e-2 r at 0.25 T for N = 37), so after one
#: full period every setting is saturated at ~1 disk radius (chaos, not accuracy); both are recorded.
HORIZON = Scene().period / 20

#: Timing runs of an engine with ``short_runs`` are this many periods long (a pymunk period is ~30 ms of
#: CPU at N = 37, too short to time on a shared machine).
SHORT_RUN_TIMING_PERIODS = 4


def snap(dt: float, horizon: float = HORIZON) -> float:
    """dt rounded so that the horizon (and so the period) is a whole number of steps: the compared
    positions are then at exactly the same time in every run."""
    return horizon / round(horizon / dt)


@dataclass(frozen=True)
class Setting:
    engine: str  # a name in studies.engines.ENGINES
    family: str  # one line in the plots
    label: str  # unique within the engine
    config: Any
    default: bool = False

    def row(self, fam: Family) -> dict:
        """The setting's row of the benchmark tables; ``fam`` is its engine's family (its own columns)."""
        d = {"engine": self.engine, "family": self.family, "label": self.label, "is_default": self.default,
             "dt": self.config.dt}
        d.update(fam.columns(self.config))
        return d


@dataclass(frozen=True)
class Family:
    """One engine's benchmark settings (see the module docstring)."""

    settings: Callable[[bool], list[Setting]]
    #: engine-specific columns of a setting's row
    columns: Callable[[Any], dict]
    #: relative impact errors of a config (keys among bench IMPACT_KEYS)
    impact_errors: Callable[[Any], dict]
    #: the "much smaller dt" of the short-horizon reference
    reference_config: Callable[[], Any]
    #: converged observable reference (quick, full) and its description for the notes
    obs_reference: Callable[[bool], Any]
    describe_reference: Callable[[Any], str]
    #: short runs: time SHORT_RUN_TIMING_PERIODS periods, a warm-up, 2 r + 1 repeats
    short_runs: bool = False
    #: labels run at the observable level in the full benchmark (None: all)
    obs_subset: Callable[[list[Setting]], set[str] | None] = lambda settings: None
    #: extra seeds at the observable level for the default and the ``extra_seed_labels`` settings
    extra_seeds: int = 0
    extra_seed_labels: tuple[str, ...] = ()
    #: plots: one-knob families anchored at the default point
    anchor_at_default: bool = False
    #: the config the default's cost is compared with per simulated second (bench_accuracy_cost.csv)
    cost_baseline: Any = None
    #: how a cost-family label adds to a run's cost estimate (e.g. Gear-5's extra force evaluations)
    cost_factor: Callable[[str], float] = field(default=lambda label: 1.0)
    #: the engine whose converged f this engine's default must reproduce (the notes' cross-engine check)
    cross_check: str | None = None


def probe_errors(e: Any, c: Any) -> dict:
    """The generic family's impact errors of entry ``e`` at config ``c``: the relative restitution errors of its
    impact probe ``e.impacts(c)`` (``swirl bench accuracy`` averages the generic one-phase probe over the impact's
    phase instead: ``studies.bench.workprecision.impact_errors``)."""
    imp = e.impacts(c)
    return {"e_disk": imp["e_disk_err"], "e_wall": imp["e_wall_err"]}


def generic_family(e: Any) -> Family:
    """The family of an engine entry ``e`` (a ``studies.engines.base.Engine``) that gives none: its default
    config alone, errors from its impact probe (:func:`probe_errors`), references at dt / 8 (short horizon) and
    at the default (observables)."""
    name, d = e.name, e.default_config()
    return Family(settings=lambda quick: [Setting(name, "default", "default", d, True)], columns=lambda c: {},
                  impact_errors=functools.partial(probe_errors, e),
                  reference_config=lambda: d.replace(dt=snap(d.dt / 8)),
                  obs_reference=lambda quick: d, describe_reference=lambda c: f"dt = {c.dt:g} s")  # fmt: skip


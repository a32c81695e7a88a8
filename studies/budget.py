"""What a long command will cost, said before it starts: estimated time and memory, and a question above a
threshold.

Time comes from the engines' cost models (``Engine.cost``, ``Engine.batch_cost``: CPU seconds of one core,
from the measured table ``studies/results/bench/cost/engine_cost.csv``, ``studies.engines.cost``): an estimate, and
printed as one ("estimated ~0.69 s"); on the 2-core machines it was made on, study-like runs of every engine
took 0.78-1.23x it (``engine_cost_check.csv``). Memory is what the runs hold: the recorded frames of every
system in the tasks that run at once (a frame of N disks is ``frame_bytes(N)``), plus :data:`PROCESS_BYTES`
per worker process for Python and the libraries.

Above :data:`ASK_WALL_S` or :data:`ASK_MEMORY_BYTES` a command asks before it starts: ``--yes`` answers yes;
at a terminal it asks; without one (a script, CI) it refuses in one line naming ``--yes`` and the options
that make the work smaller. Above this machine's memory it refuses, ``--yes`` or not.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

#: Estimated wall time [s] above which a command asks before it starts.
ASK_WALL_S = 15 * 60.0
#: Estimated memory [bytes] above which a command asks before it starts.
ASK_MEMORY_BYTES = 4 * 2**30
#: Resident memory of one swirl process before its runs' frames [bytes]: Python, numpy, pandas, the engines'
#: libraries and the compiled kernels (measured: `swirl run --n 37` peaks at 220-230 MB with either engine).
PROCESS_BYTES = 250e6

__all__ = ["ASK_MEMORY_BYTES", "ASK_WALL_S", "PROCESS_BYTES", "check_budget", "describe", "frame_bytes",
           "busy_machine", "machine_bytes", "run_bytes"]


def machine_bytes() -> int | None:
    """This machine's physical memory [bytes] (None where unknown)."""
    import os

    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return None


def frame_bytes(n: int) -> int:
    """Bytes of one recorded frame of ``n`` disks: t, pos and vel (N, 2), angle and spin (N,), the dish's
    position and velocity (2,), all float64."""
    return 8 * (1 + 6 * n + 4)


def run_bytes(n: int, period: float, dt: float, periods: float, settle: float = 0.0,
              sample_every: int | None = None, kept_periods: float | None = None) -> int:
    """Bytes of the frames one run of ``n`` disks records (the default ~50 frames a period). With
    ``kept_periods`` (an engine that streams: the observables accumulate while it runs) only the frames of the
    last ``kept_periods`` periods and one chunk buffer are held, however long the run."""
    import math

    from reference_dem.accumulate import chunk_frames
    from reference_dem.schedule import make_schedule

    sched = make_schedule(period, dt, periods, settle, sample_every)
    frames = sched.n_frames
    if kept_periods is not None:
        kept = math.ceil(kept_periods * period / (sched.sample_every * dt)) + 2
        frames = min(frames, kept + chunk_frames(n, 3))
    return frames * frame_bytes(n)


def _time(s: float) -> str:
    if s < 10:
        return f"{s:.2g} s"
    if s < 90:
        return f"{s:.0f} s"
    if s < 5400:
        return f"{s / 60:.0f} min"
    return f"{s / 3600:.1f} h"


def _bytes(b: float) -> str:
    return f"{b / 2**20:.0f} MB" if b < 2**30 else f"{b / 2**30:.1f} GB"


def describe(cpu_s: float, wall_s: float, memory: float, jobs: int) -> str:
    """One line: the estimate as a user reads it ("~": every number in it is an estimate), and where the
    machine is busy a warning that its wall time will be longer (:func:`busy_machine`)."""
    if jobs <= 1:
        line = f"estimated ~{_time(wall_s)} (the engine's measured cost model), memory about {_bytes(memory)}"
    else:
        line = (f"estimated ~{_time(wall_s)} on {jobs} job(s) (~{_time(cpu_s)} of CPU, the engines' measured cost "
                f"models), memory about {_bytes(memory)}")
    busy = busy_machine()
    if busy is None:
        return line
    load, cores, nice = busy
    return (f"{line}; on free cores: this machine is busy (load average {load:.1f} on {cores} cores, this "
            f"process at nice {nice}), its wall time can be several times that ({BUSY_SLOWDOWN})")


#: What a busy machine did to the floor study's runs (issue 31; studies/results/bench/cost/floor_study_cost.csv,
#: one process at nice 10, load 8.9-10.9 on 2 cores: wall 6-8x CPU; ``swirl study floor --engines mujoco --only
#: mu0.2 --n 26 --jobs 2`` at load 10-14: 825 s of wall time for 35 s of CPU, estimated ~12 s on 2 jobs). The
#: share a job gets follows the scheduler's groups and the other sessions' priorities, which the load average
#: does not tell: measured, not predicted.
BUSY_SLOWDOWN = "6-25x measured at load 8-14 on 2 cores, nice 10"


def busy_machine() -> tuple[float, int, int] | None:
    """``(load, cores, nice)`` where the 1-minute load average is at least the number of cores (other work takes
    every core: the estimate, CPU seconds shared out over free cores, is then a lower bound of the wall time),
    else None (or where unknown)."""
    import os

    try:
        load, cores, nice = os.getloadavg()[0], os.cpu_count() or 1, os.nice(0)
    except (OSError, AttributeError):
        return None
    return (float(load), int(cores), int(nice)) if load >= cores else None


def wall_estimate(task_costs: Sequence[float], jobs: int) -> float:
    """Wall time [s] of tasks of these CPU costs on ``jobs`` workers: the total shared out, never less than the
    dearest task."""
    if not task_costs:
        return 0.0
    return max(sum(task_costs) / max(jobs, 1), max(task_costs))


def check_budget(what: str, cpu_s: float, wall_s: float, memory: float, jobs: int, yes: bool, lower: str,
                 estimate: bool = False) -> None:
    """Print the estimate of ``what`` on stderr; above the thresholds go on only with ``yes`` or a "y" at a
    terminal, else raise a one-line ValueError naming ``--yes`` and ``lower`` (the options that shrink it).
    ``estimate`` (``--estimate``): only print it, never ask or refuse (nothing is started)."""
    line = describe(cpu_s, wall_s, memory, jobs)
    print(f"{what}: {line}", file=sys.stderr, flush=True)
    ram = machine_bytes()
    if estimate:  # what a run of it would meet, said without asking
        if ram is not None and memory > ram:
            print(f"{what}: more memory than this machine has ({_bytes(ram)} of RAM): a run would be refused; "
                  f"make it smaller ({lower})", file=sys.stderr)
        elif wall_s > ASK_WALL_S or memory > ASK_MEMORY_BYTES:
            print(f"{what}: above {_time(ASK_WALL_S)} or {_bytes(ASK_MEMORY_BYTES)}: a run asks first (at a "
                  "terminal) or needs --yes", file=sys.stderr)
        return
    if ram is not None and memory > ram:  # would swap or be killed: no answer starts it
        raise ValueError(f"{what} needs more memory than this machine has ({line}; {_bytes(ram)} of RAM), even "
                         f"with --yes: make it smaller ({lower})")
    big = wall_s > ASK_WALL_S or memory > ASK_MEMORY_BYTES
    if not big or yes:
        return
    why = (f"more than {_time(ASK_WALL_S)}" if wall_s > ASK_WALL_S else "") + (
        " and " if wall_s > ASK_WALL_S and memory > ASK_MEMORY_BYTES else "") + (
        f"more than {_bytes(ASK_MEMORY_BYTES)}" if memory > ASK_MEMORY_BYTES else "")
    if sys.stdin is not None and sys.stdin.isatty() and sys.stderr.isatty():
        print(f"{what} is {why}. Start it? [y/N] ", end="", file=sys.stderr, flush=True)
        try:
            answer = input()
        except EOFError:
            answer = ""
        if answer.strip().lower() in ("y", "yes"):
            return
        raise ValueError(f"not started; to run it without this question pass --yes, or make it smaller ({lower})")
    raise ValueError(f"{what} is {why} ({line}): pass --yes to start it, or make it smaller ({lower})")

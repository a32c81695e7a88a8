"""``swirl bench bullet --only cost``: where the Bullet engine's time goes at N = 37 (issue 32 targets 4 and 7 for
the sixth engine: the engine near its bare library; which of Bullet's settings cost what). CGS units.

Start: the placement (seed 0) run :data:`SETTLE` drive periods by the engine at its default config (untimed);
every timed run starts from that lab-frame state at t = 0. Each round runs every variant once, in a rotating
order, a ``gc.collect()`` before each (``studies.bench.common.interleaved``); ``--repeats`` rounds. Timed: the
process (CPU) time of :data:`STEPS` steps, since the machine is shared.

Variants (``variant`` column):

* ``engine``: ``swirl_bullet.simulate`` at the default config and frames, every optional field recorded (what a
  study run does), its ``info["cpu_s"]``: the steps, the drive, the guard every ``check_every`` steps and at the
  frames, the joint-state reads at those stops, the recording;
* ``plain``: the same pybullet world (``BulletStepper.build``: the same bodies, materials, dt, iterations, ERP,
  contact threshold and start), the dish's fictitious gravity computed before, then per step one ``setGravity``
  and one ``stepSimulation`` in a plain Python loop; no checks, no reads. Its last state is the engine's, bit for
  bit (tests/bullet/test_bullet_cost.py);
* ``plain_reads_every_step``: ``plain`` with every disk's joints read (one ``getJointStates`` per disk) after
  every step: what per-body reads cost when made at each step instead of at the stops;
* ``iterations_<k>``: ``BulletConfig.iterations`` = k (``numSolverIterations``; default 50);
* ``dt_<dt>``: ``BulletConfig.dt`` (default 2e-4 s); ``cpu_s_per_sim_s`` prices a simulated second;
* ``no_wall_pairs``: the ring's boxes collide with nothing (collision mask 0: the disk-wall pairs leave the
  broad phase, the narrow phase and the solver); ``no_disk_pairs``: every disk-disk pair filtered
  (``setCollisionFilterPair``); ``no_pairs``: both, what is left being the multibodies' own cost (the
  articulated steps of 37 three-joint bodies, their zero-force joint motors, the AABB updates). The disks then
  move differently (not held by the wall or by each other): a cost of the work removed, not a run;
* ``cone_friction_0``: ``enableConeFriction`` = 0 (pybullet's default 1); ``unsorted_pairs``:
  ``deterministicOverlappingPairs`` = 0 (the engine sorts the pairs so that a run is reproducible).

Every variant but ``engine`` and ``plain`` changes the physics: they price a setting, not offer one (the accuracy
of ``dt`` and ``iterations`` is the ``dt`` and ``iterations`` sections' business). Columns: ``us_per_step`` the
median CPU us a step, ``vs_plain`` the median of the per-round ratios to ``plain`` (``vs_plain_min``/``_max`` their
range), ``cpu_s_per_sim_s``. The page's head adds, at the start state: one guard check and one read [us], the
engine's stops a step, the contacts Bullet holds (disk-disk, disk-wall; mean over :data:`CONTACT_STEPS` steps of
``plain``) and the solver's own account of one step (``reportSolverAnalytics``: iterations used, residual).
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pandas as pd

from reference_dem import Scene, initial_state
from reference_dem.starts import continue_state
from studies.bench.common import interleaved

N = 37
#: Untimed drive periods from the placement to the timed start; timed steps a run (0.2 s simulated at 2e-4 s).
SETTLE, STEPS = 4.0, 1000
#: Steps of the contact count.
CONTACT_STEPS = 100
ITERATIONS = (25, 10, 5)
DTS = (5e-4, 1e-3)
#: A full study run's recorded periods (its frames: the stops of the engine's loop).
STUDY_PERIODS = 50.0


def start(scene: Scene, config: Any) -> dict[str, np.ndarray]:
    """The timed runs' lab-frame start (module docstring): {"pos", "vel", "angle", "spin"} (N, 2) / (N,)."""
    from swirl_bullet import simulate

    pos, vel = initial_state(scene, 0)
    tr = simulate(scene, config, periods=SETTLE, initial={"pos": pos, "vel": vel}, keep_frames=1,
                  fields=("vel", "angle", "spin"))
    st = continue_state(tr)
    return {"pos": np.asarray(st.pos), "vel": np.asarray(st.vel), "angle": np.asarray(st.angle),
            "spin": np.asarray(st.spin)}


def built(scene: Scene, config: Any, st: dict[str, np.ndarray]) -> Any:
    """A ``BulletStepper`` whose world is built at ``st`` (t = 0), as the engine builds it."""
    from reference_dem.state import State
    from swirl_bullet.engine import BulletStepper

    stepper = BulletStepper()
    stepper.require()
    stepper.build([scene], config, [State(pos=st["pos"], vel=st["vel"], angle=st["angle"], spin=st["spin"])])
    return stepper


def filter_pairs(stepper: Any, walls: bool, disks: bool) -> None:
    """Drop the disk-wall pairs (``walls``) and/or the disk-disk pairs (``disks``) from the stepper's world."""
    pb, c = stepper.pb, stepper.client
    if walls:
        for body in set(range(pb.getNumBodies(physicsClientId=c))) - set(stepper.disks):
            pb.setCollisionFilterGroupMask(body, -1, 0, 0, physicsClientId=c)
    if disks:
        for i, a in enumerate(stepper.disks):
            for b in stepper.disks[i + 1:]:
                pb.setCollisionFilterPair(a, b, 2, 2, 0, physicsClientId=c)


def plain_loop(scene: Scene, config: Any, st: dict[str, np.ndarray], steps: int,
               tweak: Callable[[Any], None] | None = None, reads: bool = False,
               each: Callable[[Any], None] | None = None) -> tuple[float, Any]:
    """(CPU seconds, the stepper, not yet closed) of ``steps`` plain steps from ``st`` (module docstring):
    ``tweak(stepper)`` after the build (untimed), the joints of every disk read after each step if ``reads``,
    ``each(stepper)`` after each step (untimed only in the sense that it is the caller's: counts, analytics)."""
    _, cpu, stepper = plain_loop_times(scene, config, st, steps, tweak, reads, each)
    return cpu, stepper


def plain_loop_times(scene: Scene, config: Any, st: dict[str, np.ndarray], steps: int,
                     tweak: Callable[[Any], None] | None = None, reads: bool = False,
                     each: Callable[[Any], None] | None = None) -> tuple[float, float, Any]:
    """:func:`plain_loop`'s (wall seconds, CPU seconds, the stepper, not yet closed)."""
    from reference_dem.dish_frame import fictitious_gravity
    from swirl_bullet.engine import LAG

    stepper = built(scene, config, st)
    if tweak is not None:
        tweak(stepper)
    pb, c = stepper.pb, stepper.client
    g = fictitious_gravity(scene, config.dt, 0, steps, LAG).tolist()
    set_gravity, step, joints, disks = pb.setGravity, pb.stepSimulation, pb.getJointStates, stepper.disks
    t0, c0 = time.perf_counter(), time.process_time()
    if reads:
        for gx, gy in g:
            set_gravity(gx, gy, 0.0, physicsClientId=c)
            step(physicsClientId=c)
            for b in disks:
                joints(b, (0, 1, 2), physicsClientId=c)
    elif each is not None:
        for gx, gy in g:
            set_gravity(gx, gy, 0.0, physicsClientId=c)
            step(physicsClientId=c)
            each(stepper)
    else:
        for gx, gy in g:
            set_gravity(gx, gy, 0.0, physicsClientId=c)
            step(physicsClientId=c)
    return time.perf_counter() - t0, time.process_time() - c0, stepper


def _plain(scene, config, st, steps, tweak=None, reads=False) -> Callable[[], float]:  # noqa: ANN001
    def run() -> float:
        cpu, stepper = plain_loop(scene, config, st, steps, tweak, reads)
        stepper.close()
        return cpu
    return run


def _params(**kw: Any) -> Callable[[Any], None]:
    return lambda s: s.pb.setPhysicsEngineParameter(physicsClientId=s.client, **kw)


def variants(scene: Scene, config: Any, st: dict[str, np.ndarray], steps: int) -> dict[str, tuple[float, Callable]]:
    """name -> (dt [s], a timed run returning its CPU seconds)."""
    from swirl_bullet import simulate

    def engine() -> float:
        tr = simulate(scene, config, periods=steps * config.dt / scene.period, initial=st,
                      fields=("vel", "angle", "spin"))
        return float(tr.info["cpu_s"])

    d = config.dt
    out = {"engine": (d, engine), "plain": (d, _plain(scene, config, st, steps)),
           "plain_reads_every_step": (d, _plain(scene, config, st, steps, reads=True))}
    out |= {f"iterations_{k}": (d, _plain(scene, config.replace(iterations=k), st, steps)) for k in ITERATIONS}
    out |= {f"dt_{dt:g}": (dt, _plain(scene, config.replace(dt=dt), st, steps)) for dt in DTS}
    for name, walls, disks in (("no_wall_pairs", True, False), ("no_disk_pairs", False, True),
                               ("no_pairs", True, True)):
        out[name] = (d, _plain(scene, config, st, steps, lambda s, w=walls, k=disks: filter_pairs(s, w, k)))
    out["cone_friction_0"] = (d, _plain(scene, config, st, steps, _params(enableConeFriction=0)))
    out["unsorted_pairs"] = (d, _plain(scene, config, st, steps, _params(deterministicOverlappingPairs=0)))
    return out


def components(scene: Scene, config: Any, st: dict[str, np.ndarray]) -> dict[str, Any]:
    """At the start: one guard check and one read [us] (medians of 50), the engine's stops a step at the default
    frames, the contacts a step by kind over :data:`CONTACT_STEPS` plain steps, and one step's solver analytics."""
    from reference_dem.schedule import make_schedule

    counts: list[tuple[int, int]] = []

    def count(s: Any) -> None:
        disks = set(s.disks)
        pts = s.pb.getContactPoints(physicsClientId=s.client)
        dd = sum(1 for p in pts if p[1] in disks and p[2] in disks)
        counts.append((dd, len(pts) - dd))

    _, stepper = plain_loop(scene, config, st, CONTACT_STEPS, each=count)
    timed = {}
    for name, fn in (("check_us", lambda: stepper.check(CONTACT_STEPS)),
                     ("read_us", lambda: stepper.read(-1))):  # k = -1: no cached rows, a fresh read
        t = []
        for _ in range(50):
            c0 = time.process_time()
            fn()
            t.append(time.process_time() - c0)
        timed[name] = 1e6 * statistics.median(t)
    stepper.pb.setPhysicsEngineParameter(reportSolverAnalytics=1, physicsClientId=stepper.client)
    islands = stepper.pb.stepSimulation(physicsClientId=stepper.client)
    stepper.close()
    every = make_schedule(scene.period, config.dt, periods=STUDY_PERIODS).sample_every  # a study run's frames
    stops = 1.0 / every + 1.0 / config.check_every - 1.0 / math.lcm(every, config.check_every)
    dd = statistics.mean(c[0] for c in counts)
    dw = statistics.mean(c[1] for c in counts)
    return {**timed, "sample_every": every, "stops_per_step": stops, "contacts_disk_disk": dd, "contacts_disk_wall": dw,
            "solver_islands": [(i["numBodies"], i["numIterationsUsed"], i["remainingResidual"]) for i in islands]}


def measure(repeats: int, steps: int = STEPS) -> tuple[pd.DataFrame, dict[str, Any]]:
    """The cost table (one row a variant, module docstring) and the components at the start."""
    from swirl_bullet.config import BulletConfig

    scene, config = Scene(n=N), BulletConfig()
    st = start(scene, config)
    runs = variants(scene, config, st, steps)
    t = interleaved({k: fn for k, (_, fn) in runs.items()}, repeats)
    rows = []
    for name, (dt, _) in runs.items():
        q = [a / b for a, b in zip(t[name], t["plain"], strict=True)]
        us = 1e6 * statistics.median(t[name]) / steps
        rows.append({"variant": name, "n": N, "dt": dt, "steps": steps, "repeats": repeats, "us_per_step": us,
                     "vs_plain": statistics.median(q), "vs_plain_min": min(q), "vs_plain_max": max(q),
                     "cpu_s_per_sim_s": us * 1e-6 / dt})
    return pd.DataFrame(rows), components(scene, config, st)

"""Cost against size for every registered engine, N = 42 ... 10^4 (``swirl bench scaling --only engines``).

For each engine of the registry and N: the paper's dish at N = 42, larger dishes at the packing fraction of
N = 32 in the paper's dish (phi = 0.591) above. A swirled state is made first (``SETTLE_PERIODS`` of the
engine's own run from the placement, untimed), then ``repeats`` short runs from it are timed:

* ``cpu_ns_per_disk_step`` (``cpu_ns_min``, ``cpu_ns_max``: the repeats' range) and ``cpu_s_per_sim_s``: the
  engine's own ``info["cpu_s"]``, the process (CPU) time of its stepping loop with its checks, reads and
  recording (every engine reports it the same way), per disk and step and per simulated second: the
  measurement, since the machine is shared;
* ``ns_per_disk_step`` (``ns_min``, ``ns_max``) and ``s_per_sim_s``: the same from ``info["wall_s"]``, wall time
  (the columns the table had first; inflated by the machine's load, for a process at low priority by several
  times its CPU time);
* ``setup_s``: the placement (:func:`reference_dem.initial_state`, fresh cache) plus the engine's
  ``info["setup_s"]`` (building its state), wall; ``setup_share``: that over set-up plus a 65-period run (the
  paper's 15 settling + 50 measured periods) at the measured wall rate -- the target is <= 5 %;
  ``setup_cpu_s`` and ``setup_share_cpu``: the same in CPU time (the placement's, plus the ``simulate`` call's
  outside its stepping loop: the build and the teardown, which is milliseconds);
* ``teardown_s``: the rest of the ``simulate`` call (freeing the engine's state, building the Trajectory), wall;
* ``plain_cpu_ns_per_disk_step`` / ``vs_plain_cpu`` (CPU) and ``plain_ns_per_disk_step`` / ``vs_plain`` (wall):
  for an engine with a plain loop of its library (``studies.bench.plain_loops``: the same model, start and dt
  stepped by a bare loop; pymunk, Box2D, MuJoCo, Bullet), the same repeats interleaved with the engine's, so
  each ratio is the median of per-repeat ratios from one process on the same machine state;
* ``contact_model``: the contact law that ran, in the adapter's words (``Engine.describe_contact``);
* ``backend``: what computed the steps, as the run reports it: the soft disks' ``info["backend"]`` (``numba``,
  the compiled kernel, or ``numpy``: ``backend="auto"`` runs numpy past the compiled kernel's size limit),
  else the engine's library and version from its ``info`` (``pymunk 7.4.0``);
* ``frame``: the frame the engine integrates in, as the run reports it (``info["frame"]`` or the config's
  ``frame``: ``lab``, a moving wall, or ``dish``, a static wall under the fictitious gravity); an engine that
  reports none moves its wall in the lab (the soft disks' wall has the dish's velocity in the contact law,
  MuJoCo's dish is a body on slide joints), so ``lab``.

Medians of the repeats; the machine is shared (the load average is in the page's header). Runs are short on
purpose (a few hundred steps at most), so the numbers carry the noise of a busy machine.
"""

from __future__ import annotations

import math
import statistics
import time

import numpy as np
import pandas as pd

from reference_dem import Scene, placement
from reference_dem.atomic import save_csv, save_figure
from reference_dem.starts import continue_state
from studies import engines
from studies.bench import plain_loops

NS = (42, 100, 300, 1000, 3000, 10000)
QUICK_NS = (42, 300)
#: Packing fraction of the large dishes: N = 32 in the paper's dish.
PHI = 32 * (Scene().disk_radius / Scene().dish_radius) ** 2
#: Drive periods run (untimed) from the placement to a swirled state before timing.
SETTLE_PERIODS = 0.25
#: The run the set-up is compared with: the paper's 15 settling and 50 measured periods.
RUN_PERIODS = 65
#: Wall seconds aimed at per timed run (from the engine's cost estimate), and the step bounds.
RUN_BUDGET_S, MIN_STEPS, MAX_STEPS = 0.4, 10, 2000
#: A point whose untimed settling alone is estimated (``Engine.cost_per_disk_step``) above this [s] is skipped
#: and named in the notes (MuJoCo at N = 10^4).
SKIP_ABOVE_S = 30.0
#: (engine, N, estimated settling s) of the points the last :func:`run` skipped.
skipped: list[tuple[str, int, float]] = []


def scene_for(n: int) -> Scene:
    """The paper's dish at N <= 42, a dish at packing fraction PHI above."""
    if n <= 42:
        return Scene(n=n)
    return Scene(n=n, dish_radius=Scene().disk_radius * math.sqrt(n / PHI))


def _steps(engine: engines.Engine, cfg, n: int, budget: float) -> int:
    per_step = engine.disk_step_cost(cfg) * n if hasattr(engine, "disk_step_cost") else engine.cost_per_disk_step * n
    return int(min(MAX_STEPS, max(MIN_STEPS, budget / max(per_step, 1e-9))))


def _swirled(engine: engines.Engine, cfg, scene: Scene) -> tuple[dict, float, float]:
    """A swirled state (lab frame, at t = 0 of the drive phase) and the placement's wall and CPU seconds."""
    placement._placed_cached.cache_clear()
    t0, c0 = time.perf_counter(), time.process_time()
    pos, vel = placement.initial_state(scene, 0)
    place_s, place_cpu = time.perf_counter() - t0, time.process_time() - c0
    steps = int(round(SETTLE_PERIODS * scene.period / cfg.dt))
    kw = {"keep_frames": 1} if engine.streams else {}
    (tr,) = engine.simulate([scene], cfg, periods=steps * cfg.dt / scene.period, seeds=[0],
                            initial=[{"pos": pos, "vel": vel}], fields=("vel",), **kw)
    if isinstance(tr, Exception):
        raise tr
    st = continue_state(tr)  # the last frame, rotated back by its drive phase: a state at t = 0
    init = {"pos": np.asarray(st.pos), "vel": np.asarray(st.vel)}
    return init, place_s, place_cpu


def _backend(info: dict) -> str:
    """What computed a run's steps (see the module docstring): ``info["backend"]``, else ``<library> <version>``
    from the first ``<library>_version`` (or ``<library>_api``) entry, else ``"unreported"``."""
    if info.get("backend"):
        return str(info["backend"])
    for suffix in ("_version", "_api"):
        for key, value in info.items():
            if key.endswith(suffix):
                return f"{key[: -len(suffix)]} {value}"
    return "unreported"


def _frame(info: dict, cfg) -> str:  # noqa: ANN001
    """The frame a run integrated in (see the module docstring)."""
    return str(info.get("frame") or getattr(cfg, "frame", None) or "lab")


def _contact(engine: engines.Engine, cfg, scene: Scene) -> str:  # noqa: ANN001
    """The contact law that ran, in the adapter's words (for the Scene where they depend on it: MuJoCo's condim)."""
    words = getattr(engine, "describe_contact_in", None)
    return str(words(cfg, scene) if callable(words) else engine.describe_contact(cfg))


def measure(name: str, n: int, repeats: int, budget: float = RUN_BUDGET_S) -> dict:
    """One row: the engine's default config at N (see the module docstring)."""
    engine = engines.get(name)
    cfg = engine.default_config()
    scene = scene_for(n)
    init, place_s, place_cpu = _swirled(engine, cfg, scene)
    steps = _steps(engine, cfg, n, budget)
    periods = steps * cfg.dt / scene.period
    plain_loop = plain_loops.plain_loop_times(name)
    walls, cpus, setups, setup_cpus, downs, plains = [], [], [], [], [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        (tr,) = engine.simulate([scene], cfg, periods=periods, seeds=[0], initial=[init], fields=())
        if isinstance(tr, Exception):
            raise tr
        wall, cpu, setup = float(tr.info["wall_s"]), float(tr.info["cpu_s"]), float(tr.info.get("setup_s", math.nan))
        ran = {"backend": _backend(tr.info), "frame": _frame(tr.info, cfg), "contact_model": _contact(engine, cfg,
                                                                                                        scene)}
        steps_run = int(tr.info["steps"])
        del tr  # the engine's state is freed inside simulate; the Trajectory (positions only) here
        total, total_cpu = time.perf_counter() - t0, time.process_time() - c0
        walls.append(wall)
        cpus.append(cpu)
        setups.append(setup)
        setup_cpus.append(total_cpu - cpu)
        downs.append(total - wall - (setup if math.isfinite(setup) else 0.0))
        if plain_loop is not None:
            plains.append(plain_loop(scene, cfg, init, steps_run))
    disk_steps = steps_run * n
    wall, cpu = statistics.median(walls), statistics.median(cpus)
    per_sim_s, cpu_per_sim_s = wall / (steps_run * cfg.dt), cpu / (steps_run * cfg.dt)
    setup = place_s + (statistics.median(setups) if all(math.isfinite(x) for x in setups) else 0.0)
    setup_cpu = place_cpu + statistics.median(setup_cpus)
    run_s, run_cpu = RUN_PERIODS * scene.period * per_sim_s, RUN_PERIODS * scene.period * cpu_per_sim_s
    row = {"engine": name, "n": n, "dish_radius": scene.dish_radius, "dt": cfg.dt, "steps": steps_run,
           "repeats": repeats, "ns_per_disk_step": wall / disk_steps * 1e9,
           "ns_min": min(walls) / disk_steps * 1e9, "ns_max": max(walls) / disk_steps * 1e9,
           "s_per_sim_s": per_sim_s, "place_s": place_s, "setup_s": setup, "setup_share": setup / (setup + run_s),
           "teardown_s": statistics.median(downs), **ran,
           "cpu_ns_per_disk_step": cpu / disk_steps * 1e9, "cpu_ns_min": min(cpus) / disk_steps * 1e9,
           "cpu_ns_max": max(cpus) / disk_steps * 1e9, "cpu_s_per_sim_s": cpu_per_sim_s, "setup_cpu_s": setup_cpu,
           "setup_share_cpu": setup_cpu / (setup_cpu + run_cpu)}
    if plains:
        pw, pc = zip(*plains, strict=True)
        row.update(plain_ns_per_disk_step=statistics.median(pw) / disk_steps * 1e9,
                   vs_plain=statistics.median(w / p for w, p in zip(walls, pw, strict=True)),
                   plain_cpu_ns_per_disk_step=statistics.median(pc) / disk_steps * 1e9,
                   vs_plain_cpu=statistics.median(c / p for c, p in zip(cpus, pc, strict=True)))
    return row


def engine_names() -> list[str]:
    """Every registered engine whose library is importable here (the others are named in the notes)."""
    out = []
    for name in engines.names():
        try:
            engines.get(name).simulate([Scene(n=2)], engines.get(name).default_config(), periods=0.01, seeds=[0])
        except ImportError:
            continue
        out.append(name)
    return out


def run(ns=NS, repeats: int = 3, names: list[str] | None = None, progress=print,  # noqa: ANN001
        partial=None) -> pd.DataFrame:  # noqa: ANN001
    """The rows for every engine and N; each finished row is also written to ``partial`` (a CSV path), if
    given, so an interrupted benchmark keeps what it measured."""
    rows = []
    for name in names or engine_names():
        engine = engines.get(name)
        cfg = engine.default_config()
        for n in ns:
            settle_s = SETTLE_PERIODS * scene_for(n).period / cfg.dt * n * engine.cost_per_disk_step
            if settle_s > SKIP_ABOVE_S:  # the registry's own cost estimate: too long for a short benchmark
                progress(f"  {name} N = {n}: skipped (settling alone estimated at {settle_s:.0f} s)")
                skipped.append((name, n, settle_s))
                continue
            t0 = time.perf_counter()
            rows.append(measure(name, n, repeats))
            if partial is not None:
                save_csv(pd.DataFrame(rows), partial, index=False)
            progress(f"  {name} N = {n}: {rows[-1]['ns_per_disk_step']:.0f} ns/disk-step, "
                     f"set-up {rows[-1]['setup_s']:.3g} s ({time.perf_counter() - t0:.0f} s)")
    return pd.DataFrame(rows)


def exponent(df: pd.DataFrame, engine: str, n_min: int = 1000, column: str = "ns_per_disk_step") -> float:
    """b in cost per disk-step ~ N^b for N >= n_min (least squares on log-log); NaN with fewer than 2 points."""
    g = df[(df.engine == engine) & (df.n >= n_min)]
    if len(g) < 2:
        return math.nan
    return float(np.polyfit(np.log(g.n), np.log(g[column]), 1)[0])


def label(g: pd.DataFrame, name: str) -> str:
    """A legend's words for engine ``name``'s rows ``g``: what ran (backend, frame, dt)."""
    backends = "/".join(dict.fromkeys(str(b) for b in g.get("backend", pd.Series(["?"]))))
    frames = "/".join(dict.fromkeys(str(f) for f in g.get("frame", pd.Series(["?"]))))
    return f"{name} ({backends}, {frames} frame, dt {g.dt.iloc[0]:g} s)"


def plot(df: pd.DataFrame, path) -> None:  # noqa: ANN001
    """Three log-log panels against N: CPU ns per disk-step (median, bars min-max; the plain loop dotted), CPU
    (and, faint, wall) s per simulated s, set-up CPU (and, faint, wall) s."""
    from studies.figures import use_agg

    plt = use_agg()
    fig, axes = plt.subplots(1, 3, figsize=(16, 6.8))
    a, b, c = axes
    added: list[str] = []  # panel a's labels in the order drawn (matplotlib lists error bars after lines)
    for k, (name, g) in enumerate(df.groupby("engine", sort=False)):
        g = g.sort_values("n")
        style = engines.get(name).style or {}
        color, marker = style.get("color", f"C{k}"), style.get("marker", "o")
        a.errorbar(g.n, g.cpu_ns_per_disk_step, yerr=[g.cpu_ns_per_disk_step - g.cpu_ns_min,
                                                      g.cpu_ns_max - g.cpu_ns_per_disk_step],
                   fmt=marker + "-", color=color, capsize=2, label=label(g, name))
        added.append(label(g, name))
        if "plain_cpu_ns_per_disk_step" in g and g.plain_cpu_ns_per_disk_step.notna().any():
            a.plot(g.n, g.plain_cpu_ns_per_disk_step, marker + ":", color=color, mfc="none",
                   label=f"{name}: bare library loop, same model and start")
            added.append(f"{name}: bare library loop, same model and start")
        b.plot(g.n, g.cpu_s_per_sim_s, marker + "-", color=color, label=f"{name}: CPU")
        b.plot(g.n, g.s_per_sim_s, marker + ":", color=color, mfc="none", alpha=0.5, label=f"{name}: wall")
        c.plot(g.n, g.setup_cpu_s, marker + "-", color=color, label=f"{name}: CPU")
        c.plot(g.n, g.setup_s, marker + ":", color=color, mfc="none", alpha=0.5, label=f"{name}: wall")
    a.set_ylabel("CPU ns per disk-step (process time; median of repeats, bars: min-max)")
    a.set_title("stepping loop (checks, reads, recording)", fontsize=9)
    b.set_ylabel("s per simulated s, one system (solid: CPU; dotted: wall)")
    b.set_title("a simulated second", fontsize=9)
    c.set_ylabel("set-up s: placement + build (solid: CPU; dotted: wall)")
    c.set_title("set-up", fontsize=9)
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    for ax in axes:
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xticks(sorted(int(n) for n in df.n.unique()))
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("N disks (paper dish at 42, packing fraction 0.591 above)")
        ax.grid(True, which="both", alpha=0.3)
        handles = dict(zip(*reversed(ax.get_legend_handles_labels()), strict=True))
        keys = added if ax is a else list(handles)
        # below the panel: inside, it hid points (Bullet at N = 1000 went up behind the left panel's key)
        ax.legend([handles[x] for x in keys], keys, fontsize=6.5, loc="upper center", bbox_to_anchor=(0.5, -0.14),
                  ncol=2)
    runs = df["git_rev"].fillna("unrecorded").nunique() if "git_rev" in df else 1
    fig.suptitle("swirl bench scaling --only engines: cost against N, every registered engine (process CPU time; "
                 "shared 2-core machine, run at nice 10, short runs" + (";\nrows from more than one run at different "
                                                                      "loads: see the table's git_rev"
                                                                      if runs > 1 else "") + ")")
    fig.tight_layout()
    save_figure(fig, path, dpi=90)
    plt.close(fig)

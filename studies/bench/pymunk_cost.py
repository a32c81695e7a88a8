"""``swirl bench pymunk-cost``: what the pymunk engine costs beyond Chipmunk, the dish frame's speed, and what
moves Chipmunk's own cost in large dishes. CGS units.

Sections (all by default; ``--only plain,frame,knobs`` to pick):

* plain: the engine (``swirl_pymunk.simulate``, default config and frames, positions recorded) against a
  plain pymunk loop on the same space (``swirl_pymunk.engine.plain_loop_times``: the dish's position and velocity
  set, then one ``space.step``, each step: the engine's trajectory bit for bit) at N = 42, 300, 10^3, 10^4;
  ``vs_plain`` is the median of the per-pair ratios (target <= 1.15); ``check_us`` and ``read_us`` time one
  safety check and one state read at that state;
* frame: the engine in the lab and in the dish frame (``PymunkConfig.frame``) at N = 37 in the paper's dish
  and in larger dishes, and the plain loop both ways (``dish_vs_lab`` < 1: the dish frame is cheaper);
* knobs: the plain loop's cost per disk-step at N = 10^3 ... 10^4 under the settings pymunk exposes that move
  Chipmunk's own cost: collision persistence, collision slop, solver iterations, the broad phase (the default
  bounding-box tree, the spatial hash, a threaded space) and the frame (the tree fattens each box by 0.1 s of
  the shape's velocity, so the frame changes the boxes); ``vs_default`` against the default, interleaved.

The paper's dish at N <= 42, dishes at the packing fraction 0.591 of N = 32 in the paper's dish above
(``studies.bench.scaling_engines.scene_for``). States: the placement (seed 0) run ``SETTLE`` drive periods in
the lab frame (untimed), then every timed run starts from that state. Timing: process (CPU) time of the
stepping loop (the engine's ``info["cpu_s"]``; the plain loop's own), since the machine is shared; the
variants of one N are run in a rotating order within each repeat, with a ``gc.collect()`` before each run,
and ratios are the medians of the per-repeat ratios. Each finished row is written to its CSV at once and a
rerun skips the rows there (``--fresh`` starts over). Runs at N = 10^4 are 32 steps (0.02 s simulated) from
a state 0.25 periods after the placement: few, on purpose (about 0.6 s of CPU each).
"""

from __future__ import annotations

import argparse
import contextlib
import math
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

from reference_dem import initial_state
from reference_dem.atomic import save_csv
from reference_dem.starts import continue_state
from studies.bench.common import bench_folder, command, interleaved, machine_note, out_help, table, write_keeping_notes
from studies.options import REPEATS, out_folder_path

#: ``swirl bench pymunk-cost``
COMMAND = "pymunk-cost"
HELP = "pymunk: the engine against a plain loop, the dish frame's speed, Chipmunk's settings in large dishes"
SECTIONS = ("plain", "frame", "knobs")
PLAIN_NS, FRAME_NS, KNOB_NS = (42, 300, 1000, 10000), (37, 300, 1000, 3000), (1000, 3000, 10000)
#: Timed steps per run at N (about 0.3-0.6 s of CPU each on a busy core).
STEPS = {37: 1600, 42: 1600, 300: 400, 1000: 160, 3000: 64, 10000: 32}
#: Untimed lab periods from the placement to the timed state: a swirled paper dish, a short start elsewhere.
SETTLE = {37: 4.0, 42: 4.0}
SETTLE_BIG = 0.25


def _config(**changes):  # noqa: ANN202
    from swirl_pymunk import PymunkConfig

    return PymunkConfig(**changes)


def _scene(n: int):  # noqa: ANN202
    from studies.bench.scaling_engines import scene_for

    return scene_for(n)


_states: dict[int, dict] = {}


def state(n: int) -> dict:
    """The timed runs' lab-frame start at N (cached per process)."""
    if n not in _states:
        from swirl_pymunk import simulate

        scene = _scene(n)
        pos, vel = initial_state(scene, 0)
        tr = simulate(scene, _config(), periods=SETTLE.get(n, SETTLE_BIG), initial={"pos": pos, "vel": vel},
                      fields=("vel",), keep_frames=1)
        st = continue_state(tr)
        _states[n] = {"pos": np.asarray(st.pos), "vel": np.asarray(st.vel)}
    return _states[n]


def engine_cpu(n: int, cfg, steps: int) -> float:  # noqa: ANN001
    """CPU seconds of the engine's stepping loop (checks, frames and recording included)."""
    from swirl_pymunk import simulate

    scene = _scene(n)
    tr = simulate(scene, cfg, periods=steps * cfg.dt / scene.period, initial=state(n), fields=())
    return float(tr.info["cpu_s"])


def plain_cpu(n: int, cfg, steps: int, tweak: Callable | None = None) -> float:  # noqa: ANN001
    from swirl_pymunk.engine import plain_loop_times

    st = state(n)
    return plain_loop_times(_scene(n), cfg, st["pos"], st["vel"], steps, tweak)[1]


@contextlib.contextmanager
def threaded_spaces(threads: int = 2):  # noqa: ANN201
    """Spaces built meanwhile are Chipmunk's threaded ("hasty") space with ``threads`` solver threads."""
    import pymunk

    from swirl_pymunk import space as sp

    real = sp.new_space

    def new_space(scene, config):  # noqa: ANN001, ANN202
        space = pymunk.Space(threaded=True)
        space.threads = threads
        plain = real(scene, config)  # the same settings, copied onto the threaded space
        for name in ("gravity", "damping", "sleep_time_threshold", "idle_speed_threshold", "iterations",
                     "collision_slop", "collision_bias"):
            setattr(space, name, getattr(plain, name))
        return space

    sp.new_space = new_space
    try:
        yield
    finally:
        sp.new_space = real


def _ratio(a: list[float], b: list[float]) -> tuple[float, float, float]:
    q = [x / y for x, y in zip(a, b, strict=True)]
    return statistics.median(q), min(q), max(q)


def plain_row(n: int, repeats: int) -> dict:
    from swirl_pymunk import build_space
    from swirl_pymunk.engine import Drive, check_state

    cfg, steps = _config(), STEPS[n]
    t = interleaved({"engine": lambda: engine_cpu(n, cfg, steps), "plain": lambda: plain_cpu(n, cfg, steps)},
                    repeats)
    med, lo, hi = _ratio(t["engine"], t["plain"])
    system = build_space(_scene(n), cfg, state(n)["pos"], state(n)["vel"])
    Drive(system).run(0, 2)
    rows = system.read()
    k = max(3, 3000 // n)
    c0 = time.process_time()
    for _ in range(k):
        check_state(system, rows, 0.001, contacts=True)
    check_us = (time.process_time() - c0) / k * 1e6
    c0 = time.process_time()
    for _ in range(k):
        system.read()
    read_us = (time.process_time() - c0) / k * 1e6
    system.close()
    return {"n": n, "steps": steps, "repeats": repeats,
            "engine_us_per_step": statistics.median(t["engine"]) / steps * 1e6,
            "plain_us_per_step": statistics.median(t["plain"]) / steps * 1e6,
            "vs_plain": med, "vs_plain_min": lo, "vs_plain_max": hi, "check_us": check_us, "read_us": read_us}


def frame_row(n: int, repeats: int) -> dict:
    lab, dish, steps = _config(), _config(frame="dish"), STEPS[n]
    t = interleaved({"lab": lambda: engine_cpu(n, lab, steps), "dish": lambda: engine_cpu(n, dish, steps),
                     "plain_lab": lambda: plain_cpu(n, lab, steps), "plain_dish": lambda: plain_cpu(n, dish, steps)},
                    repeats)
    med, lo, hi = _ratio(t["dish"], t["lab"])
    pmed, _, _ = _ratio(t["plain_dish"], t["plain_lab"])
    per = {k: statistics.median(v) / steps * 1e6 for k, v in t.items()}
    return {"n": n, "dish_radius": _scene(n).dish_radius, "steps": steps, "repeats": repeats,
            "lab_us_per_step": per["lab"], "dish_us_per_step": per["dish"], "dish_vs_lab": med,
            "dish_vs_lab_min": lo, "dish_vs_lab_max": hi, "plain_lab_us_per_step": per["plain_lab"],
            "plain_dish_us_per_step": per["plain_dish"], "plain_dish_vs_lab": pmed}


def _set(**attrs) -> Callable:  # noqa: ANN003
    def tweak(space) -> None:  # noqa: ANN001
        for k, v in attrs.items():
            setattr(space, k, v)

    return tweak


#: name -> (config changes, space tweak, threaded): the plain loop's variants (Chipmunk's default first).
KNOBS: dict[str, tuple[dict, Callable | None, bool]] = {
    "default": ({}, None, False),
    "collision_persistence=1": ({}, _set(collision_persistence=1), False),
    "collision_persistence=10": ({}, _set(collision_persistence=10), False),
    "collision_slop=0.01": ({"collision_slop": 0.01}, None, False),
    "iterations=5": ({"iterations": 5}, None, False),
    "iterations=20": ({"iterations": 20}, None, False),
    "spatial_index=hash": ({"spatial_index": "hash"}, None, False),
    "frame=dish": ({"frame": "dish"}, None, False),
    "threaded (2 threads)": ({}, None, True),
}


def knob_rows(n: int, repeats: int) -> list[dict]:
    steps = STEPS[n]

    def run(name: str) -> Callable[[], float]:
        changes, tweak, threaded = KNOBS[name]

        def go() -> float:
            with threaded_spaces() if threaded else contextlib.nullcontext():
                return plain_cpu(n, _config(**changes), steps, tweak)

        return go

    t = interleaved({name: run(name) for name in KNOBS}, repeats)
    rows = []
    for name, v in t.items():
        med, lo, hi = _ratio(v, t["default"])
        rows.append({"n": n, "variant": name, "steps": steps, "repeats": repeats,
                     "ns_per_disk_step": statistics.median(v) / (steps * n) * 1e9, "vs_default": med,
                     "vs_default_min": lo, "vs_default_max": hi})
    return rows


def _resume(path: Path, fresh: bool) -> pd.DataFrame:
    return pd.read_csv(path) if path.exists() and not fresh else pd.DataFrame()


def _append(path: Path, df: pd.DataFrame, rows: list[dict]) -> pd.DataFrame:
    df = pd.concat([df, pd.DataFrame(rows)], ignore_index=True)
    save_csv(df, path, index=False)
    return df


def exponent(df: pd.DataFrame, variant: str) -> float:
    g = df[df.variant == variant]
    return float(np.polyfit(np.log(g.n), np.log(g.ns_per_disk_step), 1)[0]) if g.n.nunique() >= 2 else math.nan


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--only", default=",".join(SECTIONS), help=f"comma list of {', '.join(SECTIONS)} (default all)")
    ap.add_argument("--repeats", type=REPEATS, default=5, help="timing repeats, medians quoted (default 5)")
    ap.add_argument("--fresh", action="store_true", help="start over instead of skipping the rows already written")
    ap.add_argument("--out", type=out_folder_path, default=bench_folder("pymunk"), help=out_help("pymunk"))


def run(args: argparse.Namespace) -> int:
    only = [s.strip() for s in args.only.split(",") if s.strip()]
    if not only or set(only) - set(SECTIONS):
        raise ValueError(f"--only: choose from {','.join(SECTIONS)}, got {args.only!r}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0, load0 = time.perf_counter(), machine_note()
    paths = {s: out / f"bench_pymunk_cost_{s}.csv" for s in SECTIONS}
    dfs = {s: _resume(p, args.fresh) for s, p in paths.items()}
    makers = {"plain": (PLAIN_NS, lambda n: [plain_row(n, args.repeats)]),
              "frame": (FRAME_NS, lambda n: [frame_row(n, args.repeats)]),
              "knobs": (KNOB_NS, lambda n: knob_rows(n, args.repeats))}
    for section in only:
        ns, make = makers[section]
        for n in ns:
            if not dfs[section].empty and (dfs[section].n == n).any():
                continue
            t1 = time.perf_counter()
            dfs[section] = _append(paths[section], dfs[section], make(n))
            print(f"  {section} N = {n}: {time.perf_counter() - t1:.0f} s", file=sys.stderr, flush=True)
    write_md(out / "bench_pymunk_cost.md", dfs, args, time.perf_counter() - t0, load0)
    return 0


def write_md(path: Path, dfs: dict[str, pd.DataFrame], args: argparse.Namespace, elapsed: float, load0: str) -> None:
    cmd = command(f"{COMMAND} --repeats {args.repeats}")
    lines = [f"# The pymunk engine's cost: against a plain loop, the dish frame, Chipmunk's settings (`{cmd}`)\n",
             f"Produced by `{cmd}` (bench_pymunk_cost_{{plain,frame,knobs}}.csv; the module docstring of "
             f"studies/bench/pymunk_cost.py describes every column), {elapsed:.0f} s wall for the rows made in "
             f"this call. Machine: {load0} at start, {machine_note()} at the end: shared, so CPU time, rotating "
             "order and medians of per-repeat ratios.\n"]
    plain, frame, knobs = dfs["plain"], dfs["frame"], dfs["knobs"]
    if not plain.empty:
        lines += ["## The engine against a plain pymunk loop (CPU us per step)\n", table(plain), "",
                  f"- engine / plain loop: {plain.vs_plain.min():.3f} ... {plain.vs_plain.max():.3f} "
                  f"(N = {', '.join(str(int(n)) for n in plain.n)}); target <= 1.15: "
                  f"{'met' if plain.vs_plain.max() <= 1.15 else 'NOT met'} at every N.\n"]
    if not frame.empty:
        lines += ["## Lab frame against dish frame (CPU us per step)\n", table(frame), "",
                  "- dish / lab, engine: " + ", ".join(f"{r.dish_vs_lab:.2f} (N = {int(r.n)})"
                                                       for r in frame.itertuples()) + ".\n"]
    if not knobs.empty:
        wide = knobs.pivot(index="variant", columns="n", values="vs_default").reindex(list(KNOBS))
        wide.columns = [f"N = {int(c)}" for c in wide.columns]
        per = knobs.pivot(index="variant", columns="n", values="ns_per_disk_step").reindex(list(KNOBS))
        per.columns = [f"ns/disk-step N = {int(c)}" for c in per.columns]
        both = pd.concat([per, wide.add_prefix("vs default, ")], axis=1)
        both["exponent"] = [exponent(knobs, v) for v in both.index]
        lines += ["## Chipmunk's own cost per disk-step against its settings (plain loop)\n",
                  table(both.reset_index()), "",
                  "(exponent: b in ns per disk-step ~ N^b over the N measured, least squares on log-log.)\n"]
    write_keeping_notes(path, "\n".join(lines) + "\n")

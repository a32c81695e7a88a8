"""``swirl bench impulse-plain``: every engine with a plain loop (pymunk, Box2D, MuJoCo, Bullet) against a plain
stepping loop of its library (issue 32 target 4: pymunk <= 1.15x, Box2D <= 1.2x at N = 37, 300 and 1000;
MuJoCo and Bullet have no target: measured, not judged). CGS units.

For each engine and N a swirled start (the placement, seed 0, run ``SETTLE`` drive periods by the engine in
the lab frame, untimed); then, in a rotating order within each of ``--repeats`` rounds, a ``gc.collect()``
before each, from that same start:

* ``engine``: the engine's ``simulate`` (default config, the study's default frames, every optional field
  recorded: what a study run does), its ``info["cpu_s"]`` (the stepping loop: steps, the drive, the safety
  checks, the state reads at the record stops and the recording);
* ``plain``: the engine's plain loop on the same model and start (``studies.bench.plain_loops``):
  pymunk and Box2D (``swirl_pymunk.engine.plain_loop_times``, ``swirl_box2d.engine.plain_loop_times``): the
  drive's chord velocities computed before, then per step the dish's velocity set and one library step;
  MuJoCo (``studies.bench.mujoco_bench.plain_run``): the engine's compiled model, one ``mj_step(model, data,
  steps)`` call, the dish on its own slide-joint orbit (never re-pinned); Bullet
  (``studies.bench.bullet_bench.plain_loop_times``): the engine's world, per step one ``setGravity`` (the dish
  frame's fictitious gravity, computed before) and one ``stepSimulation``; no checks, no reads;
* ``engine_mu0`` / ``plain_mu0``: both again with mu_disk = mu_wall = 0 (pymunk, Box2D and Bullet have no
  switch that drops the friction rows of their solver: at mu = 0 they solve friction with a zero bound,
  docs/engines.md; MuJoCo's contacts are then condim 1, the normal row alone).

Steps a run: ``STEPS[n]``, fewer for a dearer engine (about ``RUN_BUDGET_S`` of CPU a run by the registry's
``cost_per_disk_step``, at least ``MIN_STEPS``). ``--ns`` picks the sizes (a size whose untimed settling alone
is estimated above ``SKIP_ABOVE_S`` is skipped and named in the table's page).

Columns: ``*_us_per_step`` the median CPU us per step; ``vs_plain`` the median of the per-round ratios engine
/ plain (``vs_plain_min``/``_max`` their range), ``target`` the issue's bound and ``met`` (both empty for an
engine without a target); ``mu0_vs_default`` the plain loop at mu = 0 over the default; ``dt``, ``frame``
(lab: a moving wall; dish: a static wall under the fictitious gravity) and ``library`` (its version) say what
ran. Process (CPU) time, since the machine is shared (its load is in
the table's header); all variants of one N in one process.
"""

from __future__ import annotations

import argparse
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
from studies.bench.common import BENCH, command, interleaved, machine_note, size_list, table, write_keeping_notes
from studies.options import REPEATS, out_folder_path

#: ``swirl bench impulse-plain``
COMMAND = "impulse-plain"
HELP = ("every engine with a plain loop (pymunk, Box2D, MuJoCo, Bullet): the engine (checks, reads, recording) "
        "against a plain stepping loop of its library, N = 37, 300, 1000")
NS = (37, 300, 1000)
#: Timed steps per run at N at most (0.1-0.5 s of CPU each for pymunk and Box2D).
STEPS = {37: 3200, 300: 800, 1000: 320}
#: CPU seconds aimed at per timed run of a dearer engine (``cost_per_disk_step``), and the fewest steps.
RUN_BUDGET_S, MIN_STEPS = 1.0, 20
#: Untimed lab periods from the placement to the timed start.
SETTLE = {37: 4.0, 300: 0.5, 1000: 0.25}
#: A size whose untimed settling alone is estimated (``cost_per_disk_step``) above this [s] is skipped.
SKIP_ABOVE_S = 120.0


def engine_names() -> tuple[str, ...]:
    """The engines with a plain loop (``studies.bench.plain_loops``)."""
    from studies.bench import plain_loops

    return plain_loops.names()


def steps_for(engine: str, n: int) -> int:
    """Timed steps a run of ``engine`` at N (module docstring)."""
    per_step = _engine(engine).cost_per_disk_step * n
    return int(min(STEPS[n], max(MIN_STEPS, RUN_BUDGET_S / per_step)))


def settle_estimate(engine: str, n: int) -> float:
    """Estimated CPU seconds of the untimed settling at N [s] (the registry's cost per disk-step)."""
    cfg = _config(engine)
    return SETTLE[n] * _scene(n).period / cfg.dt * n * _engine(engine).cost_per_disk_step


def _engine(name: str):  # noqa: ANN202
    from studies import engines

    return engines.get(name)


def _config(engine: str):  # noqa: ANN202
    return _engine(engine).config_class()


def _scene(n: int, mu0: bool = False):  # noqa: ANN202
    from studies.bench.scaling_engines import scene_for

    sc = scene_for(n)
    return sc.replace(mu_disk=0.0, mu_wall=0.0) if mu0 else sc


def start(engine: str, n: int) -> dict:
    """The timed runs' lab-frame start at N: {"pos", "vel", "angle", "spin"} (module docstring)."""
    scene, cfg = _scene(n), _config(engine)
    pos, vel = initial_state(scene, 0)
    tr = _engine(engine).simulate_one(scene, cfg, periods=SETTLE[n], initial={"pos": pos, "vel": vel}, keep_frames=1)
    st = continue_state(tr)
    return {"pos": np.asarray(st.pos), "vel": np.asarray(st.vel)}


def timers(engine: str, n: int, st: dict) -> dict[str, Callable[[], float]]:
    """name -> a callable running one timed run and returning its CPU seconds."""
    from studies.bench.plain_loops import plain_loop_times

    eng, cfg, steps, plain = _engine(engine), _config(engine), steps_for(engine, n), plain_loop_times(engine)

    def run_engine(mu0: bool) -> Callable[[], float]:
        scene = _scene(n, mu0)
        return lambda: float(eng.simulate_one(scene, cfg, periods=steps * cfg.dt / scene.period,
                                              initial=st).info["cpu_s"])

    def run_plain(mu0: bool) -> Callable[[], float]:
        scene = _scene(n, mu0)
        return lambda: plain(scene, cfg, st, steps)[1]

    return {"engine": run_engine(False), "plain": run_plain(False), "engine_mu0": run_engine(True),
            "plain_mu0": run_plain(True)}


def ran(engine: str, n: int) -> dict:
    """What ran (module docstring): the engine's dt, frame and library as a short run of it reports them."""
    from studies.bench.scaling_engines import _backend, _frame

    cfg = _config(engine)
    info = _engine(engine).simulate_one(_scene(n).replace(n=2), cfg, periods=0.001).info
    return {"dt": cfg.dt, "frame": _frame(info, cfg), "library": _backend(info)}


def row(engine: str, n: int, repeats: int) -> dict:
    t = interleaved(timers(engine, n, start(engine, n)), repeats)
    q = [a / b for a, b in zip(t["engine"], t["plain"], strict=True)]
    q0 = [a / b for a, b in zip(t["engine_mu0"], t["plain_mu0"], strict=True)]
    m0 = [a / b for a, b in zip(t["plain_mu0"], t["plain"], strict=True)]
    steps = steps_for(engine, n)
    per = {k: statistics.median(v) / steps * 1e6 for k, v in t.items()}
    ratio, target = statistics.median(q), getattr(_engine(engine), "plain_target", None)
    return {"engine": engine, "n": n, "steps": steps, "repeats": repeats,
            "engine_us_per_step": per["engine"], "plain_us_per_step": per["plain"], "vs_plain": ratio,
            "vs_plain_min": min(q), "vs_plain_max": max(q), "target": target,
            "met": None if target is None else bool(ratio <= target), "vs_plain_mu0": statistics.median(q0),
            "mu0_vs_default": statistics.median(m0), **ran(engine, n)}


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--engines", default=None,
                    help="comma list of the engines with a plain loop (pymunk, box2d, mujoco, bullet; default all)")
    ap.add_argument("--ns", type=size_list(NS), default=NS,
                    help=f"comma list of sizes, each one of {', '.join(map(str, NS))} (default all)")
    ap.add_argument("--repeats", type=REPEATS, default=11, help="paired rounds, medians quoted (default 11)")
    ap.add_argument("--out", type=out_folder_path, default=None,
                    help="output folder (default studies/results/bench/<engine>, one table per engine)")


def mu0_words(engine: str) -> str:
    """The contact model that ran at mu_disk = mu_wall = 0, in the adapter's words (MuJoCo's condim 1 there;
    the others keep their friction rows with a zero bound)."""
    eng, cfg = _engine(engine), _config(engine)
    words = getattr(eng, "describe_contact_in", None)
    return words(cfg, _scene(37, mu0=True)) if callable(words) else eng.describe_contact(cfg)


def run(args: argparse.Namespace) -> int:
    from studies.table import git_revision

    known = engine_names()
    names = list(known) if args.engines is None else [e.strip() for e in args.engines.split(",") if e.strip()]
    if not names or set(names) - set(known):
        raise ValueError(f"--engines: choose from {','.join(known)}, got {args.engines!r}")
    rev = git_revision()
    for engine in names:
        out = Path(args.out) if args.out is not None else BENCH / engine
        out.mkdir(parents=True, exist_ok=True)
        t0, load0 = time.perf_counter(), machine_note()
        rows, skipped = [], []
        for n in args.ns:
            if settle_estimate(engine, n) > SKIP_ABOVE_S:
                skipped.append((n, settle_estimate(engine, n)))
                print(f"  {engine} N = {n}: skipped (settling estimated at {skipped[-1][1]:.0f} s)", file=sys.stderr)
                continue
            t1 = time.perf_counter()
            rows.append({**row(engine, n, args.repeats), "git_rev": rev})
            print(f"  {engine} N = {n}: vs_plain {rows[-1]['vs_plain']:.3f} ({time.perf_counter() - t1:.0f} s)",
                  file=sys.stderr, flush=True)
        if not rows:
            continue
        df = pd.DataFrame(rows)
        save_csv(df, out / f"bench_{engine}_plain.csv", index=False)
        write_md(out / f"bench_{engine}_plain.md", engine, df, args, time.perf_counter() - t0, load0, rev, skipped)
    return 0


def write_md(path: Path, engine: str, df: pd.DataFrame, args: argparse.Namespace, elapsed: float, load0: str,
             rev: str, skipped: list[tuple[int, float]] = ()) -> None:  # type: ignore[assignment]
    ns = "" if tuple(args.ns) == NS else f" --ns {','.join(map(str, args.ns))}"
    cmd = command(f"{COMMAND}{f' --engines {args.engines}' if args.engines else ''}{ns} --repeats {args.repeats}")
    target = getattr(_engine(engine), "plain_target", None)
    shown = df.drop(columns=["git_rev"]).astype(object)
    shown[["target", "met"]] = shown[["target", "met"]].where(shown[["target", "met"]].notna(), "none")
    if target is None:
        verdict = "no target (issue 32 names none for this engine): measured, not judged"
    elif df.met.all():
        verdict = f"target <= {target}: met at every N"
    else:
        verdict = f"target <= {target}: NOT met at N = " + ", ".join(str(int(n)) for n in df.n[~df.met.astype(bool)])
    lines = [f"# {engine}: the engine against a plain stepping loop (`{cmd}`)\n",
             f"Produced by `{cmd}` at git revision {rev} (bench_{engine}_plain.csv; the module docstring of "
             f"studies/bench/impulse_plain.py describes every column), {elapsed:.0f} s wall. Machine: {load0} at "
             f"start, {machine_note()} at the end: shared, so CPU time, rotating order and medians of the "
             "per-round ratios.\n", table(shown), "",
             f"- engine / plain loop: {df.vs_plain.min():.3f} ... {df.vs_plain.max():.3f} (N = "
             f"{', '.join(str(int(n)) for n in df.n)}); {verdict}.",
             f"- mu = 0 against the default friction, plain loop: {df.mu0_vs_default.min():.2f} ... "
             f"{df.mu0_vs_default.max():.2f}; the contacts at mu = 0: {mu0_words(engine)} (docs/engines.md).",
             *(f"- N = {n} not run: its untimed settling alone is estimated at {est:.0f} s CPU (more than "
               f"{SKIP_ABOVE_S:.0f} s, from the registry's cost per disk-step)." for n, est in skipped), ""]
    write_keeping_notes(path, "\n".join(lines) + "\n")

"""Benchmark and default-choosing study of the Box2D engine, beside its adapter (listed by the entry's
``benches``). CGS units.

``swirl bench box2d [--only f,cost,wall,unit,stress,frame] [--jobs 2] [--quick] [--out studies/results/bench/box2d]``

* f: work-precision of the paper's f at N = 26 and 37 against dt x velocity iterations (and position
  iterations at one dt), 4 seeds, 10 + 40 periods, each setting's CPU cost from the same runs, pymunk's
  default beside it, the Pareto default (studies/bench/box2d_bench_f.py). Each finished run is written at once to
  bench_box2d_f_runs.csv and skipped when the benchmark is run again (it resumes); bench_box2d_f.csv,
  bench_box2d_f_pareto.csv, bench_box2d_f.png and bench_box2d_f.md are rewritten from the rows.
* cost: CPU microseconds per step, Box2D's default beside pymunk's at N = 10, 37 (paper dish) and 300 (a
  big dish at the paper's area fraction), interleaved repeats in one process, medians; and Box2D variants
  (continuous collision, separate edges, mm unit, one circle a disk). bench_box2d_cost.csv.
* wall: the ring as a chain (ghost vertices) against separate edges: the sideways kick of a radial strike
  at 9 places from a vertex to a facet middle, and the trailing angle of a disk rolling locked to the drive.
  bench_box2d_wall.csv.
* unit: restitution against approach speed in cm and mm (Box2D's velocity threshold is 1 unit/s).
  bench_box2d_unit.csv.
* stress: failures (SimulationError) of forced runs past the guard's dt, N = 10, 37, 42, 4 seeds x 20
  periods. bench_box2d_stress.csv.
* frame: the engine's CPU time per step in the lab and in the dish frame (``Box2DConfig.frame``) at N = 37
  in the paper's dish and at N = 300, 1000 and 3000 in dishes at the paper's N = 32 area fraction; each N's start
  is the placement (seed 0) run 4 periods (N = 37) or 0.25 periods in the lab frame (untimed); then the two
  frames alternate, the first one rotating, a gc.collect() before each, 7 repeats; ``dish_vs_lab`` is the
  median of the per-repeat ratios (< 1: the dish frame is cheaper). Each finished N is written to
  bench_box2d_frame.csv at once and skipped when the benchmark is run again (delete the file to start over).

Every .md names the command and the git revision. Timings are process CPU time (a shared machine).
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from reference_dem import Scene, SimulationError, initial_state
from reference_dem import observables as obs
from reference_dem.atomic import save_csv
from reference_dem.starts import continue_state
from studies.bench.common import bench_folder, interleaved, machine_note, out_help, table, write_keeping_notes
from studies.engines.box2d import BOX2D
from studies.executor import run_tasks
from studies.options import JOBS, out_folder_path
from studies.table import git_revision


def _box2d():
    from swirl_box2d import Box2DConfig, build_world, simulate

    return Box2DConfig, build_world, simulate


def run_f(out: Path, jobs: int, quick: bool) -> str:
    from . import box2d_bench_f

    return box2d_bench_f.run(out, jobs, quick)


def _time_steps(build, run, repeats: int, steps: int) -> float:
    """Median CPU microseconds per step of ``run(system, k0, k1)`` over ``repeats`` (a warm-up first)."""
    system = build()
    run(system, 0, 50)
    k, ts = 50, []
    for _ in range(repeats):
        c0 = time.process_time()
        run(system, k, k + steps)
        ts.append((time.process_time() - c0) / steps * 1e6)
        k += steps
    return statistics.median(ts)


def big_scene(n: int) -> Scene:
    """A dish of N disks at the paper's N = 32 area fraction (as studies/bench/scaling.py)."""
    r = Scene().disk_radius
    return Scene(n=n, dish_radius=r * math.sqrt(n / (32 * (r / 4.5) ** 2)))


def _single_circle(system) -> None:
    """Variant: one circle a disk meeting disks and wall (Box2D's max(e) then gives e_disk at the wall)."""
    import Box2D

    for body in system.disks:
        body.DestroyFixture(body.fixtures[1])
        body.fixtures[0].filterData = Box2D.b2Filter(categoryBits=0x1, maskBits=0x5)
    for fx in system.dish.fixtures:
        fx.filterData = Box2D.b2Filter(categoryBits=0x4, maskBits=0x1)


def _cost_at(n: int, repeats: int, steps: int) -> list[dict]:
    """Rows of bench_box2d_cost.csv at N = ``n``."""
    from swirl_pymunk import PymunkConfig, build_space
    from swirl_pymunk.engine import run_steps

    box_cfg, build_world, _ = _box2d()
    scene = Scene(n=n) if n <= 42 else big_scene(n)
    pos, vel = initial_state(scene, 0)

    def box(changes: dict, single: bool = False):
        system = build_world(scene, box_cfg(**changes), pos, vel)
        if single:
            _single_circle(system)
        return system

    def box_run(system, k0, k1):
        system.run(k0, k1)

    b_us, p_us = [], []
    for _ in range(3):  # interleave the engines: both see the same machine load
        b_us.append(_time_steps(lambda: box({}), box_run, repeats, steps))
        p_us.append(_time_steps(lambda: build_space(scene, PymunkConfig(), pos, vel), run_steps, repeats, steps))
    b, p = statistics.median(b_us), statistics.median(p_us)
    base = {"n": n, "dish_radius": scene.dish_radius}
    rows = [{**base, "engine": "pymunk", "config": "default", "us_per_step": p, "ratio_to_pymunk": 1.0},
            {**base, "engine": "box2d", "config": "default", "us_per_step": b, "ratio_to_pymunk": b / p,
             "ratio_to_default": 1.0}]
    for label, changes, single in (("continuous=True", {"continuous": True}, False),
                                   ("wall=edges", {"wall": "edges"}, False),
                                   ("length_unit=0.1 (mm)", {"length_unit": 0.1}, False),
                                   ("one circle a disk", {}, True)):
        us = _time_steps(lambda changes=changes, single=single: box(changes, single), box_run, repeats, steps)
        rows.append({**base, "engine": "box2d", "config": label, "us_per_step": us, "ratio_to_pymunk": us / p,
                     "ratio_to_default": us / b})
    return rows


def run_cost(out: Path, quick: bool) -> str:
    repeats, steps = (2, 100) if quick else (5, 500)
    df = pd.DataFrame([row for n in (10, 37, 300) for row in _cost_at(n, repeats, steps)])
    save_csv(df, out / "bench_box2d_cost.csv", index=False)
    return "\n".join([f"## Cost per step (CPU us, medians of 3 x {repeats} repeats of {steps} steps, dt = 5e-4 s)\n",
                      table(df), ""])


def _strike_kick(cfg, frac: float, v0: float = 15.0) -> tuple[float, float]:
    """(restitution, sideways speed / v0) of a radial wall strike at ``frac`` of the way from a vertex
    (0) to a facet middle (1)."""
    _, _, simulate = _box2d()
    scene = Scene(n=1, amplitude=0.0, mu_disk=0.0, mu_wall=0.0)
    phi = frac * math.pi / cfg.wall_segments
    u = np.array([math.cos(phi), math.sin(phi)])
    init = {"pos": ((scene.dish_radius - scene.disk_radius - 0.01) * u)[None], "vel": (v0 * u)[None]}
    v = simulate(scene, cfg, periods=0.02 / scene.period, initial=init, sample_every=1).vel[-1, 0]
    return float(-(v @ u) / v0), float((v[1] * u[0] - v[0] * u[1]) / v0)


def _locked_lag(cfg, periods: float = 10) -> tuple[float, float, float]:
    _, _, simulate = _box2d()
    scene = Scene(n=1)
    rho = scene.dish_radius - scene.disk_radius - 1e-4
    init = {"pos": (scene.dish_position(0.0) + [rho, 0.0])[None],
            "vel": (scene.dish_velocity(0.0) + [0.0, scene.omega * rho])[None],
            "spin": np.array([-scene.omega * rho / scene.disk_radius])}
    tr = simulate(scene, cfg, periods=periods, settle=2, initial=init)
    lag = obs.phase_lag(tr)
    rel, _ = tr.dish_frame()
    return lag.value, lag.err, float(np.hypot(rel[:, 0, 0], rel[:, 0, 1]).std())


def run_wall(out: Path, quick: bool) -> str:
    box_cfg, _, _ = _box2d()
    rows = []
    for wall in ("chain", "edges"):
        for m in (48, 96) if quick else (48, 96, 192, 384):
            cfg = box_cfg(wall=wall, wall_segments=m)
            kicks = [_strike_kick(cfg, fr) for fr in np.linspace(0, 1, 9)]
            lag, lag_err, rad_sd = _locked_lag(cfg, 4 if quick else 10)
            rows.append({"wall": wall, "wall_segments": m, "max_abs_kick": max(abs(k) for _, k in kicks),
                         "kick_bound_sin_pi_M_1_e": math.sin(math.pi / m) * (1 + Scene().restitution_wall),
                         "max_e_err": max(abs(e - Scene().restitution_wall) for e, _ in kicks),
                         "kicks": " ".join(f"{k:+.4f}" for _, k in kicks), "rolling_lag": lag,
                         "rolling_lag_err": lag_err, "rolling_radius_sd": rad_sd})
    df = pd.DataFrame(rows)
    save_csv(df, out / "bench_box2d_wall.csv", index=False)
    return "\n".join(["## Wall: chain (ghost vertices) against separate edges\n",
                      "kicks: sideways speed / impact speed of radial strikes (15 cm/s) at 0, 1/8, ..., 1 of the "
                      "way from a vertex to a facet middle; rolling_lag: trailing angle [rad] of a disk rolling "
                      "locked to the drive (10 periods).\n", table(df), ""])


def run_unit(out: Path) -> str:
    box_cfg, _, simulate = _box2d()
    rows = []
    for unit in (1.0, 0.1):
        cfg = box_cfg(length_unit=unit)
        for v0 in (0.05, 0.09, 0.11, 0.5, 0.9, 1.1, 2.0, 20.0):
            for kind in ("disk", "wall"):
                scene = Scene(n=2 if kind == "disk" else 1, amplitude=0.0, mu_disk=0.0, mu_wall=0.0)
                r, gap = scene.disk_radius, 0.01
                if kind == "disk":
                    init = {"pos": np.array([[-r - gap / 2, 0.0], [r + gap / 2, 0.0]]),
                            "vel": np.array([[v0 / 2, 0.0], [-v0 / 2, 0.0]])}
                else:
                    u = np.array([math.cos(math.pi / 96), math.sin(math.pi / 96)])
                    init = {"pos": ((scene.dish_radius - r - gap) * u)[None], "vel": (v0 * u)[None]}
                dur = 2 * gap / v0 + 0.01
                v = simulate(scene, cfg, periods=dur / scene.period, initial=init, sample_every=1).vel[-1]
                e = (v[1, 0] - v[0, 0]) / v0 if kind == "disk" else -(v[0] @ u) / v0
                rows.append({"length_unit_cm": unit, "velocity_threshold_cm_s": cfg.velocity_threshold,
                             "kind": kind, "v_approach": v0, "e_measured": float(e),
                             "e_scene": scene.restitution(kind)})
    df = pd.DataFrame(rows)
    save_csv(df, out / "bench_box2d_unit.csv", index=False)
    return "\n".join(["## Length unit: restitution against approach speed (head-on, frictionless)\n", table(df), ""])


def _stress_worker(task: dict, progress) -> list[dict]:
    box_cfg, _, simulate = _box2d()
    cfg = box_cfg(dt=task["dt"], force=True)
    row = dict(task)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            tr = simulate(Scene(n=task["n"]), cfg, periods=task["periods"], seed=task["seed"], fields=(),
                          progress=progress)
            row.update(status="ok", f=obs.f(tr).value if tr.vel is not None else math.nan)
        except SimulationError as exc:
            row.update(status="failed", error=str(exc).split(":")[0][:60], time=exc.time)
    return [row]


def run_stress(out: Path, jobs: int, quick: bool) -> str:
    box_cfg, _, _ = _box2d()
    dts = (1e-3, 2e-3, 4e-3) if quick else (1e-3, 1.5e-3, 2e-3, 3e-3, 4e-3, 6e-3, 8e-3)
    tasks = [{"n": n, "dt": dt, "seed": s, "periods": 20} for n in (10, 37, 42) for dt in dts
             for s in range(2 if quick else 4)]
    rows: list[dict] = []
    run_tasks(tasks, _stress_worker, lambda t, r: rows.extend(r), jobs=jobs,
              weights=[t["n"] / t["dt"] for t in tasks], label="box2d stress")
    df = pd.DataFrame(rows).sort_values(["n", "dt", "seed"])
    save_csv(df, out / "bench_box2d_stress.csv", index=False)
    summ = df.groupby(["n", "dt"]).agg(runs=("seed", "size"), failed=("status", lambda s: (s != "ok").sum()))
    guard = BOX2D.guard_limit(Scene(n=37), box_cfg())
    return "\n".join([f"## Stress: forced runs past the guard (20 periods; guard refuses dt > {guard:.4g} s)\n",
                      table(summ.reset_index()), ""])


#: The frame section's N, timed steps a run (about 0.1-0.5 s of CPU) and untimed lab periods before.
FRAME_STEPS = {37: 1600, 300: 400, 1000: 160, 3000: 64}
FRAME_SETTLE = {37: 4.0}
FRAME_SETTLE_BIG = 0.25


def _frame_row(n: int, repeats: int, steps: int) -> dict:
    """One row of bench_box2d_frame.csv: lab against dish frame at N = ``n`` (module docstring, "frame")."""
    box_cfg, _, simulate = _box2d()
    scene = Scene(n=n) if n <= 42 else big_scene(n)
    pos, vel = initial_state(scene, 0)
    lab, dish = box_cfg(), box_cfg(frame="dish")
    start = continue_state(simulate(scene, lab, periods=FRAME_SETTLE.get(n, FRAME_SETTLE_BIG), fields=("vel",),
                                    initial={"pos": pos, "vel": vel}, keep_frames=1))
    initial = {"pos": np.asarray(start.pos), "vel": np.asarray(start.vel)}

    def cpu(cfg) -> float:
        tr = simulate(scene, cfg, periods=steps * cfg.dt / scene.period, initial=initial, fields=())
        return float(tr.info["cpu_s"])

    t = interleaved({"lab": lambda: cpu(lab), "dish": lambda: cpu(dish)}, repeats)  # lab first in even repeats
    q = [d / a for a, d in zip(t["lab"], t["dish"], strict=True)]
    return {"n": n, "dish_radius": scene.dish_radius, "steps": steps, "repeats": repeats,
            "lab_us_per_step": statistics.median(t["lab"]) / steps * 1e6,
            "dish_us_per_step": statistics.median(t["dish"]) / steps * 1e6,
            "dish_vs_lab": statistics.median(q), "dish_vs_lab_min": min(q), "dish_vs_lab_max": max(q)}


def run_frame(out: Path, quick: bool) -> str:
    path = out / ("bench_box2d_frame_quick.csv" if quick else "bench_box2d_frame.csv")
    done = pd.read_csv(path) if path.exists() else pd.DataFrame()
    for n, steps in FRAME_STEPS.items():
        if quick and n > 42:
            continue
        if not done.empty and n in set(done.n):
            continue
        row = _frame_row(n, 2 if quick else 7, 100 if quick else steps)
        done = pd.concat([done, pd.DataFrame([row])], ignore_index=True)
        save_csv(done, path, index=False)  # each finished N at once: a rerun resumes
    return "\n".join(["## Lab against dish frame (CPU us per step of the engine's loop; dish_vs_lab < 1: the dish "
                      "frame is cheaper)\n", table(done), ""])


#: ``swirl bench box2d``
COMMAND = "box2d"
HELP = ("Box2D: work-precision of f, cost beside pymunk, chain against edges, length unit, dt past the guard, "
        "lab against dish frame")
SECTIONS = ("f", "cost", "wall", "unit", "stress", "frame")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--only", default=",".join(SECTIONS), help=f"comma list of {', '.join(SECTIONS)} (default all)")
    p.add_argument("--jobs", type=JOBS, default=2, help=f"processes for the f and stress runs, {JOBS.describe()} "
                   "(default 2)")
    p.add_argument("--quick", action="store_true", help="tiny smoke run, writes bench_box2d_quick.md only")
    p.add_argument("--out", type=out_folder_path, default=bench_folder("box2d"), help=out_help("box2d"))


def run(args: argparse.Namespace) -> int:
    only = set(args.only.split(","))
    unknown = only - set(SECTIONS)
    if unknown:
        raise ValueError(f"--only: unknown section(s) {sorted(unknown)}; choose from {', '.join(SECTIONS)}")
    from swirl_box2d.world import box2d

    box2d()  # one line saying how to install it, before any work
    args.out = Path(args.out)
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    parts = []
    sections = {"f": lambda: run_f(args.out, args.jobs, args.quick), "cost": lambda: run_cost(args.out, args.quick),
                "wall": lambda: run_wall(args.out, args.quick), "unit": lambda: run_unit(args.out),
                "stress": lambda: run_stress(args.out, args.jobs, args.quick),
                "frame": lambda: run_frame(args.out, args.quick)}
    for name, fn in sections.items():
        if name in only:
            parts.append(fn())
            print(parts[-1])
    head = [f"# Box2D engine benchmark ({', '.join(sorted(only))})\n",
            f"Command: `swirl bench box2d --only {args.only} --jobs {args.jobs}"
            f"{' --quick' if args.quick else ''}`; git revision {git_revision()}; {machine_note()}; "
            f"{time.perf_counter() - t0:.0f} s.\n"]
    stem = "bench_box2d_quick" if args.quick else "bench_box2d_" + "_".join(sorted(only))
    write_keeping_notes(args.out / f"{stem}.md", "\n".join(head + parts) + "\n")
    print(f"wrote {args.out / (stem + '.md')}", file=sys.stderr)
    return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(p)
    return run(p.parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())

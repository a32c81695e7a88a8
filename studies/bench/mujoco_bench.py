"""``swirl bench mujoco``: the MuJoCo engine's contact mapping and work-precision. CGS units.

Sections (``--only impacts,friction,dt,condim,compile``; all by default):

* impacts: head-on restitution against dt for both contact kinds (phase average and spread over 16 impact
  phases, at b = gamma_N and at the fitted damping), the fitted damping, and omega_c dt (stability: the
  explicit contact spring is unstable past omega_c dt = 2, the fit fails past ~1.2);
* friction: a sliding (v_t = 4 v_n) and a stuck (v_t = 0.1 v_n) oblique wall impact for the cones, impratio and
  friction_damping: normal rebound, friction over normal impulse, slip left;
* dt: f at N = 26 and 37 (4 seeds, 10 + 20 periods) against dt, with the seed-to-seed error, against the
  finest dt as the reference, and the CPU cost per step (process time) of MuJoCo and pymunk at the same N;
* condim, compile: the cost of condim 1 against 3 at mu = 0, and of the model's set-up by route (XML, MjSpec,
  <replicate>) up to N = 10^4 (``studies.bench.mujoco_setup``).

Writes studies/results/bench/mujoco/bench_mujoco_{impacts,friction,dt,condim,compile}.csv and bench_mujoco.md
(command, git revision; bench_mujoco_<sections>.md for a part).
"""

from __future__ import annotations

import argparse
import math
import subprocess
import time
from pathlib import Path

import pandas as pd

from reference_dem import Scene
from reference_dem import observables as obs
from reference_dem.atomic import save_csv
from studies import engines
from studies.bench.common import bench_folder, machine_note, out_help, table, write_keeping_notes
from studies.engines.mujoco import MUJOCO
from studies.engines.pymunk import PYMUNK
from studies.executor import run_tasks
from studies.options import JOBS, out_folder

COMMAND = "mujoco"
HELP = "MuJoCo engine: contact mapping against dt, friction settings, work-precision against dt"

DTS = (5e-5, 1e-4, 1.5e-4, 2e-4, 2.5e-4, 3e-4)
WP_N = (26, 37)
WP_SEEDS = (0, 1, 2, 3)
WP_SETTLE, WP_PERIODS = 10.0, 20.0
#: friction_damping values [1/s] of the friction table (5000, 7000, 9000 past the guard at the default dt).
FRICTION_DAMPINGS = (300.0, 1000.0, 1500.0, 2000.0, 3000.0, 5000.0, 7000.0, 9000.0)


def plain_run(scene: Scene, config, initial: dict, steps: int):  # noqa: ANN001, ANN201
    """(wall s, CPU s, the system) of MuJoCo's bare loop (``studies.bench.plain_loops``): the engine's model
    (``swirl_mujoco.engine.MujocoSystem``: the same MJCF, contact parameters, condims and arena) set to
    ``initial`` at t = 0 as the engine sets it, then one ``mujoco.mj_step(model, data, steps)`` call. The dish
    moves on its own slide-joint dynamics (the engine re-pins it at every stop, this loop never); no checks,
    no reads. The build is outside the timing."""
    import mujoco

    from swirl_mujoco.engine import MujocoSystem

    system = MujocoSystem(scene, config)
    system.set(initial["pos"], initial["vel"], initial.get("angle"), initial.get("spin"), 0.0)
    t0, c0 = time.perf_counter(), time.process_time()
    mujoco.mj_step(system.model, system.data, steps)
    return time.perf_counter() - t0, time.process_time() - c0, system


def plain_loop_times(scene: Scene, config, initial: dict, steps: int) -> tuple[float, float]:  # noqa: ANN001
    """(wall, CPU) seconds of :func:`plain_run`: MuJoCo's plain loop for ``swirl bench impulse-plain`` and
    ``swirl bench scaling --only engines``."""
    wall, cpu, _ = plain_run(scene, config, initial, steps)
    return wall, cpu


def impacts_table() -> pd.DataFrame:
    from swirl_mujoco.config import MujocoConfig
    from swirl_mujoco.contact import fitted_damping, head_on, stiffness

    sc = Scene()
    imp = MujocoConfig().impedance
    rows = []
    for kind in ("disk", "wall"):
        k = stiffness(sc, kind)
        for dt in DTS + (4e-4,):
            e0 = head_on(k, sc.gamma_n, dt, imp)
            try:
                b = fitted_damping(k, sc.restitution(kind), dt, imp)
                e1 = head_on(k, b, dt, imp)
                fit_mean, fit_std = float(e1.mean()), float(e1.std())
            except ValueError:
                b = fit_mean = fit_std = math.nan
            rows.append({"kind": kind, "dt": dt, "omega_c_dt": math.sqrt(k) * dt, "e_scene": sc.restitution(kind),
                         "e_gamma_n_mean": float(e0.mean()), "e_gamma_n_std": float(e0.std()),
                         "damping_fitted": b, "e_fitted_mean": fit_mean, "e_fitted_std": fit_std,
                         "e_fitted_min": float(e1.min()) if b == b else math.nan,
                         "e_fitted_max": float(e1.max()) if b == b else math.nan})
    return pd.DataFrame(rows)


def friction_table() -> pd.DataFrame:
    import warnings

    from swirl_mujoco.config import FRICTION_DAMPING_DT_MAX, MujocoConfig
    from swirl_mujoco.impacts import head_on_phases, oblique_wall

    warnings.simplefilter("ignore", RuntimeWarning)  # the past-guard rows warn by design

    settings = [("elliptic", 1.0, None), ("pyramidal", 1.0, None), ("elliptic", 10.0, None),
                ("pyramidal", 10.0, None)] + [("elliptic", 1.0, fd) for fd in FRICTION_DAMPINGS]
    rows = []
    for cone, impratio, fd in settings:
        cfg = MujocoConfig(cone=cone, impratio=impratio, friction_damping=fd)
        past = fd is not None and fd * cfg.dt > FRICTION_DAMPING_DT_MAX
        if past:  # measured on purpose past the guard: why the guard is where it is
            cfg = cfg.replace(force=True)
        head = float(head_on_phases(cfg, "wall").mean())
        slide = oblique_wall(cfg, 10.0, 40.0)
        stick = oblique_wall(cfg, 10.0, 1.0)
        rows.append({"cone": cone, "impratio": impratio, "friction_damping": "normal (b)" if fd is None else fd,
                     "past_guard": past,
                     "e_head_on": head, "slide_e_n": slide["e_n"], "slide_ratio": slide["ratio"],
                     "slide_slip_out": slide["slip_out"], "stick_e_n": stick["e_n"],
                     "stick_slip_left": stick["slip_out"] / stick["slip_in"]})
    return pd.DataFrame(rows)


def _wp_worker(task, progress):
    engine, n, dt, seed = task
    e = engines.get(engine)
    cfg = e.make_config(dt=dt) if dt is not None else e.default_config()
    c0 = time.process_time()
    tr = e.simulate_one(Scene(n=n), cfg, periods=WP_PERIODS, settle=WP_SETTLE, seed=seed, fields=("vel",))
    cpu = time.process_time() - c0
    progress(1.0)
    return [{"engine": engine, "n": n, "dt": cfg.dt, "seed": seed, "f": obs.f(tr).value,
             "omega_l": obs.omega_l(tr).value, "cpu_s": cpu, "steps": tr.info["steps"],
             "cpu_us_per_step": 1e6 * cpu / tr.info["steps"]}]


def dt_table(jobs: int) -> tuple[pd.DataFrame, pd.DataFrame]:
    tasks = [(MUJOCO.name, n, dt, s) for n in WP_N for dt in DTS for s in WP_SEEDS]
    tasks += [(PYMUNK.name, n, None, s) for n in WP_N for s in WP_SEEDS]
    rows: list[dict] = []
    weights = [(1.0 / (t[2] or 5e-4)) * t[1] for t in tasks]
    run_tasks(tasks, _wp_worker, lambda _t, r: rows.extend(r), jobs=jobs, weights=weights, label="bench mujoco")
    runs = pd.DataFrame(rows).sort_values(["engine", "n", "dt", "seed"])
    out = []
    for (engine, n, dt), g in runs.groupby(["engine", "n", "dt"]):
        ref = runs[(runs.engine == MUJOCO.name) & (runs.n == n) & (runs.dt == min(DTS))]
        sig = math.hypot(g.f.std(ddof=1) / math.sqrt(len(g)), ref.f.std(ddof=1) / math.sqrt(len(ref)))
        out.append({"engine": engine, "n": n, "dt": dt, "seeds": len(g), "f": g.f.mean(),
                    "f_err": g.f.std(ddof=1) / math.sqrt(len(g)), "f_minus_ref": g.f.mean() - ref.f.mean(),
                    "z": (g.f.mean() - ref.f.mean()) / sig if sig > 0 else math.nan,
                    "cpu_us_per_step": g.cpu_us_per_step.median(),
                    "cpu_s_per_sim_s": g.cpu_s.median() / ((WP_SETTLE + WP_PERIODS) * Scene().period)})
    return pd.DataFrame(out), runs


def _revision() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              cwd=Path(__file__).parent, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):  # pragma: no cover
        return "unknown"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--only", default=None, help="comma list of impacts, friction, dt, condim, compile (default all)")
    p.add_argument("--jobs", type=JOBS, default=1, help=f"processes for the dt runs, {JOBS.describe()} (default 1)")
    p.add_argument("--out", type=out_folder, default=str(bench_folder("mujoco")), help=out_help("mujoco"))


def run(args: argparse.Namespace) -> int:
    from swirl_mujoco import require

    out = Path(args.out)
    sections = ("impacts", "friction", "dt", "condim", "compile")
    only = {x.strip() for x in args.only.split(",") if x.strip()} if args.only is not None else set(sections)
    if not only:
        raise ValueError(f"--only: no section names in {args.only!r}; choose from {','.join(sections)}")
    if only - set(sections):
        raise ValueError(f"--only: unknown section(s) {sorted(only - set(sections))}; choose from {','.join(sections)}")
    require()
    out.mkdir(parents=True, exist_ok=True)
    cmd = f"swirl bench mujoco --only {','.join(sorted(only))} --jobs {args.jobs}"
    parts = [f"# swirl bench mujoco\n\nCommand: `{cmd}`; git revision {_revision()}; {machine_note()}.\n"]

    def section(name: str, heading: str, df: pd.DataFrame) -> None:
        """bench_mujoco_<name>.csv, and ``df`` under ``heading`` in the .md and on the terminal."""
        save_csv(df, out / f"bench_mujoco_{name}.csv", index=False)
        parts.append(f"## {heading}\n\n" + table(df, 4))
        print(table(df, 4))

    if "impacts" in only:
        section("impacts", "Head-on restitution against dt (16 impact phases)", impacts_table())
    if "friction" in only:
        section("friction", "Oblique wall impacts against the friction settings (v_n = 10 cm/s; slip 40 or 1 cm/s)",
                friction_table())
    if "dt" in only:
        df, runs = dt_table(args.jobs)
        save_csv(runs, out / "bench_mujoco_dt_runs.csv", index=False)
        section("dt", f"Work-precision: f against dt ({len(WP_SEEDS)} seeds, {WP_SETTLE:g} + {WP_PERIODS:g} periods; "
                f"reference dt = {min(DTS):g} s; CPU time of this process)", df)
    if "condim" in only:
        from studies.bench.mujoco_setup import condim_table

        section("condim", "condim 1 against 3 at mu = 0 (CPU time per step, medians of interleaved pairs; ratio: "
                "median of the pairs' condim 1 / condim 3)", condim_table())
    if "compile" in only:
        from studies.bench.mujoco_setup import compile_table

        section("compile", "Building the model at N disks (CPU s; vs_engine: total over the engine's "
                "from_xml_string; identical: every MjModel array equal to the XML-built one's)", compile_table())
    write_keeping_notes(out / ("bench_mujoco.md" if only == set(sections)
                               else f"bench_mujoco_{'_'.join(sorted(only))}.md"), "\n\n".join(parts))
    return 0

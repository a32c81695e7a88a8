"""``swirl bench bullet``: the Bullet engine's time step and solver iterations, measured. CGS units.

Sections (``--only stability,dt,iterations,solver``; all by default), each on the paper's dish at N = 37:

* stability: the largest stable dt: seeds 0, 1 for 5 + 10 periods at dt up to the config's travel guard
  (``BulletConfig.dt_limit``); each run ``ok`` or the engine's guard message (deep overlap, escape);
* dt: work-precision, f against dt (4 seeds, 10 + 20 periods), with the seed-to-seed error, against the finest
  dt as the reference (``z`` = difference / combined standard error), and the CPU cost per step (process time);
* iterations: f against ``BulletConfig.iterations`` (sequential-impulse sweeps a step) at the default dt,
  against the most iterations as the reference;
* solver: is f's dependence on dt the solver's? f at a coarse and at the default dt with more iterations and with
  Bullet's positional correction (``BulletConfig.erp`` = 0.2), and the overlaps the pack carries (mean overlap
  of the touching pairs and the deepest one over the recorded frames [cm]; also in the iterations section):
  with erp = 0 an overlap made in a step is never pushed out;
* elastic: restitution near 1 at the default dt (Scene.gamma_n set for e_disk = 0.664 (the paper's) to 1; e_wall
  follows): an undriven dish (random velocities, rms 20 cm/s, 0.5 s; mu = 0 and 0.5; erp 0 and Bullet's 0.2), whose
  kinetic energy may only fall, and a driven one (5 periods, mu = 0.5) against the adapter's ``compared_with``
  engine (pymunk) in the same Scenes: the
  largest and the last kinetic energy over the first, per-period means, the deepest overlap and the largest
  centre radius in the dish frame;
* cost: where the time goes at N = 37: the engine against a bare pybullet loop on the same world, and the plain
  loop's cost under Bullet's settings (iterations, dt, the contact pairs, cone friction, pair sorting) and with
  per-body reads at every step (``studies.bench.bullet_cost``; ``--repeats`` paired rounds, medians).

``--seeds K`` runs seeds 0..K-1 in the dt, iterations and solver sections (default 4). Writes
studies/results/bench/bullet/bench_bullet_<section>.csv and bench_bullet_<section>_runs.csv (stability: its
runs), and bench_bullet.md (all sections) or bench_bullet_<sections>.md (command, git revision, machine load).
"""

from __future__ import annotations

import argparse
import math
import time
import warnings
from pathlib import Path

import pandas as pd

from reference_dem import Scene
from reference_dem import observables as obs
from reference_dem.atomic import save_csv
from reference_dem.errors import SimulationError
from studies import engines
from studies.bench.common import bench_folder, machine_note, out_help, table, write_keeping_notes
from studies.executor import run_tasks
from studies.options import JOBS, REPEATS, out_folder
from studies.options import SEEDS as SEEDS_OPTION
from studies.table import git_revision

COMMAND = "bullet"
HELP = ("Bullet engine: largest stable dt, f against dt and against solver iterations, where its time goes "
        "(N = 37)")

N = 37
STABILITY_DTS = (1e-3, 2e-3, 3e-3, 4e-3, 5e-3)
STABILITY_SEEDS, STABILITY_SETTLE, STABILITY_PERIODS = (0, 1), 5.0, 10.0
DTS = (2e-4, 5e-4, 1e-3, 2e-3)
ITERATIONS = (5, 10, 25, 50, 100)
#: The solver section's (dt, iterations, erp): the coarse dt 1e-3 s (f 0.2 rad/s above the default dt's) with 50
#: and 200 iterations, each with erp 0 and 0.2, and the default dt with 0.2.
SOLVER = ((1e-3, 50, 0.0), (1e-3, 200, 0.0), (1e-3, 50, 0.2), (1e-3, 200, 0.2), (2e-4, 50, 0.2))
SEEDS = 4
SETTLE, PERIODS = 10.0, 20.0
SECTIONS = ("stability", "dt", "iterations", "solver", "elastic", "cost")
#: The elastic section: e_disk targets [-], the undriven run [s] and the driven one [periods].
ELASTIC_E = (0.664, 0.9, 0.95, 0.98, 0.99, 1.0)
ELASTIC_DRIVEN_E = (0.664, 0.95, 0.98, 1.0)
ELASTIC_UNDRIVEN_S, ELASTIC_DRIVEN_PERIODS = 0.5, 5.0
#: Frames [s]: every step of the default dt undriven (the first contacts of the random start act within 1 ms),
#: every 4 ms driven.
ELASTIC_FRAMES = {False: 2e-4, True: 4e-3}


def plain_loop_times(scene: Scene, config, initial: dict, steps: int) -> tuple[float, float]:  # noqa: ANN001
    """(wall, CPU) seconds of Bullet's plain loop (``studies.bench.plain_loops``; ``swirl bench impulse-plain``,
    ``swirl bench scaling --only engines``): the engine's own world built at ``initial`` (angle and spin 0 where
    absent), then per step one ``setGravity`` (the fictitious gravity computed before) and one
    ``stepSimulation`` (``studies.bench.bullet_cost.plain_loop``: its last state is the engine's, bit for bit)."""
    import numpy as np

    from studies.bench.bullet_cost import plain_loop_times as timed

    zero = np.zeros(len(initial["pos"]))
    wall, cpu, stepper = timed(scene, config, {"angle": zero, "spin": zero, **initial}, steps)
    stepper.close()
    return wall, cpu


def gamma_for(e_disk: float, scene: Scene | None = None) -> float:
    """The normal damping rate gamma_N [1/s] giving the disk-disk restitution ``e_disk`` in (0, 1] at the
    Scene's stiffness and mass (e = exp(-gamma t_c / 2), t_c = pi / sqrt(Y / m_eff - gamma^2 / 4))."""
    sc = scene or Scene()
    a = -2.0 * math.log(e_disk) / math.pi
    return a * math.sqrt(sc.stiffness / sc.m_eff("disk")) / math.sqrt(1.0 + a * a / 4.0)


def _elastic_worker(task, progress):
    """One elastic-section run: (engine, e_disk, mu, erp, driven) -> its row."""
    import numpy as np

    from studies.stress.classify import kinetic, max_overlap, random_velocities, run_batch

    engine, e_disk, mu, erp, driven = task
    base = Scene(n=N, gamma_n=gamma_for(e_disk) if e_disk < 1 else 0.0, mu_disk=mu, mu_wall=mu)
    sc = base if driven else base.replace(amplitude=0.0)
    e = engines.get(engine)
    cfg = e.make_config(erp=erp) if engine == COMMAND else e.default_config()
    c0 = time.process_time()
    kw = {"periods": ELASTIC_DRIVEN_PERIODS} if driven else {
        "duration": ELASTIC_UNDRIVEN_S, "initial": [random_velocities(sc, 0)]}
    (tr,) = run_batch(engine, [sc], cfg, seeds=[0], sample_dt=ELASTIC_FRAMES[driven], **kw)
    row = {"section": "elastic", "engine": engine, "driven": driven, "n": N, "dt": cfg.dt, "erp": erp if engine ==
           COMMAND else math.nan, "mu": mu, "e_disk": sc.restitution_disk, "e_wall": sc.restitution_wall,
           "gamma_n": sc.gamma_n}
    if isinstance(tr, SimulationError):
        row.update(status="guard", reason=str(tr).splitlines()[0])
    else:
        ke = kinetic(tr)
        pos, _ = tr.dish_frame()
        per = [float(ke[(tr.t >= k * sc.period) & (tr.t < (k + 1) * sc.period)].mean())
               for k in range(int(ELASTIC_DRIVEN_PERIODS))] if driven else []
        row.update(status="ok", reason="", ke_max_over_first=float(ke.max() / ke[0]),
                   ke_last_over_first=float(ke[-1] / ke[0]), t_of_max_s=float(tr.t[int(np.argmax(ke))]),
                   ke_per_period=" ".join(f"{x:.0f}" for x in per), max_overlap_over_r=max_overlap(tr),
                   max_centre_radius_cm=float(np.linalg.norm(pos, axis=-1).max()),
                   cpu_s=time.process_time() - c0)
    progress(1.0)
    return [row]


def _elastic_tasks() -> list[tuple]:
    undriven = [(COMMAND, e, mu, erp, False) for erp in (0.0, 0.2) for mu in (0.0, 0.5) for e in ELASTIC_E]
    other = engines.get(COMMAND).compared_with
    return undriven + [(name, e, 0.5, 0.0, True) for name in (COMMAND, other) for e in ELASTIC_DRIVEN_E]


def overlaps(pos, radius: float) -> tuple[float, float]:
    """Mean overlap of the touching disk pairs over all frames and the deepest one [cm]; ``pos`` (frames, N, 2)
    [cm], disks of ``radius`` [cm]."""
    import numpy as np

    d = np.linalg.norm(pos[:, :, None, :2] - pos[:, None, :, :2], axis=-1)
    i, j = np.triu_indices(pos.shape[1], 1)
    depth = 2.0 * radius - d[:, i, j]
    touching = depth[depth > 0]
    return (float(touching.mean()) if touching.size else 0.0), float(max(depth.max(), 0.0))


def _worker(task, progress):
    section, dt, iterations, erp, seed = task
    e = engines.get("bullet")
    settle, periods = (STABILITY_SETTLE, STABILITY_PERIODS) if section == "stability" else (SETTLE, PERIODS)
    cfg = e.make_config(dt=dt, iterations=iterations, erp=erp)
    guard = "allowed" if cfg.dt <= cfg.dt_limit(Scene(n=N)) else "refused"
    cfg = cfg.replace(force=guard == "refused")  # past the guard on purpose: where it stands and why
    row = {"section": section, "n": N, "dt": cfg.dt, "iterations": cfg.iterations, "seed": seed, "guard": guard}
    if section == "solver":
        row["erp"] = cfg.erp
    c0 = time.process_time()
    warnings.simplefilter("ignore", RuntimeWarning)  # force=True warns by design
    try:
        tr = e.simulate_one(Scene(n=N), cfg, periods=periods, settle=settle, seed=seed, fields=("vel",))
    except SimulationError as exc:  # a result here: where the engine stops
        row.update(status="guard", reason=str(exc).splitlines()[0], f=math.nan, cpu_s=time.process_time() - c0)
    else:
        cpu = time.process_time() - c0
        row.update(status="ok", reason="", f=obs.f(tr).value, omega_l=obs.omega_l(tr).value,
                   cpu_s=cpu,
                   steps=tr.info["steps"], cpu_us_per_step=1e6 * cpu / tr.info["steps"])
        if section in ("iterations", "solver"):
            row["overlap_mean_cm"], row["overlap_max_cm"] = overlaps(tr.pos, Scene().disk_radius)
    progress(1.0)
    return [row]


def _summary(runs: pd.DataFrame, key, ref_value) -> pd.DataFrame:
    """Seed means of f per ``key`` value (a column, or a list of columns with ``ref_value`` a tuple) against the
    ``ref_value`` row (finest dt / most iterations / the default config); means of the other numbers."""
    keys = [key] if isinstance(key, str) else list(key)
    ok = runs[runs.status == "ok"]
    ref = ok[(ok[keys] == pd.Series(ref_value if keys != [key] else [ref_value], index=keys)).all(axis=1)]
    out = []
    for value, g in ok.groupby(keys):
        value = value if len(keys) > 1 else value[0]
        sig = math.hypot(g.f.std(ddof=1) / math.sqrt(len(g)), ref.f.std(ddof=1) / math.sqrt(len(ref)))
        row = dict(zip(keys, value, strict=True)) if len(keys) > 1 else {key: value}
        row.update({"n": N, "seeds": len(g), "f": g.f.mean(), "f_err": g.f.std(ddof=1) / math.sqrt(len(g)),
                    "f_minus_ref": g.f.mean() - ref.f.mean(),
                    "z": (g.f.mean() - ref.f.mean()) / sig if sig > 0 and value != ref_value else 0.0,
                    "cpu_us_per_step": g.cpu_us_per_step.median(),
                    "cpu_s_per_sim_s": g.cpu_s.median() / ((SETTLE + PERIODS) * Scene().period)})
        for c in ("overlap_mean_cm", "overlap_max_cm"):
            if c in g and g[c].notna().any():
                row[c] = g[c].mean()
        out.append(row)
    return pd.DataFrame(out)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--only", default=None, help=f"comma list of {', '.join(SECTIONS)} (default all)")
    p.add_argument("--jobs", type=JOBS, default=1, help=f"processes, {JOBS.describe()} (default 1)")
    p.add_argument("--seeds", type=SEEDS_OPTION, default=SEEDS,
                   help=f"seeds 0..K-1 of the dt, iterations and solver sections, {SEEDS_OPTION.describe()} "
                   f"(default {SEEDS})")
    p.add_argument("--repeats", type=REPEATS, default=5,
                   help=f"paired rounds of the cost section, medians quoted, {REPEATS.describe()} (default 5)")
    p.add_argument("--out", type=out_folder, default=str(bench_folder("bullet")), help=out_help("bullet"))


def run(args: argparse.Namespace) -> int:
    from swirl_bullet.config import BulletConfig
    from swirl_bullet.engine import pybullet

    only = {x.strip() for x in args.only.split(",") if x.strip()} if args.only is not None else set(SECTIONS)
    if not only or only - set(SECTIONS):
        raise ValueError(f"--only: {args.only!r}; choose a comma list from {','.join(SECTIONS)}")
    pybullet()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    d = BulletConfig()
    seeds = range(args.seeds)
    tasks = []
    if "stability" in only:
        tasks += [("stability", dt, d.iterations, d.erp, s) for dt in STABILITY_DTS for s in STABILITY_SEEDS]
    if "dt" in only:
        tasks += [("dt", dt, d.iterations, d.erp, s) for dt in DTS for s in seeds]
    if "iterations" in only:
        tasks += [("iterations", d.dt, it, d.erp, s) for it in ITERATIONS for s in seeds]
    if "solver" in only:
        tasks += [("solver", dt, it, erp, s) for dt, it, erp in SOLVER for s in seeds]
    rows: list[dict] = []
    weights = [(STABILITY_PERIODS if t[0] == "stability" else PERIODS) * (t[2] / 50 + 0.5) / t[1] for t in tasks]
    if tasks:
        run_tasks(tasks, _worker, lambda _t, r: rows.extend(r), jobs=args.jobs, weights=weights, label="bench bullet")
    runs = pd.DataFrame(rows).sort_values(["section", "dt", "iterations", "seed"]) if rows else pd.DataFrame()
    cmd = (f"swirl bench bullet --only {','.join(s for s in SECTIONS if s in only)} --jobs {args.jobs}"
           + (f" --seeds {args.seeds}" if args.seeds != SEEDS else "")
           + (f" --repeats {args.repeats}" if "cost" in only else ""))
    parts = [f"# swirl bench bullet\n\nCommand: `{cmd}`; git revision {git_revision()}; {machine_note()}.\n"]
    if "stability" in only:
        df = runs[runs.section == "stability"][["dt", "seed", "guard", "status", "reason", "f"]]
        save_csv(df, out / "bench_bullet_stability.csv", index=False)
        parts.append(f"## Stability: N = {N}, {STABILITY_SETTLE:g} + {STABILITY_PERIODS:g} periods, "
                     f"{d.iterations} iterations\n\n" + table(df, 4))
    for section, key, ref in (("dt", "dt", min(DTS)), ("iterations", "iterations", max(ITERATIONS))):
        if section in only:
            sub = runs[runs.section == section]
            df = _summary(sub, key, ref)
            save_csv(df, out / f"bench_bullet_{section}.csv", index=False)
            save_csv(sub, out / f"bench_bullet_{section}_runs.csv", index=False)
            fixed = f"{d.iterations} iterations" if key == "dt" else f"dt = {d.dt:g} s"
            parts.append(f"## f against {key} (N = {N}, {args.seeds} seeds, {SETTLE:g} + {PERIODS:g} periods, "
                         f"{fixed}; reference {key} = {ref:g}; CPU time of the worker process)\n\n" + table(df, 4))
    if "solver" in only:
        sub = runs[runs.section == "solver"]
        df = _summary(sub, ["dt", "iterations", "erp"], SOLVER[0])
        save_csv(df, out / "bench_bullet_solver.csv", index=False)
        save_csv(sub, out / "bench_bullet_solver_runs.csv", index=False)
        parts.append(f"## f against the solver's iterations and ERP at two dt (N = {N}, {args.seeds} seeds, "
                     f"{SETTLE:g} + {PERIODS:g} periods; reference dt = {SOLVER[0][0]:g} s, {SOLVER[0][1]} "
                     f"iterations, erp {SOLVER[0][2]:g}; overlaps [cm]: mean of "
                     "the touching pairs and the deepest, over the recorded frames)\n\n" + table(df, 4))
    if "elastic" in only:
        found: list[dict] = []
        todo = _elastic_tasks()
        run_tasks(todo, _elastic_worker, lambda _t, r: found.extend(r), jobs=args.jobs,
                  weights=[5.0 if t[4] else 1.0 for t in todo], label="bench bullet elastic")
        df = pd.DataFrame(found).sort_values(["driven", "engine", "erp", "mu", "e_disk"])
        save_csv(df, out / "bench_bullet_elastic.csv", index=False)
        parts.append(f"## Restitution near 1 (N = {N}, default dt; undriven: random velocities rms 20 cm/s, "
                     f"{ELASTIC_UNDRIVEN_S:g} s, seed 0; driven: {ELASTIC_DRIVEN_PERIODS:g} periods from the "
                     "placement, mu = 0.5; kinetic energy in the dish frame [erg], translation + rotation)\n\n"
                     + table(df.drop(columns=["section", "n"]), 4))
    if "cost" in only:
        parts.append(cost_section(out, args.repeats))
    text = "\n\n".join(parts)
    print(text)
    name = "bench_bullet.md" if only == set(SECTIONS) else f"bench_bullet_{'_'.join(sorted(only))}.md"
    write_keeping_notes(out / name, text)
    return 0


def cost_section(out: Path, repeats: int) -> str:
    """The cost section: writes bench_bullet_cost.csv, returns its text (studies.bench.bullet_cost)."""
    from studies.bench import bullet_cost as bc

    df, comp = bc.measure(repeats)
    save_csv(df, out / "bench_bullet_cost.csv", index=False)
    islands = "; ".join(f"{b} bodies, {it} iterations used, residual {res}" for b, it, res in comp["solver_islands"])
    return (f"## Where the time goes (N = {bc.N}, default config, {bc.STEPS} steps from a swirled start, "
            f"{repeats} paired rounds; CPU time; vs_plain: the median of the per-round ratios)\n\n"
            + table(df, 4) + f"\n\nAt the start: one guard check {comp['check_us']:.0f} us, one read of every "
            f"disk's joints {comp['read_us']:.0f} us; the engine stops (checks every 50 steps, frames every "
            f"{comp['sample_every']} steps) {comp['stops_per_step']:.3f} times a step; Bullet holds "
            f"{comp['contacts_disk_disk']:.1f} disk-disk and {comp['contacts_disk_wall']:.1f} disk-wall contacts a "
            f"step (mean of {bc.CONTACT_STEPS} steps); solver analytics of one step: {islands}.\n")

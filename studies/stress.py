"""``swirl stress``: where does each engine stop being trustworthy? dt, stiffness, driving and hard scenes.

Every run is put in one of three classes (plus ``refused`` for what the built-in guard will not run):

* **unstable**: a NaN, a disk out of the dish (SimulationError), an overlap deeper than
  ``OVERLAP_UNSTABLE`` = 0.2 of the disk radius, or kinetic energy growing above ``ENERGY_GROWTH`` = 1.01 of
  its initial value in a dish that is *not* driven (all contacts dissipate, so the energy can only fall);
* **inaccurate** (stable but wrong): an error above ``ACCURACY_THRESHOLD`` = 2 % against the converged
  result (see below), or, for the driving and hard-scene runs, an overlap deeper than
  ``OVERLAP_INACCURATE`` = 0.05 r (the linear contact law and the impulse model both assume small overlaps);
* **accurate**: neither.

Accuracy of a (engine, integrator, stiffness, dt) point is measured on deterministic two-body collisions, so
that chaos does not pass for error: the normal restitution of a head-on disk-disk and disk-wall impact
against the exact exp(-gamma_N t_c / 2) (the paper's linear law), and the spin left by an oblique,
sticking (viscous-tangential) disk-wall impact against the same impact at t_c/dt = 400 with Gear-5 (pymunk:
against pymunk at a quarter of the smallest dt of the scan). Stability is measured on N = 37 disks (the
dense, many-contact case): one driven run from the placement at rest (the wall hits the disks at full drive
speed) and one undriven run with random velocities (energy must not grow).

Sections (``--only``; every section appends to its resumable table in ``--out``):

* ``dt``: dt ladders from well below to past the limit at Y x 1, 10, 100, for verlet, gear5 and pymunk, run
  with ``force=True``; the guard's verdict (allowed/refused) is stored beside the class.
* ``drive``: amplitude x 0.1 ... 5 and frequency x 0.25 ... 8 of the paper's at the default dt.
* ``hard``: N = 42 jammed, initial overlaps, mu = 0 and 2, gamma_N = 0, one disk hitting the wall at up to
  10^4 cm/s (pymunk tunnelling).
* ``long``: N = 37 at the default settings for many periods: dish drift, escape, overlaps, slow energy growth.
* ``cost``: CPU time of N = 37 with the engine's safety checks at the default check_every and with checks at
  the first and last frame only.

Outputs in ``--out`` (default studies/results/stress): ``settings.json``, ``dt.csv``, ``limits.csv``,
``drive.csv``, ``hard.csv``, ``long.csv``, ``long_series.csv``, ``cost.csv``, ``map_dt.png``, ``map_drive.png``,
``long.png``. ``swirl stress --report FILE`` writes the markdown summary (studies/results/stress.md).
Units: CGS (s, cm, g); dt in s, overlaps as a fraction of the disk radius.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from reference_dem import Scene, SimulationError, StabilityError
from reference_dem.dem.config import DemConfig
from reference_dem.placement import initial_state

from .executor import run_tasks
from .table import ResultTable, check_settings, provenance

OVERLAP_UNSTABLE = 0.2
OVERLAP_INACCURATE = 0.05
ACCURACY_THRESHOLD = 0.02
ENERGY_GROWTH = 1.01
#: Periods of spin-up from rest left out of the long runs' energy-growth test.
LONG_SKIP = 10
PAPER_Y = Scene().stiffness
CLASSES = ("accurate", "inaccurate", "unstable", "refused")
CLASS_COLOURS = {"accurate": "#2e8b57", "inaccurate": "#f0a500", "unstable": "#c0392b", "refused": "#888888"}

PRESETS: dict[str, dict[str, Any]] = {
    # The committed study (about 10-15 min CPU on this machine).
    "default": {
        "n_stab": 37, "stab_s": 0.2, "stiffness": [1, 10, 100],
        "ladder": {"verlet": [-6, 6], "gear5": [-4, 7]}, "pymunk_dt": [1.25e-4, 2.5e-4, 5e-4, 1e-3, 2e-3, 4e-3,
                                                                        8e-3, 1.6e-2],
        "amp": [0.1, 0.3, 1.0, 2.0, 5.0], "freq": [0.25, 0.5, 1.0, 2.0, 4.0, 8.0], "n_drive": 37,
        "drive_periods": 1.5, "long_n": 37, "long_dem": 30.0, "long_pymunk": 1000.0,
    },
    # A smoke test (seconds): tiny ladders, N = 6, short runs.
    "tiny": {
        "n_stab": 6, "stab_s": 0.02, "stiffness": [1, 100], "ladder": {"verlet": [-1, 1], "gear5": [-1, 1]},
        "pymunk_dt": [1e-3, 8e-3], "amp": [1.0, 5.0], "freq": [1.0, 8.0], "n_drive": 6, "drive_periods": 0.5,
        "long_n": 6, "long_dem": 3.0, "long_pymunk": 3.0,
    },
}  # fmt: skip

DT_COLUMNS = [
    "engine", "integrator", "stiffness_factor", "dt", "dt_over_limit", "guard", "cls", "reason",
    "e_disk_err", "e_wall_err", "spin_err", "max_overlap_driven", "max_overlap_undriven", "energy_ratio",
    "dt_limit_guard", "wall_s", "git_rev",
]  # fmt: skip
DT_KEY = ["engine", "integrator", "stiffness_factor", "dt"]
DRIVE_COLUMNS = [
    "engine", "amp_factor", "freq_factor", "peak_accel_g", "dt", "guard", "cls", "reason", "max_overlap",
    "max_speed_dish", "wall_s", "git_rev",
]  # fmt: skip
DRIVE_KEY = ["engine", "amp_factor", "freq_factor"]
HARD_COLUMNS = ["engine", "case", "detail", "guard", "cls", "reason", "max_overlap", "energy_ratio", "wall_s",
                "git_rev"]  # fmt: skip
HARD_KEY = ["engine", "case"]
LONG_COLUMNS = [
    "engine", "n", "periods", "dt", "cls", "reason", "max_overlap", "overlap_first_half", "overlap_second_half",
    "ke_first_third", "ke_last_third", "ke_ratio", "ke_ratio_err", "max_radius", "dish_drift", "f", "f_err",
    "wall_s", "git_rev",
]  # fmt: skip
LONG_KEY = ["engine"]
SERIES_COLUMNS = ["engine", "period", "ke_dish", "max_overlap", "max_radius"]
SERIES_KEY = ["engine", "period"]
COST_COLUMNS = ["engine", "n", "periods", "check_every", "wall_s_checks", "wall_s_no_checks", "overhead",
                "repeats", "git_rev"]  # fmt: skip
COST_KEY = ["engine"]
TABLES = {
    "dt": (DT_COLUMNS, DT_KEY),
    "drive": (DRIVE_COLUMNS, DRIVE_KEY),
    "hard": (HARD_COLUMNS, HARD_KEY),
    "long": (LONG_COLUMNS, LONG_KEY),
    "long_series": (SERIES_COLUMNS, SERIES_KEY),
    "cost": (COST_COLUMNS, COST_KEY),
}
SECTIONS = ("dt", "drive", "hard", "long", "cost")


# ---- engine access -----------------------------------------------------------------------------------


def make_config(engine: str, integrator: str, dt: float | None, force: bool):
    if engine == "dem":
        return DemConfig(integrator=integrator, force=force, **({} if dt is None else {"dt": dt}))
    from swirl_pymunk.config import PymunkConfig

    return PymunkConfig(force=force, **({} if dt is None else {"dt": dt}))


def guard_verdict(engine: str, integrator: str, dt: float | None, scene: Scene) -> tuple[str, float]:
    """("allowed" | "refused", the guard's dt limit [s]) of the engine's validate() without force."""
    cfg = make_config(engine, integrator, dt, force=False)
    limit = cfg.stability(scene)["dt_limit"] if engine == "dem" else pymunk_guard_limit(scene)
    try:
        cfg.validate(scene)
    except StabilityError:
        return "refused", limit
    return "allowed", limit


def pymunk_guard_limit(scene: Scene) -> float:
    """Largest dt [s] that PymunkConfig.validate accepts for ``scene`` (bisection: robust to guard changes)."""
    from swirl_pymunk.config import PymunkConfig

    def ok(dt: float) -> bool:
        try:
            PymunkConfig(dt=dt).validate(scene)
        except StabilityError:
            return False
        return True

    lo, hi = 1e-9, 10.0
    if ok(hi):
        return math.inf
    for _ in range(60):
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def _simulate(
    engine: str,
    scenes: list[Scene],
    cfg,
    *,
    duration: float | None = None,
    periods: float | None = None,
    seeds: list[int],
    initial: list | None = None,
    sample_dt: float = 2e-4,
) -> list:
    """Run ``scenes`` (DEM: one batch); returns per scene a Trajectory or the SimulationError it raised.

    A failing system of a DEM batch is taken out and the rest rerun, so one blow-up costs only itself.
    """
    period = scenes[0].period
    if periods is None:
        periods = duration / period
    every = max(1, round(sample_dt / cfg.dt))
    initial = initial or [None] * len(scenes)
    out: list = [None] * len(scenes)
    todo = list(range(len(scenes)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        if engine == "dem":
            from reference_dem.dem.engine import simulate

            while todo:
                try:
                    trajs = simulate(
                        [scenes[i] for i in todo],
                        cfg,
                        periods=periods,
                        sample_every=every,
                        seed=[seeds[i] for i in todo],
                        initial=[initial[i] for i in todo],
                        fields=("vel", "spin"),
                    )
                except SimulationError as exc:
                    out[todo[exc.system]] = exc
                    todo.pop(exc.system)
                    continue
                for i, tr in zip(todo, trajs, strict=True):
                    out[i] = tr
                todo = []
        else:
            from swirl_pymunk.engine import simulate

            for i in todo:
                try:
                    out[i] = simulate(
                        scenes[i],
                        cfg,
                        periods=periods,
                        sample_every=every,
                        seed=seeds[i],
                        initial=initial[i],
                        fields=("vel", "spin"),
                    )
                except SimulationError as exc:
                    out[i] = exc
    return out


def max_overlap(traj) -> float:
    """Deepest disk-disk or disk-wall overlap over all frames, as a fraction of the disk radius."""
    from reference_dem.observables import overlap_series

    ov = overlap_series(traj)
    deepest = max(float(np.max(ov["max_overlap_disk"])), float(np.max(ov["max_overlap_wall"])))
    return max(deepest, 0.0) / traj.scene.disk_radius


def kinetic(traj) -> np.ndarray:
    """Dish-frame kinetic energy (translation + rotation) per frame [erg]."""
    from reference_dem.observables import energy_series

    e = energy_series(traj)
    return e["kinetic_dish"] + e.get("rotational", 0.0)


def random_velocities(scene: Scene, seed: int, speed: float = 20.0) -> dict:
    pos, _ = initial_state(scene, seed)
    rng = np.random.default_rng(1000 + seed)
    return {"pos": pos, "vel": rng.normal(scale=speed / math.sqrt(2), size=(scene.n, 2))}


def stability_class(result, *, undriven: bool = False) -> tuple[str, str, float, float]:
    """(class, reason, max overlap / r, energy ratio) of one run's Trajectory or SimulationError."""
    if isinstance(result, SimulationError):
        return "unstable", str(result).split(" (system")[0], math.nan, math.nan
    ov = max_overlap(result)
    ratio = math.nan
    if undriven:
        ke = kinetic(result)
        ratio = float(np.max(ke) / ke[0]) if ke[0] > 0 else math.nan
        if not np.isfinite(ke).all() or ratio > ENERGY_GROWTH:
            return "unstable", f"undriven kinetic energy grew x{ratio:.3g}", ov, ratio
    if not math.isfinite(ov) or ov > OVERLAP_UNSTABLE:
        return "unstable", f"overlap {ov:.3g} r > {OVERLAP_UNSTABLE} r", ov, ratio
    return "ok", "", ov, ratio


# ---- two-body accuracy -------------------------------------------------------------------------------


def dem_impacts(integrator: str, stiffness: float, dt: float) -> dict[str, float]:
    """Restitution errors (disk, wall; vs exact) and oblique-impact spin (absolute) of the DEM at ``dt``."""
    from reference_dem.dem.impacts import head_on, impact_scene, oblique_wall

    out = {}
    with np.errstate(all="ignore"):
        for kind in ("disk", "wall"):
            sc = impact_scene(kind, stiffness=stiffness)
            try:
                r = head_on(kind, integrator, sc.contact_time(kind) / dt, scene=sc)
                out[f"e_{kind}_err"] = float(r["e_rel_err"]) if np.isfinite(r["e"]) else math.inf
                out[f"e_{kind}"] = float(r["e"])
            except (RuntimeError, FloatingPointError, ValueError):
                out[f"e_{kind}_err"] = math.inf
                out[f"e_{kind}"] = math.inf
        sc = impact_scene("wall", mu_wall=0.5, dish_radius=1e4, stiffness=stiffness)
        try:
            r = oblique_wall(integrator, 10.0, 1.0, sc.contact_time("wall") / dt, clip=False, scene=sc)
            out["spin"] = float(r["dspin"])
        except (RuntimeError, FloatingPointError, ValueError):
            out["spin"] = math.nan
    return out


def pymunk_impacts(stiffness: float, dt: float) -> dict[str, float]:
    """The same three impacts in pymunk (kinematic ring of 96 segments, hit mid-segment)."""
    from swirl_pymunk.config import PymunkConfig
    from swirl_pymunk.engine import _COL, build_space, run_steps

    cfg = PymunkConfig(dt=dt, force=True)
    out = {}
    big_r = 20.0
    phi = math.pi / cfg.wall_segments  # a segment's midpoint
    nrm = np.array([math.cos(phi), math.sin(phi)])
    tan = np.array([-nrm[1], nrm[0]])
    c = _COL["vel"]
    for kind, mu, slip in (("disk", 0.0, 0.0), ("wall", 0.0, 0.0), ("oblique", 0.5, 1.0)):
        sc = Scene(
            n=2 if kind == "disk" else 1, amplitude=0.0, dish_radius=big_r, mu_disk=mu, mu_wall=mu, stiffness=stiffness
        )
        r = sc.disk_radius
        v0 = 10.0
        if kind == "disk":
            pos = [[-(r + 0.01), 0.0], [r + 0.01, 0.0]]
            vel = [[v0 / 2, 0.0], [-v0 / 2, 0.0]]
        else:
            pos = [(big_r - r - 0.01) * nrm]
            vel = [v0 * nrm + slip * tan]
        system = build_space(sc, cfg, np.array(pos), np.array(vel))
        run_steps(system, 0, max(4, math.ceil(0.02 / dt)))
        rows = system.read()
        if kind == "disk":
            u = rows[2, c] - rows[1, c]
            out["e_disk"] = float(u / v0)
            out["e_disk_err"] = float(abs(u / v0 - sc.restitution_disk) / sc.restitution_disk)
        elif kind == "wall":
            u = -float(rows[1, c : c + 2] @ nrm)
            out["e_wall"] = float(u / v0)
            out["e_wall_err"] = float(abs(u / v0 - sc.restitution_wall) / sc.restitution_wall)
        else:
            out["spin"] = float(rows[1, _COL["spin"]])
    return out


# ---- workers -----------------------------------------------------------------------------------------


def _dt_ladder(settings: dict, engine: str, integrator: str) -> list[float]:
    if engine == "pymunk":
        return list(settings["pymunk_dt"])
    base = DemConfig(integrator=integrator).stability(Scene(n=2))["tangential"]["dt_limit"]
    lo, hi = settings["ladder"][integrator]
    return [float(f"{base * 2 ** (k / 2):.4g}") for k in range(lo, hi + 1)]


def work_dt(task: dict, report) -> list[dict]:  # noqa: ANN001
    """One (engine, integrator, dt): all stiffness factors, impacts + driven + undriven N-disk runs."""
    t0 = time.perf_counter()
    engine, integrator, dt = task["engine"], task["integrator"], task["dt"]
    factors = task["stiffness"]
    n = task["n_stab"]
    driven = [Scene(n=n, stiffness=PAPER_Y * f) for f in factors]
    undriven = [Scene(n=n, stiffness=PAPER_Y * f, amplitude=0.0) for f in factors]
    inits = [None] * len(factors) + [random_velocities(s, 0) for s in undriven]
    cfg = make_config(engine, integrator, dt, force=True)
    results = _simulate(
        engine, driven + undriven, cfg, duration=task["stab_s"], seeds=[0] * (2 * len(factors)), initial=inits
    )
    report(0.9)
    rows = []
    for k, f in enumerate(factors):
        y = PAPER_Y * f
        c1, r1, ov1, _ = stability_class(results[k])
        c2, r2, ov2, ratio = stability_class(results[len(factors) + k], undriven=True)
        guard, limit = guard_verdict(engine, integrator, dt, driven[k])
        imp = dem_impacts(integrator, y, dt) if engine == "dem" else pymunk_impacts(y, dt)
        ref = task["spin_ref"][str(f)]
        spin_err = abs(imp["spin"] - ref) / abs(ref) if math.isfinite(imp["spin"]) else math.inf
        errs = {"e_disk_err": imp["e_disk_err"], "e_wall_err": imp["e_wall_err"], "spin_err": spin_err}
        if c1 == "unstable" or c2 == "unstable":
            cls, reason = "unstable", ("driven: " + r1 if c1 == "unstable" else "undriven: " + r2)
        elif not all(math.isfinite(v) for v in errs.values()):
            cls, reason = "unstable", "two-body impact blew up"
        elif max(imp["e_disk"], imp["e_wall"]) > 1.0:
            cls, reason = "unstable", f"a two-body impact gains energy (e = {max(imp['e_disk'], imp['e_wall']):.3g})"
        else:
            worst = max(errs, key=errs.get)
            if errs[worst] > ACCURACY_THRESHOLD:
                cls, reason = "inaccurate", f"{worst} = {errs[worst]:.2g} > {ACCURACY_THRESHOLD}"
            else:
                cls, reason = "accurate", ""
        rows.append({
            "engine": engine, "integrator": integrator, "stiffness_factor": f, "dt": dt,
            "dt_over_limit": dt / limit, "guard": guard, "cls": cls, "reason": reason, **errs,
            "max_overlap_driven": ov1, "max_overlap_undriven": ov2, "energy_ratio": ratio,
            "dt_limit_guard": limit, "wall_s": round(time.perf_counter() - t0, 2), "git_rev": task["git_rev"],
            "_table": "dt",
        })  # fmt: skip
    return rows


def drive_class(result) -> tuple[str, str, float]:
    cls, reason, ov, _ = stability_class(result)
    if cls == "ok" and ov > OVERLAP_INACCURATE:
        return "inaccurate", f"overlap {ov:.3g} r > {OVERLAP_INACCURATE} r", ov
    return ("accurate" if cls == "ok" else cls), reason, ov


def work_drive(task: dict, report) -> list[dict]:  # noqa: ANN001
    """One (engine, frequency factor): every amplitude factor (one DEM batch) at the default dt."""
    t0 = time.perf_counter()
    engine, ff = task["engine"], task["freq_factor"]
    base = Scene()
    scenes = [
        Scene(n=task["n_drive"], amplitude=base.amplitude * a, frequency=base.frequency * ff) for a in task["amp"]
    ]
    integ = "verlet"
    cfg = make_config(engine, integ, None, force=True)
    results = _simulate(
        engine,
        scenes,
        cfg,
        periods=task["drive_periods"],
        seeds=[0] * len(scenes),
        sample_dt=min(2e-4, scenes[0].period / 100),
    )
    rows = []
    for a, sc, res in zip(task["amp"], scenes, results, strict=True):
        cls, reason, ov = drive_class(res)
        guard, _ = guard_verdict(engine, integ, None, sc)
        vmax = math.nan
        if not isinstance(res, SimulationError):
            _, rel_v = res.dish_frame()
            vmax = float(np.sqrt((rel_v**2).sum(-1)).max())
        rows.append({
            "engine": engine, "amp_factor": a, "freq_factor": ff, "peak_accel_g": sc.peak_acceleration / 981.0,
            "dt": cfg.dt, "guard": guard, "cls": cls, "reason": reason, "max_overlap": ov, "max_speed_dish": vmax,
            "wall_s": round(time.perf_counter() - t0, 2), "git_rev": task["git_rev"], "_table": "drive",
        })  # fmt: skip
    report(1.0)
    return rows


def hard_cases(n_scale: int) -> dict[str, dict[str, Any]]:
    """name -> {scene, initial (or None), periods, undriven, detail}."""
    out: dict[str, dict[str, Any]] = {}
    full = Scene(n=42)
    out["jammed_N42"] = {"scene": full, "initial": None, "periods": 2.0, "detail": "N = 42 close packing, 2 periods"}
    for frac in (0.1, 0.3):
        sc = Scene(n=20)
        pos, vel = initial_state(sc, 0)
        # Shrink the pack towards the dish centre until the closest pair overlaps by `frac` r.
        d = np.sqrt(((pos[:, None] - pos[None]) ** 2).sum(-1))
        d[np.diag_indices(sc.n)] = np.inf
        scale = (2 * sc.disk_radius * (1 - frac / 2)) / d.min()
        centre = sc.dish_position(0.0)
        init = {"pos": centre + (pos - centre) * min(scale, 1.0), "vel": vel}
        out[f"overlap_{frac:g}r"] = {
            "scene": sc,
            "initial": init,
            "periods": 1.0,
            "detail": f"N = 20 pack shrunk so the closest pair overlaps {frac:g} r",
        }
    for mu in (0.0, 2.0):
        out[f"mu_{mu:g}"] = {
            "scene": Scene(n=26, mu_disk=mu, mu_wall=mu),
            "initial": None,
            "periods": 2.0,
            "detail": f"N = 26, mu_disk = mu_wall = {mu:g}, 2 periods",
        }
    out["elastic_undriven"] = {
        "scene": Scene(n=26, gamma_n=0.0, amplitude=0.0),
        "initial": random_velocities(Scene(n=26, gamma_n=0.0, amplitude=0.0), 0),
        "periods": 1.0,
        "undriven": True,
        "detail": "N = 26, gamma_N = 0, mu = 0.5, not driven: energy may only fall",
    }
    out["elastic_driven"] = {
        "scene": Scene(n=26, gamma_n=0.0),
        "initial": None,
        "periods": 2.0,
        "detail": "N = 26, gamma_N = 0 (e = 1), driven, 2 periods",
    }
    one = Scene(n=1)
    for speed in (1e2, 1e3, 1e4):
        pos = np.array([[one.dish_radius - one.disk_radius - 0.05, 0.0]]) + one.dish_position(0.0)
        out[f"wall_shot_{speed:g}"] = {
            "scene": one,
            "initial": {"pos": pos, "vel": np.array([[speed, 0.0]])},
            "periods": 0.25,
            "detail": f"one disk 0.05 cm from the wall at {speed:g} cm/s",
        }
    return out


def work_hard(task: dict, report) -> list[dict]:  # noqa: ANN001
    t0 = time.perf_counter()
    engine = task["engine"]
    case = hard_cases(0)[task["case"]]
    sc = case["scene"]
    cfg = make_config(engine, "verlet", None, force=True)
    guard, _ = guard_verdict(engine, "verlet", None, sc)
    (res,) = _simulate(
        engine,
        [sc],
        cfg,
        periods=case["periods"],
        seeds=[0],
        initial=[case["initial"]],
        sample_dt=1e-4 if sc.n == 1 else 2e-4,
    )
    cls, reason, ov, ratio = stability_class(res, undriven=case.get("undriven", False))
    if cls == "ok":
        if ov > OVERLAP_INACCURATE:
            cls, reason = "inaccurate", f"overlap {ov:.3g} r > {OVERLAP_INACCURATE} r"
        else:
            cls = "accurate"
    if sc.n == 1 and not isinstance(res, SimulationError):
        # A one-disk shot must come back with |v| <= its launch speed (pymunk: e_wall times it).
        speed = float(np.sqrt((res.vel[-1] ** 2).sum()))
        if speed > 1.01 * float(np.sqrt((case["initial"]["vel"] ** 2).sum())) + sc.amplitude * sc.omega:
            cls, reason = "unstable", f"the disk gained speed ({speed:.3g} cm/s)"
    report(1.0)
    return [{
        "engine": engine, "case": task["case"], "detail": case["detail"], "guard": guard, "cls": cls,
        "reason": reason, "max_overlap": ov, "energy_ratio": ratio, "wall_s": round(time.perf_counter() - t0, 2),
        "git_rev": task["git_rev"], "_table": "hard",
    }]  # fmt: skip


def work_long(task: dict, report) -> list[dict]:  # noqa: ANN001
    """N = 37 at the engine's default settings for many periods, summarised per period."""
    from reference_dem.observables import f as f_obs

    t0 = time.perf_counter()
    engine = task["engine"]
    sc = Scene(n=task["long_n"])
    cfg = make_config(engine, "verlet", None, force=False)
    periods = task["periods"]
    every = max(1, round(sc.period / 20 / cfg.dt))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            if engine == "dem":
                from reference_dem.dem.engine import simulate
            else:
                from swirl_pymunk.engine import simulate
            traj = simulate(
                sc, cfg, periods=periods, sample_every=every, seed=0, fields=("vel", "spin"), progress=report
            )
        except SimulationError as exc:
            traj = exc
    row = {c: math.nan for c in LONG_COLUMNS}
    row.update(engine=engine, n=sc.n, periods=periods, dt=cfg.dt, git_rev=task["git_rev"], _table="long")
    if isinstance(traj, SimulationError):
        row.update(cls="unstable", reason=str(traj), wall_s=round(time.perf_counter() - t0, 1))
        return [row]
    from reference_dem.observables import overlap_series

    ov = overlap_series(traj)
    depth = np.maximum(ov["max_overlap_disk"], ov["max_overlap_wall"]) / sc.disk_radius
    ke = kinetic(traj)
    rel, _ = traj.dish_frame()
    rad = np.sqrt((rel**2).sum(-1)).max(1)
    per = np.floor((traj.t - traj.t[0]) / sc.period + 1e-9).astype(int)
    per = np.minimum(per, int(periods) - 1)
    series = []
    for p in np.unique(per):
        m = per == p
        series.append(
            {
                "engine": engine,
                "period": int(p),
                "ke_dish": float(ke[m].mean()),
                "max_overlap": float(depth[m].max()),
                "max_radius": float(rad[m].max()),
                "_table": "long_series",
            }
        )
    # The pack starts at rest in the dish and spins up over a few periods: compare thirds after that.
    ke_p = np.array([s["ke_dish"] for s in series if s["period"] >= min(LONG_SKIP, periods / 3)])
    third = max(1, len(ke_p) // 3)
    a, b = ke_p[:third], ke_p[-third:]
    ratio = b.mean() / a.mean()
    err = (
        ratio * math.sqrt((a.std(ddof=1) / a.mean()) ** 2 / len(a) + (b.std(ddof=1) / b.mean()) ** 2 / len(b))
        if third > 1
        else math.nan
    )
    drift = float(np.hypot(*(traj.dish_pos - np.asarray(sc.dish_position(traj.t))).T).max())
    half = len(depth) // 2
    skip = 2 * sc.period if periods > 4 else 0.0
    fe = f_obs(traj.after(traj.t[0] + skip))
    cls, reason = "accurate", ""
    if depth.max() > OVERLAP_UNSTABLE:
        cls, reason = "unstable", f"overlap {depth.max():.3g} r"
    elif rad.max() > sc.dish_radius:
        cls, reason = "unstable", "a disk outside the dish"
    elif math.isfinite(err) and ratio - 1 > max(3 * err, 0.1):
        cls, reason = "unstable", f"slow energy growth x{ratio:.3g} +- {err:.2g}"
    elif depth.max() > OVERLAP_INACCURATE:
        cls, reason = "inaccurate", f"overlap {depth.max():.3g} r"
    elif drift > 1e-6:
        cls, reason = "inaccurate", f"dish drift {drift:.3g} cm"
    row.update(
        cls=cls, reason=reason, max_overlap=float(depth.max()), overlap_first_half=float(depth[:half].max()),
        overlap_second_half=float(depth[half:].max()), ke_first_third=float(a.mean()), ke_last_third=float(b.mean()),
        ke_ratio=float(ratio), ke_ratio_err=float(err), max_radius=float(rad.max()), dish_drift=drift,
        f=fe.value, f_err=fe.err, wall_s=round(time.perf_counter() - t0, 1),
    )  # fmt: skip
    return [row] + series


def work_cost(task: dict, report) -> list[dict]:  # noqa: ANN001
    """Wall time of N = 37 at the default check_every against checks only at the (two) frames; best of 3."""
    engine = task["engine"]
    sc = Scene(n=task["n"])
    cfg = make_config(engine, "verlet", None, force=False)
    if engine == "dem":
        from reference_dem.dem.engine import simulate
    else:
        from swirl_pymunk.engine import simulate
    steps = round(task["periods"] * sc.period / cfg.dt)
    best = {}
    for k in range(3):
        for label, every in (("on", cfg.check_every), ("off", 10**9)):
            c = cfg.replace(check_every=every)
            t0 = time.process_time()
            simulate(sc, c, periods=task["periods"], sample_every=steps, seed=0, fields=())
            best[label] = min(best.get(label, math.inf), time.process_time() - t0)
        report((k + 1) / 3)
    return [{"engine": engine, "n": sc.n, "periods": task["periods"], "check_every": cfg.check_every,
             "wall_s_checks": best["on"], "wall_s_no_checks": best["off"],
             "overhead": best["on"] / best["off"] - 1.0, "repeats": 3, "git_rev": task["git_rev"],
             "_table": "cost"}]  # fmt: skip


WORKERS = {"dt": work_dt, "drive": work_drive, "hard": work_hard, "long": work_long, "cost": work_cost}


def run_task(task: dict, report) -> list[dict]:  # noqa: ANN001
    """Dispatch a task to its section's worker (picklable entry point for the process pool)."""
    return WORKERS[task["section"]](task, report)


# ---- limits ------------------------------------------------------------------------------------------


def spin_references(settings: dict) -> dict[str, dict[str, float]]:
    """Converged oblique-impact spins: DEM Gear-5 at t_c/dt = 400, pymunk at a quarter of its smallest dt."""
    out = {"dem": {}, "pymunk": {}}
    dt_p = min(settings["pymunk_dt"]) / 4
    for f in settings["stiffness"]:
        sc = Scene(n=1, stiffness=PAPER_Y * f)
        out["dem"][str(f)] = dem_impacts("gear5", PAPER_Y * f, sc.contact_time("wall") / 400)["spin"]
        out["pymunk"][str(f)] = pymunk_impacts(PAPER_Y * f, dt_p)["spin"]
    return out


def theory_limits(integrator: str, factor: float) -> dict[str, float]:
    """Theoretical dt limits [s] of one contact at stiffness PAPER_Y * factor (paper's other values)."""
    from reference_dem.dem.stability import dt_limit

    sc = Scene(n=2, stiffness=PAPER_Y * factor)
    rep = DemConfig(integrator=integrator).stability(sc)
    w0 = rep["contacts"]["disk"]["omega0"]
    return {
        "spring_2_over_w0": 2.0 / w0,
        "spring_undamped": dt_limit(integrator, w0, 0.0),
        "normal_damped_disk": rep["contacts"]["disk"]["dt_limit"],
        "normal_damped_wall": rep["contacts"]["wall"]["dt_limit"],
        "tangential_viscous": rep["tangential"]["dt_limit"],
        "guard": rep["dt_limit"],
        "contact_time": rep["contact_time"],
    }


def measured_limits(df) -> list[dict]:  # noqa: ANN001
    """Per (engine, integrator, stiffness): largest dt with every dt up to it stable / accurate."""
    rows = []
    for (engine, integ, f), g in df.groupby(["engine", "integrator", "stiffness_factor"], sort=True):
        g = g.sort_values("dt")
        dts, cls = g["dt"].to_numpy(float), g["cls"].to_numpy(str)
        bad = np.flatnonzero(cls == "unstable")
        stable_max = dts[bad[0] - 1] if bad.size and bad[0] > 0 else (math.nan if bad.size else dts[-1])
        unstable_min = dts[bad[0]] if bad.size else math.nan
        ok = np.flatnonzero(cls != "accurate")
        acc_max = dts[ok[0] - 1] if ok.size and ok[0] > 0 else (math.nan if ok.size else dts[-1])
        allowed = g[g["guard"] == "allowed"]["dt"]
        row = {
            "engine": engine,
            "integrator": integ,
            "stiffness_factor": f,
            "measured_stable_max": stable_max,
            "measured_unstable_min": unstable_min,
            "measured_accurate_max": acc_max,
            "guard_allows_max": float(allowed.max()) if len(allowed) else math.nan,
            "scanned_min": dts[0],
            "scanned_max": dts[-1],
        }
        if engine == "dem":
            row.update({f"theory_{k}": v for k, v in theory_limits(integ, f).items()})
        rows.append(row)
    return rows


# ---- plots and report --------------------------------------------------------------------------------


def plot_maps(out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd
    from matplotlib.patches import Patch

    made = []
    dtp = out / "dt.csv"
    if dtp.exists() and dtp.stat().st_size > 0:
        df = pd.read_csv(dtp)
        panels = [("dem", "verlet"), ("dem", "gear5"), ("pymunk", "pymunk")]
        panels = [p for p in panels if ((df.engine == p[0]) & (df.integrator == p[1])).any()]
        if panels:
            fig, axes = plt.subplots(1, len(panels), figsize=(5 * len(panels), 3.8), squeeze=False)
            for ax, (engine, integ) in zip(axes[0], panels, strict=True):
                g = df[(df.engine == engine) & (df.integrator == integ)]
                for cls, col in CLASS_COLOURS.items():
                    h = g[g.cls == cls]
                    if len(h):
                        ax.scatter(h.dt, h.stiffness_factor, c=col, marker="s", s=90, edgecolors="k", linewidths=0.4)
                refused = g[g.guard == "refused"]
                ax.scatter(refused.dt, refused.stiffness_factor, marker="x", c="k", s=30)
                if engine == "dem":
                    fs = np.geomspace(g.stiffness_factor.min(), g.stiffness_factor.max(), 30)
                    lim = [theory_limits(integ, f) for f in fs]
                    ax.plot([x["normal_damped_disk"] for x in lim], fs, "b--", label="normal (spring-dashpot) limit")
                    ax.plot([x["spring_2_over_w0"] for x in lim], fs, "b:", label="2/omega0")
                    if integ != "verlet":
                        ax.plot(
                            [x["spring_undamped"] for x in lim], fs, "c-.", label=f"undamped spring limit ({integ})"
                        )
                    ax.axvline(lim[0]["tangential_viscous"], color="m", ls="--", label="viscous tangential limit")
                else:
                    ax.axvline(pymunk_guard_limit(Scene()), color="k", ls="--", label="validate() limit")
                ax.set_xscale("log")
                ax.set_yscale("log")
                ax.set_xlabel("dt [s]")
                ax.set_ylabel("stiffness / paper's Y" + (" (pymunk: sets e)" if engine == "pymunk" else ""))
                ax.set_ylim(0.5, 3000)
                ax.set_title(f"{engine} {integ if engine == 'dem' else ''}".strip())
                ax.legend(fontsize=7, loc="upper right")
            handles = [Patch(color=c, label=k) for k, c in CLASS_COLOURS.items() if k != "refused"]
            handles.append(plt.Line2D([], [], marker="x", ls="", color="k", label="guard refuses"))
            fig.legend(handles=handles, loc="upper center", ncol=4, fontsize=8)
            fig.tight_layout(rect=(0, 0, 1, 0.9))
            fig.savefig(out / "map_dt.png", dpi=110)
            plt.close(fig)
            made.append(out / "map_dt.png")
    drp = out / "drive.csv"
    if drp.exists() and drp.stat().st_size > 0:
        df = pd.read_csv(drp)
        engines = sorted(df.engine.unique())
        if engines:
            fig, axes = plt.subplots(1, len(engines), figsize=(5 * len(engines), 3.8), squeeze=False)
            for ax, engine in zip(axes[0], engines, strict=True):
                g = df[df.engine == engine]
                for cls, col in CLASS_COLOURS.items():
                    h = g[g.cls == cls]
                    if len(h):
                        ax.scatter(
                            h.freq_factor, h.amp_factor, c=col, marker="s", s=110, edgecolors="k", linewidths=0.4,
                            label=cls,
                        )  # fmt: skip
                refused = g[g.guard == "refused"]
                ax.scatter(refused.freq_factor, refused.amp_factor, marker="x", c="k", s=30, label="guard refuses")
                for _, r in g.iterrows():
                    ax.annotate(
                        f"{r.peak_accel_g:.2g}g",
                        (r.freq_factor, r.amp_factor),
                        fontsize=5,
                        xytext=(0, 7),
                        textcoords="offset points",
                        ha="center",
                    )
                ax.set_xscale("log")
                ax.set_yscale("log")
                freqs, amps = sorted(g.freq_factor.unique()), sorted(g.amp_factor.unique())
                ax.set_xticks(freqs, [f"{f:g}" for f in freqs])
                ax.set_yticks(amps, [f"{a:g}" for a in amps])
                ax.minorticks_off()
                ax.set_xlim(freqs[0] / 1.6, freqs[-1] * 1.6)
                ax.set_ylim(amps[0] / 1.6, amps[-1] * 4)
                ax.set_xlabel("frequency / paper's 2.5 Hz")
                ax.set_ylabel("amplitude / paper's 1.27 cm")
                ax.set_title(f"{engine}: driving at the default dt = {g['dt'].iloc[0]:g} s")
                ax.legend(fontsize=6, loc="upper left", ncol=4)
            fig.tight_layout()
            fig.savefig(out / "map_drive.png", dpi=110)
            plt.close(fig)
            made.append(out / "map_drive.png")
    sp = out / "long_series.csv"
    if sp.exists() and sp.stat().st_size > 0:
        df = pd.read_csv(sp)
        if len(df):
            fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
            for engine, g in df.groupby("engine"):
                axes[0].plot(g.period + 1, g.ke_dish, label=engine, lw=0.8)
                axes[1].plot(g.period + 1, g.max_overlap, label=engine, lw=0.8)
            axes[0].set_ylabel("dish-frame kinetic energy [erg]")
            axes[1].set_ylabel("deepest overlap / r")
            axes[1].set_yscale("log")
            for ax in axes:
                ax.set_xscale("log")
                ax.set_xlabel("period (1 = the first, from rest)")
                ax.legend(fontsize=8)
            fig.tight_layout()
            fig.savefig(out / "long.png", dpi=110)
            plt.close(fig)
            made.append(out / "long.png")
    return made


# ---- command -----------------------------------------------------------------------------------------


def build_settings(args: argparse.Namespace) -> dict[str, Any]:
    preset = dict(PRESETS[args.preset])
    if args.long_dem is not None:
        preset["long_dem"] = args.long_dem
    if args.long_pymunk is not None:
        preset["long_pymunk"] = args.long_pymunk
    for name in ("long_dem", "long_pymunk"):
        v = preset[name]
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"--{name.replace('_', '-')} must be a finite number of periods > 0, got {v!r}")
    return {
        "study": "stress",
        "preset": args.preset,
        **preset,
        "thresholds": {
            "overlap_unstable": OVERLAP_UNSTABLE,
            "overlap_inaccurate": OVERLAP_INACCURATE,
            "accuracy": ACCURACY_THRESHOLD,
            "energy_growth": ENERGY_GROWTH,
        },
    }


def build_tasks(settings: dict, sections: list[str], done: dict[str, set], rev: str) -> list[dict]:
    tasks = []
    if "dt" in sections:
        spin_ref = spin_references(settings)
        for engine, integ in (("dem", "verlet"), ("dem", "gear5"), ("pymunk", "pymunk")):
            for dt in _dt_ladder(settings, engine, integ):
                keys = {(engine, integ, str(f), repr(float(dt))) for f in settings["stiffness"]}
                if keys <= done["dt"]:
                    continue
                tasks.append(
                    {
                        "section": "dt",
                        "engine": engine,
                        "integrator": integ,
                        "dt": float(dt),
                        "stiffness": settings["stiffness"],
                        "n_stab": settings["n_stab"],
                        "stab_s": settings["stab_s"],
                        "spin_ref": spin_ref[engine],
                        "git_rev": rev,
                        "weight": settings["stab_s"] / dt * (6 if engine == "dem" else 2),
                    }
                )
    if "drive" in sections:
        for engine in ("dem", "pymunk"):
            for ff in settings["freq"]:
                keys = {(engine, str(float(a)), str(float(ff))) for a in settings["amp"]}
                if keys <= done["drive"]:
                    continue
                dt = 5e-5 if engine == "dem" else 1e-3
                tasks.append(
                    {
                        "section": "drive",
                        "engine": engine,
                        "freq_factor": float(ff),
                        "amp": [float(a) for a in settings["amp"]],
                        "n_drive": settings["n_drive"],
                        "drive_periods": settings["drive_periods"],
                        "git_rev": rev,
                        "weight": settings["drive_periods"] * 0.4 / ff / dt * (5 if engine == "dem" else 10),
                    }
                )
    if "hard" in sections:
        for engine in ("dem", "pymunk"):
            for case in hard_cases(0):
                if (engine, case) not in done["hard"]:
                    tasks.append(
                        {
                            "section": "hard",
                            "engine": engine,
                            "case": case,
                            "git_rev": rev,
                            "weight": 2e4 if engine == "dem" else 2e3,
                        }
                    )
    if "cost" in sections:
        for engine in ("dem", "pymunk"):
            if (engine,) not in done["cost"]:
                p = settings.get("cost_periods", 2.0)
                tasks.append({"section": "cost", "engine": engine, "n": settings["long_n"], "periods": p,
                              "git_rev": rev, "weight": 1e4})  # fmt: skip
    if "long" in sections:
        for engine in ("dem", "pymunk"):
            if (engine,) not in done["long"]:
                p = settings["long_dem" if engine == "dem" else "long_pymunk"]
                tasks.append(
                    {
                        "section": "long",
                        "engine": engine,
                        "long_n": settings["long_n"],
                        "periods": p,
                        "git_rev": rev,
                        "weight": p * 0.4 / (5e-5 if engine == "dem" else 1e-3) * (1 if engine == "dem" else 6),
                    }
                )
    tasks.sort(key=lambda t: -t["weight"])
    return tasks


def open_tables(out: Path) -> dict[str, ResultTable]:
    return {name: ResultTable(out / f"{name}.csv", cols, key) for name, (cols, key) in TABLES.items()}


def write_limits(out: Path) -> None:
    import pandas as pd

    p = out / "dt.csv"
    df = pd.read_csv(p)
    if len(df):
        pd.DataFrame(measured_limits(df)).to_csv(out / "limits.csv", index=False)


def cmd_stress(args: argparse.Namespace) -> int:
    if args.report:
        Path(args.report).write_text(format_report(Path(args.out)))
        return 0
    if args.jobs < 1:
        raise ValueError(f"--jobs must be >= 1, got {args.jobs}")
    sections = list(SECTIONS) if not args.only else [s.strip() for s in args.only.split(",") if s.strip()]
    unknown = sorted(set(sections) - set(SECTIONS))
    if unknown:
        raise ValueError(f"--only: unknown section(s) {unknown}; choose from {list(SECTIONS)}")
    settings = build_settings(args)
    out = Path(args.out)
    check_settings(out, settings)
    tables = open_tables(out)
    done = {name: t.done() for name, t in tables.items()}
    with provenance(out, argv=args.argv, sections=sections) as entry:
        tasks = build_tasks(settings, sections, done, entry["git_rev"])
        print(f"stress study in {out}: {len(tasks)} tasks to do; jobs = {args.jobs}", file=sys.stderr)

        def on_done(task: dict, rows: list[dict]) -> None:
            for row in rows:
                row = dict(row)
                name = row.pop("_table")
                if tables[name].key_of(row) not in done[name]:
                    tables[name].append(row)
                    done[name].add(tables[name].key_of(row))

        run_tasks(tasks, run_task, on_done, jobs=args.jobs, weights=[t["weight"] for t in tasks], label="stress")
    write_limits(out)
    if not args.no_plots:
        plot_maps(out)
    print(format_summary(out), flush=True)
    return 0


def format_summary(out: Path) -> str:
    """Plain-text "safe up to" lines from limits.csv and the class counts per section."""
    import pandas as pd

    lines = []
    lp = out / "limits.csv"
    if lp.exists():
        lim = pd.read_csv(lp)
        for _, r in lim.iterrows():
            lines.append(
                f"{r.engine:6s} {r.integrator:7s} Y x {r.stiffness_factor:<4g} accurate up to "
                f"{r.measured_accurate_max:.3g} s, stable up to {r.measured_stable_max:.3g} s "
                f"(first unstable {r.measured_unstable_min:.3g} s); guard allows up to "
                f"{r.guard_allows_max:.3g} s"
            )
    for name in ("drive", "hard", "long"):
        p = out / f"{name}.csv"
        if p.exists() and p.stat().st_size > 0:
            df = pd.read_csv(p)
            if len(df):
                counts = df.groupby(["engine", "cls"]).size().to_dict()
                lines.append(f"{name}: " + ", ".join(f"{e}/{c}: {k}" for (e, c), k in sorted(counts.items())))
    return "\n".join(lines)


def register(sub: argparse._SubParsersAction, groups: dict[str, argparse._SubParsersAction]) -> None:
    p = sub.add_parser(
        "stress",
        help="stress test: dt, stiffness, driving and hard scenes classified accurate/inaccurate/unstable",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--preset",
        choices=sorted(PRESETS),
        default="default",
        help="default: the committed study (~10-15 min CPU); tiny: a seconds-long smoke test",
    )
    p.add_argument("--only", default=None, help=f"comma-separated sections (default all): {','.join(SECTIONS)}")
    p.add_argument("--out", default="studies/results/stress", help="output folder (default studies/results/stress)")
    p.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    p.add_argument(
        "--long-dem", type=float, default=None, help="periods of the long DEM run (preset: 30; the issue asks 1000)"
    )
    p.add_argument(
        "--long-pymunk",
        type=float,
        default=None,
        help="periods of the long pymunk run (preset: 1000; the issue asks 10^4)",
    )
    p.add_argument("--no-plots", action="store_true", help="skip the PNG maps")
    p.add_argument(
        "--report", default=None, metavar="FILE", help="only write the markdown summary of the tables in --out to FILE"
    )
    p.set_defaults(func=cmd_stress, argv=None)


def _g(x: float, unit: str = "") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return f"{x:.3g}{unit}"


def format_report(out: Path) -> str:
    """Markdown tables of a finished study in ``out``: safe-up-to, measured vs theory, drive, hard, long."""
    import pandas as pd

    lines: list[str] = []
    lp = out / "limits.csv"
    if lp.exists():
        lim = pd.read_csv(lp)
        lines += [
            "### Safe up to (dt ladder steps of sqrt 2; N = 37 dense pack + two-body impacts)",
            "",
            "| engine | integrator | stiffness | accurate (<= 2 %) up to | stable up to | first unstable | "
            "largest scanned dt the guard allows |",
            "|---|---|---|---|---|---|---|",
        ]
        for _, r in lim.iterrows():
            lines.append(
                f"| {r.engine} | {r.integrator} | Y x {r.stiffness_factor:g} | {_g(r.measured_accurate_max, ' s')} | "
                f"{_g(r.measured_stable_max, ' s')} | {_g(r.measured_unstable_min, ' s')} | "
                f"{_g(r.guard_allows_max, ' s')} |"
            )
        dem = lim[lim.engine == "dem"]
        if len(dem):
            lines += [
                "",
                "### Measured against theoretical limits (DEM; one isolated contact, from reference_dem/stability.py)",
                "",
                "| integrator | stiffness | t_c (disk) | 2/omega0 | spring limit (undamped) | spring-dashpot limit "
                "(disk) | viscous tangential limit | guard (binding) | measured stable / first unstable |",
                "|---|---|---|---|---|---|---|---|---|",
            ]
            for _, r in dem.iterrows():
                lines.append(
                    f"| {r.integrator} | Y x {r.stiffness_factor:g} | {_g(r.theory_contact_time, ' s')} | "
                    f"{_g(r.theory_spring_2_over_w0, ' s')} | {_g(r.theory_spring_undamped, ' s')} | "
                    f"{_g(r.theory_normal_damped_disk, ' s')} | {_g(r.theory_tangential_viscous, ' s')} | "
                    f"{_g(r.theory_guard, ' s')} | {_g(r.measured_stable_max)} / {_g(r.measured_unstable_min)} s |"
                )
    dp = out / "drive.csv"
    if dp.exists():
        df = pd.read_csv(dp)
        if len(df):
            lines += ["", "### Driving at the default dt (N = 37; class, deepest overlap / r; x = guard refuses)", ""]
            for engine, g in df.groupby("engine"):
                amps = sorted(g.amp_factor.unique())
                freqs = sorted(g.freq_factor.unique())
                lines += [f"**{engine}** (dt = {g['dt'].iloc[0]:g} s) rows: amplitude x, columns: frequency x", ""]
                lines.append("| A x \\ f x | " + " | ".join(f"{f:g}" for f in freqs) + " |")
                lines.append("|---" * (len(freqs) + 1) + "|")
                for a in amps:
                    cells = []
                    for f in freqs:
                        r = g[(g.amp_factor == a) & (g.freq_factor == f)]
                        if not len(r):
                            cells.append("")
                            continue
                        r = r.iloc[0]
                        mark = " x" if r.guard == "refused" else ""
                        cells.append(f"{r.cls[:4]} {_g(r.max_overlap)} ({r.peak_accel_g:.2g} g){mark}")
                    lines.append(f"| {a:g} | " + " | ".join(cells) + " |")
                lines.append("")
    hp = out / "hard.csv"
    if hp.exists():
        df = pd.read_csv(hp)
        if len(df):
            lines += ["### Hard scenes (default configs)", "", "| case | " + " | ".join(sorted(df.engine.unique()))
                      + " |", "|---" * (1 + df.engine.nunique()) + "|"]  # fmt: skip
            for case, g in df.groupby("case", sort=False):
                cells = []
                for engine in sorted(df.engine.unique()):
                    r = g[g.engine == engine]
                    if not len(r):
                        cells.append("")
                        continue
                    r = r.iloc[0]
                    why = f": {r.reason}" if isinstance(r.reason, str) and r.reason else ""
                    cells.append(f"{r.cls}{why} (overlap {_g(r.max_overlap)} r)")
                lines.append(f"| {case} ({g.detail.iloc[0]}) | " + " | ".join(cells) + " |")
    lp2 = out / "long.csv"
    if lp2.exists():
        df = pd.read_csv(lp2)
        if len(df):
            lines += [
                "",
                "### Long runs (N = 37, default settings)",
                "",
                "| engine | periods | dt | class | deepest overlap / r (1st half, 2nd half) | KE last/first third "
                "(after spin-up) | max radius of a centre [cm] | dish drift [cm] | f [rad/s] |",
                "|---|---|---|---|---|---|---|---|---|",
            ]
            for _, r in df.iterrows():
                why = f" ({r.reason})" if isinstance(r.reason, str) and r.reason else ""
                lines.append(
                    f"| {r.engine} | {r.periods:g} | {r['dt']:g} | {r.cls}{why} | {_g(r.max_overlap)} "
                    f"({_g(r.overlap_first_half)}, {_g(r.overlap_second_half)}) | {_g(r.ke_ratio)} +- "
                    f"{_g(r.ke_ratio_err)} | {_g(r.max_radius)} | {_g(r.dish_drift)} | {_g(r.f)} +- {_g(r.f_err)} |"
                )
    cp = out / "cost.csv"
    if cp.exists():
        df = pd.read_csv(cp)
        if len(df):
            lines += [
                "",
                "### Cost of the safety checks (N = 37, CPU time, best of 3)",
                "",
                "| engine | periods | check_every | with checks [s] | checks only at 2 frames [s] | overhead |",
                "|---|---|---|---|---|---|",
            ]
            for _, r in df.iterrows():
                lines.append(
                    f"| {r.engine} | {r.periods:g} | {r.check_every} | {r.wall_s_checks:.3g} | "
                    f"{r.wall_s_no_checks:.3g} | {100 * r.overhead:+.1f} % |"
                )
    return "\n".join(lines) + "\n"

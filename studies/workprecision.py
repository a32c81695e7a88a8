"""Work-precision of both engines: wall time against three kinds of error (issue 6). CGS units.

For every setting that trades cost for accuracy (reference: integrator x dt from t_c/100 up to the
stability limit; pymunk: dt, solver iterations, wall segments, spatial index) this module measures

* cost: seconds per simulated second of one system alone, N = 10 and N = 37, timed on one drive period
  from a settled start; median of ``repeats`` runs made in this process, one after the other. The cost
  axis is the process CPU time (single-threaded runs: the wall time on an idle core); the wall time is
  recorded next to it (``wall_n*``), since on the shared machine it mostly measures the other users;
* impact error: restitution (disk-disk, disk-wall), contact time (reference only) and outgoing spin of
  an oblique wall impact, relative to the closed forms;
* short-horizon error: RMS position difference [disk radii] after 1/20 of a drive period (HORIZON) from
  identical settled starts at N = 10 and 37, against the same engine at a much smaller dt; also after one
  full period (``period_rms_*``), where chaos has already saturated the difference at ~1 radius;
* observable error: f and Omega_L at N = 10, 20, 32, 37 (seed-averaged) against a converged longer run of
  the same engine, with the combined statistical error sigma so that noise is not read as error.

``swirl bench accuracy`` (studies/bench.py) runs it and writes studies/results/bench_accuracy*.
"""

from __future__ import annotations

import math
import statistics
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from reference_dem import DemConfig, Scene
from reference_dem import observables as obs
from reference_dem.dem import engine as dem_engine
from reference_dem.dem.impacts import head_on, oblique_wall
from swirl_pymunk import PymunkConfig
from swirl_pymunk import engine as pm_engine

#: pymunk's "straightforward" set-up of the issue (dt = 2.5e-4 s, 20 iterations, 96 segments, default index)
STRAIGHTFORWARD = PymunkConfig(dt=2.5e-4, iterations=20, wall_segments=96, spatial_index="bbtree")

TC = Scene().contact_time("disk")  # stiffest contact of the paper's parameters [s]

#: Short horizon [s]: 1/20 of a drive period. Position differences between two runs grow ~e-fold every
#: ~8-12 ms in the dense packs (measured: 4e-5 r at 0.025 T to 6e-2 r at 0.25 T for N = 37), so after one
#: full period every setting is saturated at ~1 disk radius (chaos, not accuracy); both are recorded.
HORIZON = Scene().period / 20

#: pymunk timing runs are this many periods long (a period is ~30 ms of CPU at N = 37)
PYMUNK_TIMING_PERIODS = 4


def snap(dt: float, horizon: float = HORIZON) -> float:
    """dt rounded so that the horizon (and so the period) is a whole number of steps: the compared
    positions are then at exactly the same time in every run."""
    return horizon / round(horizon / dt)


@dataclass(frozen=True)
class Setting:
    engine: str  # "dem" | "pymunk"
    family: str  # one line in the plots
    label: str  # unique within the engine
    config: Any
    default: bool = False

    def row(self) -> dict:
        c = self.config
        d = {"engine": self.engine, "family": self.family, "label": self.label, "is_default": self.default,
             "dt": c.dt}
        if self.engine == "dem":
            d.update(integrator=c.integrator, tc_over_dt=TC / c.dt)
        else:
            d.update(iterations=c.iterations, wall_segments=c.wall_segments, spatial_index=c.spatial_index)
        return d


def dem_settings(quick: bool = False) -> list[Setting]:
    """Verlet from t_c/100 to ~0.9 of its stability limit, Gear-5 from t_c/100 to its limit."""
    lim_v = DemConfig(integrator="verlet").stability(Scene())["dt_limit"]
    lim_g = DemConfig(integrator="gear5").stability(Scene())["dt_limit"]
    default = DemConfig()
    verlet = [TC / 100, TC / 50, TC / 35, 5e-5, 7.5e-5, 0.9 * lim_v]
    gear = [TC / 100, TC / 70, 0.99 * lim_g]
    if quick:
        verlet, gear = [5e-5, 0.9 * lim_v], [0.99 * lim_g]
    out = []
    for dt in verlet:
        cfg = default.replace(integrator="verlet", dt=snap(float(dt)))
        out.append(Setting("dem", "verlet", f"verlet dt={dt:.3g}", cfg, cfg == default))
    for dt in gear:
        cfg = default.replace(integrator="gear5", dt=snap(float(dt)))
        out.append(Setting("dem", "gear5", f"gear5 dt={dt:.3g}", cfg, cfg == default))
    return out


def pymunk_settings(quick: bool = False) -> list[Setting]:
    d = PymunkConfig()
    out = []
    # up to the engine's refusal limit (validate(): deep-overlap guard, dt <= ~1.02e-3 s at the paper's scene)
    dts = [1e-3, 7.5e-4, 5e-4, 2.5e-4] if not quick else [d.dt]
    for dt in dts:
        cfg = d.replace(dt=snap(dt))
        out.append(Setting("pymunk", f"dt (it={d.iterations})", f"dt={dt:g}", cfg, cfg == d))
    if not quick:
        for it in (5, 20, 40):
            out.append(Setting("pymunk", f"iterations (dt={d.dt:g})", f"iterations={it}", d.replace(iterations=it)))
        for m in (48, 192):
            out.append(Setting("pymunk", "wall segments", f"segments={m}", d.replace(wall_segments=m)))
        out.append(Setting("pymunk", "spatial index", "index=hash", d.replace(spatial_index="hash")))
        out.append(Setting("pymunk", "dt (it=20)", "dt=0.0005 it=20", d.replace(dt=5e-4, iterations=20)))
    out.append(Setting("pymunk", "straightforward", "straightforward", STRAIGHTFORWARD))
    return out


def _unique(settings: list[Setting]) -> list[Setting]:
    seen, out = set(), []
    for s in settings:
        if (s.engine, s.config) not in seen:
            seen.add((s.engine, s.config))
            out.append(s)
    return out


# ---- impact level -------------------------------------------------------------------------------------
def dem_impact_errors(cfg: DemConfig, phases=(0.05, 0.2, 0.37, 0.5, 0.71, 0.95)) -> dict:
    """Max over contact-onset phases of the relative errors against the closed forms."""
    sc = Scene()
    out = {}
    for kind in ("disk", "wall"):
        res = [head_on(kind, cfg.integrator, sc.contact_time(kind) / cfg.dt, phase=p) for p in phases]
        out[f"e_{kind}"] = max(r["e_rel_err"] for r in res)
        out[f"tc_{kind}"] = max(r["tc_rel_err"] for r in res)
    # Oblique wall impact in the rolling regime (slip/v_n = 0.5): the disk leaves rolling, with
    # v_t1 = v_t0 / (1 + k) and spin v_t1 / r (dem_impacts.oblique_wall; clipped normal force).
    wall_sc = Scene(n=1, amplitude=0.0, dish_radius=1e4, mu_disk=0.0, mu_wall=0.5)
    tc_w = wall_sc.contact_time("wall")
    vn, slip = 10.0, 5.0
    r = oblique_wall(cfg.integrator, vn, slip, tc_over_dt=tc_w / cfg.dt, scene=wall_sc)
    k = wall_sc.inertia_factor
    vt1 = -slip / (1.0 + k)  # along t = (0, -1): v_t0 = -slip
    spin_exact = vt1 / wall_sc.disk_radius
    out["spin_wall"] = abs(r["dspin"] - spin_exact) / abs(spin_exact)
    return out


def _pm_still(n: int) -> Scene:
    return Scene(n=n, amplitude=0.0)


def pymunk_impact_errors(cfg: PymunkConfig) -> dict:
    """Head-on disk-disk, head-on wall strike at a ring vertex (faceting), oblique Coulomb wall strike."""
    out = {}
    sc = _pm_still(2)
    v0 = 15.0
    init = {"pos": np.array([[-1.0, 0.3], [1.0, 0.3]]), "vel": np.array([[v0, 0.0], [-v0, 0.0]])}
    tr = pm_engine.simulate(sc, cfg, periods=0.25, seed=0, initial=init, sample_every=10, fields=("vel",))
    v = tr.vel[-1]
    out["e_disk"] = abs((v[1, 0] - v[0, 0]) / (2 * v0) - sc.restitution_disk) / sc.restitution_disk
    sc1 = _pm_still(1)
    # radial strike half-way between a vertex and a segment middle: faceting tilts the normal
    phi = 0.5 * math.pi / cfg.wall_segments
    u = np.array([math.cos(phi), math.sin(phi)])
    init = {"pos": 2.0 * u[None, :], "vel": v0 * u[None, :]}
    tr = pm_engine.simulate(sc1, cfg, periods=0.5, seed=0, initial=init, sample_every=10, fields=("vel",))
    vv = tr.vel[-1, 0]
    radial, tangential = vv @ u, vv[1] * u[0] - vv[0] * u[1]
    out["e_wall"] = abs(-radial / v0 - sc1.restitution_wall) / sc1.restitution_wall
    out["wall_kick"] = abs(tangential) / v0
    # oblique strike on a straight wall (sliding throughout): spin = -mu (1+e) v_n m r / I
    scene = Scene(n=1)
    space = pm_engine.new_space(scene, cfg)
    mat = pm_engine.materials(scene)
    r_s = cfg.wall_thickness / 2
    verts = [(x, -r_s) for x in (-200.0, -100.0, 0.0, 100.0, 200.0)]
    pm_engine.add_wall(space, space.static_body, verts, r_s, mat, closed=False)
    r, vt, vn = scene.disk_radius, 20.0, 5.0
    body = pm_engine.add_disk(space, scene, mat, (0.0, r + 0.2), (vt, -vn))
    for _ in range(int(round(0.2 / cfg.dt))):
        space.step(cfg.dt)
    spin_exact = -scene.mu_wall * (1 + scene.restitution_wall) * vn * scene.mass * r / scene.inertia
    out["spin_wall"] = abs(body.angular_velocity - spin_exact) / abs(spin_exact)
    return out


def impact_errors(s: Setting) -> dict:
    return dem_impact_errors(s.config) if s.engine == "dem" else pymunk_impact_errors(s.config)


# ---- short horizon and timing -------------------------------------------------------------------------
def settled_start(engine: str, n: int, seed: int = 0, settle: float = 3.0) -> dict:
    """Lab-frame state at an integer number of periods (the dish phase of t = 0) after ``settle`` periods."""
    sc = Scene(n=n)
    if engine == "dem":
        tr = dem_engine.simulate(sc, DemConfig(), periods=1.0, settle=max(settle - 1.0, 0.0), seed=seed)
    else:
        tr = pm_engine.simulate(sc, PymunkConfig(), periods=1.0, settle=max(settle - 1.0, 0.0), seed=seed)
    assert abs(tr.t[-1] / sc.period - round(tr.t[-1] / sc.period)) < 1e-9
    return {"pos": tr.pos[-1].copy(), "vel": tr.vel[-1].copy(), "angle": tr.angle[-1].copy(),
            "spin": tr.spin[-1].copy()}


def one_period(engine: str, n: int, cfg, start: dict, periods: float = 1.0,
               horizon: float = HORIZON) -> tuple[np.ndarray, float, float, np.ndarray]:
    """Final positions [cm] after ``periods`` from ``start``, the wall time [s] and the process CPU time [s]
    of the run (single-threaded: on a shared machine the CPU time is the wall time the run would take on an
    idle core), and the positions at t = ``horizon`` (a frame every horizon)."""
    sc = Scene(n=n)
    sim = dem_engine.simulate if engine == "dem" else pm_engine.simulate
    every = max(1, round(min(horizon, periods * sc.period) / cfg.dt))
    # pymunk: a period takes only ~30 ms, too short to time on a shared machine; run PYMUNK_TIMING_PERIODS
    # periods (cost per simulated second is unchanged) and read the one-period frame.
    run = periods * (PYMUNK_TIMING_PERIODS if engine == "pymunk" and periods >= 1 else 1)
    c0, t0 = time.process_time(), time.perf_counter()
    tr = sim(sc, cfg, periods=run, settle=0.0, seed=0, initial=start, fields=(), sample_every=every)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    k_end = int(np.argmin(np.abs(tr.t - periods * sc.period)))
    return tr.pos[k_end].copy(), wall / (run / periods), cpu / (run / periods), tr.pos[min(1, len(tr.pos) - 1)].copy()


def reference_config(engine: str):
    """The 'much smaller dt' of the short-horizon reference: t_c/200 Gear-5; pymunk dt = 3.125e-5, 40 it."""
    if engine == "dem":
        return DemConfig(integrator="gear5", dt=snap(TC / 200))
    return PymunkConfig(dt=snap(3.125e-5), iterations=40)


@dataclass
class ShortHorizon:
    engine: str
    ns: tuple[int, ...] = (10, 37)
    periods: float = 1.0
    starts: dict = field(default_factory=dict)
    refs: dict = field(default_factory=dict)

    def prepare(self, settle: float = 3.0) -> None:
        for n in self.ns:
            self.starts[n] = settled_start(self.engine, n, settle=settle)
            self.refs[n] = one_period(self.engine, n, reference_config(self.engine), self.starts[n],
                                      self.periods)

    def measure(self, s: Setting, repeats: int) -> dict:
        out = {}
        r = Scene().disk_radius
        sim_s = self.periods * Scene().period
        reps = repeats if self.engine == "dem" else 2 * repeats + 1  # pymunk runs are short: more repeats
        for n in self.ns:
            walls, cpus = [], []
            if self.engine == "pymunk":
                one_period(self.engine, n, s.config, self.starts[n], 0.25)  # warm-up, not timed
            for _ in range(reps):
                pos, wall, cpu, pos_h = one_period(self.engine, n, s.config, self.starts[n], self.periods)
                walls.append(wall)
                cpus.append(cpu)
            d = pos_h - self.refs[n][3]
            out[f"short_rms_n{n}"] = float(np.sqrt((d * d).sum(1).mean()) / r)
            d = pos - self.refs[n][0]
            out[f"period_rms_n{n}"] = float(np.sqrt((d * d).sum(1).mean()) / r)
            out[f"cost_n{n}"] = statistics.median(cpus) / sim_s
            out[f"cost_n{n}_min"] = min(cpus) / sim_s
            out[f"cost_n{n}_max"] = max(cpus) / sim_s
            out[f"wall_n{n}"] = statistics.median(walls) / sim_s
            out[f"wall_n{n}_min"] = min(walls) / sim_s
            out[f"wall_n{n}_max"] = max(walls) / sim_s
        return out


# ---- observables --------------------------------------------------------------------------------------
def observable_job(args: tuple) -> list[dict]:
    """One task: engine, config dict, ns, seeds, settle, periods -> per (n, seed) f and Omega_L."""
    engine, label, cfg_dict, ns, seeds, settle, periods = args
    rows = []
    t0 = time.perf_counter()
    if engine == "dem":
        cfg = DemConfig.from_dict(cfg_dict)
        scenes = [Scene(n=n) for n in ns for _ in seeds]
        sl = [s for _ in ns for s in seeds]
        try:
            trajs = dem_engine.simulate(scenes, cfg, periods=periods, settle=settle, seed=sl, fields=("vel",))
            status = "ok"
        except Exception as exc:  # a failed setting is a result
            trajs, status = [None] * len(scenes), f"{type(exc).__name__}: {exc}"[:160]
        items = list(zip(scenes, sl, trajs, strict=True))
    else:
        cfg = PymunkConfig.from_dict(cfg_dict)
        items = []
        for n in ns:
            for s in seeds:
                try:
                    tr = pm_engine.simulate(Scene(n=n), cfg, periods=periods, settle=settle, seed=s, fields=("vel",))
                except Exception as exc:  # noqa: BLE001
                    tr = f"{type(exc).__name__}: {exc}"[:160]
                items.append((Scene(n=n), s, tr))
        status = "ok"
    wall = time.perf_counter() - t0
    for sc, seed, tr in items:
        row = {"engine": engine, "label": label, "n": sc.n, "seed": seed, "settle": settle, "periods": periods,
               "task_wall_s": wall}
        if tr is None or isinstance(tr, str):
            row.update(status=status if tr is None else tr, f=math.nan, f_err=math.nan, omega_l=math.nan,
                       omega_l_err=math.nan)
        else:
            fe, oe = obs.f(tr), obs.omega_l(tr)
            row.update(status="ok", f=fe.value, f_err=fe.err, omega_l=oe.value, omega_l_err=oe.err)
        rows.append(row)
    return rows


def combine_seeds(raw: pd.DataFrame) -> pd.DataFrame:
    """Per (engine, label, n): seed mean; error = max(block errors combined, seed scatter / sqrt k)."""
    rows = []
    for (engine, label, n), g in raw.groupby(["engine", "label", "n"], sort=False):
        good = g[g.status == "ok"]
        k = len(good)
        row = {"engine": engine, "label": label, "n": n, "seeds": k, "failed": len(g) - k}
        for q in ("f", "omega_l"):
            if k == 0:
                row[q], row[q + "_err"] = math.nan, math.nan
                continue
            block = math.sqrt((good[q + "_err"] ** 2).sum()) / k
            scatter = good[q].std(ddof=1) / math.sqrt(k) if k > 1 else 0.0
            row[q], row[q + "_err"] = good[q].mean(), max(block, scatter)
        rows.append(row)
    return pd.DataFrame(rows)


def observable_errors(comb: pd.DataFrame, ref_label: str) -> pd.DataFrame:
    """|Delta| against the reference row per engine and n, sigma combined, and e_eff = max(|Delta|, 2 sigma)."""
    out = []
    for engine, g in comb.groupby("engine", sort=False):
        ref = g[g.label == ref_label].set_index("n")
        for r in g[g.label != ref_label].itertuples():
            if r.n not in ref.index:
                continue
            row = {"engine": engine, "label": r.label, "n": r.n}
            for q in ("f", "omega_l"):
                d = getattr(r, q) - ref.loc[r.n, q]
                sig = math.hypot(getattr(r, q + "_err"), ref.loc[r.n, q + "_err"])
                row.update({f"{q}": getattr(r, q), f"{q}_err": getattr(r, q + "_err"),
                            f"{q}_ref": ref.loc[r.n, q], f"{q}_ref_err": ref.loc[r.n, q + "_err"],
                            f"d_{q}": abs(d), f"sigma_{q}": sig, f"within_{q}": bool(abs(d) <= 2 * sig),
                            f"eff_{q}": max(abs(d), 2 * sig) if math.isfinite(d) else math.inf})
            out.append(row)
    return pd.DataFrame(out)


# ---- Pareto -------------------------------------------------------------------------------------------
def pareto_mask(cost: np.ndarray, err: np.ndarray) -> np.ndarray:
    """True for the non-dominated points (no other point is at most as costly and at most as wrong, and
    strictly better in one). Non-finite errors are never on the front."""
    cost, err = np.asarray(cost, float), np.asarray(err, float)
    ok = np.isfinite(cost) & np.isfinite(err)
    mask = np.zeros(len(cost), bool)
    for i in np.flatnonzero(ok):
        dom = ok & (cost <= cost[i]) & (err <= err[i]) & ((cost < cost[i]) | (err < err[i]))
        mask[i] = not dom.any()
    return mask


def pareto_distance(cost: np.ndarray, err: np.ndarray, i: int) -> float:
    """How far point ``i`` is from the front as a cost factor: the smallest c >= 1 such that the point with
    its cost divided by c is not dominated (1 = on the front). Equals cost_i / (cost of the cheapest
    front point at most as wrong as i)."""
    cost, err = np.asarray(cost, float), np.asarray(err, float)
    if not (math.isfinite(cost[i]) and math.isfinite(err[i])):
        return math.inf
    better = np.isfinite(err) & (err <= err[i])
    return float(cost[i] / cost[better].min())

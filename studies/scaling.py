"""Cost against scene size for both engines, and the numpy engine's batched throughput (issue 6). CGS units.

* paper dish (R = 4.5 cm), N = 1...42: wall time per step and per simulated second of one system alone,
  reference (default DemConfig) and pymunk (default and the "straightforward" set-up);
* larger dishes at the packing fraction of N = 32 in the paper's dish (phi = 32 (r/R)^2 = 0.59),
  N up to 2000 (``place_disks`` uses a lattice there): cost per step, and the fitted exponent of
  cost ~ N^b (b near 1 = the pair culling works);
* reference batched ensembles: system-steps per second against batch size B (systems cycling through
  N = 1..42), and the N = 1..42 ensemble's microseconds per system-step (studies/bench_dem.speed).

Medians of repeats in one process; the timings are process CPU time (single-threaded: the wall time on
an idle core), with the wall time alongside (``wall_us_per_step``), since the machine is shared.
``swirl bench scaling`` (studies/bench.py) runs it.
"""

from __future__ import annotations

import math
import statistics
import time

import numpy as np
import pandas as pd

from reference_dem import DemConfig, Scene, initial_state
from reference_dem.dem import engine as dem_engine
from swirl_pymunk import PymunkConfig
from swirl_pymunk import engine as pm_engine

from .workprecision import STRAIGHTFORWARD

PAPER_NS = (1, 2, 5, 10, 15, 20, 26, 32, 37, 42)
BIG_NS = (42, 100, 300, 1000, 2000)
PHI = 32 * (Scene().disk_radius / Scene().dish_radius) ** 2


def big_scene(n: int, phi: float = PHI) -> Scene:
    r = Scene().disk_radius
    return Scene(n=n, dish_radius=r * math.sqrt(n / phi))


def _time_run(engine: str, scenes, cfg, steps: int, settle_steps: int, repeats: int, seed=0) -> list[float]:
    """Wall seconds per step of ``steps`` steps after ``settle_steps`` (the settling is timed apart and
    subtracted: two runs per repeat would double the cost, so settle + measure is timed as one run and
    the settle part measured once)."""
    dt = cfg.dt
    period = (scenes[0] if isinstance(scenes, list) else scenes).period
    out, walls = [], []
    sim = dem_engine.simulate if engine == "dem" else pm_engine.simulate
    # place once, outside the timing (FIRE relaxation / lattice placement is a one-off cost)
    if isinstance(scenes, list):
        seeds = seed if isinstance(seed, list) else [seed] * len(scenes)
        init = [dict(zip(("pos", "vel"), initial_state(s, k), strict=True)) for s, k in zip(scenes, seeds, strict=True)]
    else:
        init = dict(zip(("pos", "vel"), initial_state(scenes, seed), strict=True))
    if engine == "pymunk":
        sim(scenes, cfg, periods=min(10, steps) * dt / period, initial=init, fields=())  # warm-up
    for _rep in range(repeats):
        c0, t0 = time.process_time(), time.perf_counter()
        sim(scenes, cfg, periods=steps * dt / period, settle=settle_steps * dt / period, initial=init, fields=())
        out.append((time.process_time() - c0) / (steps + settle_steps))
        walls.append((time.perf_counter() - t0) / (steps + settle_steps))
    _time_run.last_wall = walls
    return out


def per_step(engine: str, scene: Scene, cfg, sim_seconds: float, repeats: int) -> dict:
    steps = max(50, int(round(sim_seconds / cfg.dt)))
    ts = _time_run(engine, scene, cfg, steps, 0, repeats)
    med = statistics.median(ts)
    walls = _time_run.last_wall
    return {"us_per_step": med * 1e6, "us_min": min(ts) * 1e6, "us_max": max(ts) * 1e6,
            "s_per_sim_s": med / cfg.dt, "wall_us_per_step": statistics.median(walls) * 1e6,
            "steps": steps, "repeats": repeats}


def paper_dish(repeats: int = 3, ns=PAPER_NS, sim_seconds: float = 0.2) -> pd.DataFrame:
    rows = []
    cases = [("dem", "default", DemConfig()), ("pymunk", "default", PymunkConfig()),
             ("pymunk", "straightforward", STRAIGHTFORWARD)]
    for n in ns:
        for engine, label, cfg in cases:
            r = per_step(engine, Scene(n=n), cfg, sim_seconds, repeats)
            rows.append({"dish": "paper", "engine": engine, "config": label, "n": n, "dish_radius": 4.5,
                         "dt": cfg.dt, **r})
    return pd.DataFrame(rows)


def big_dishes(repeats: int = 3, ns=BIG_NS, sim_seconds: float = 0.02) -> pd.DataFrame:
    rows = []
    for n in ns:
        sc = big_scene(n)
        for engine, label, cfg in (("dem", "default", DemConfig()), ("pymunk", "default", PymunkConfig())):
            r = per_step(engine, sc, cfg, max(sim_seconds, 60 * cfg.dt), repeats)
            rows.append({"dish": f"phi={PHI:.3f}", "engine": engine, "config": label, "n": n,
                         "dish_radius": sc.dish_radius, "dt": cfg.dt, **r})
    return pd.DataFrame(rows)


def exponent(df: pd.DataFrame, engine: str, n_min: int = 100) -> float:
    g = df[(df.engine == engine) & (df.n >= n_min)]
    return float(np.polyfit(np.log(g.n), np.log(g.us_per_step), 1)[0])


def batched(batch_sizes=(1, 2, 4, 8, 16, 42, 84, 168), repeats: int = 3, steps: int = 1000) -> pd.DataFrame:
    """System-steps/s of the reference engine for B systems whose N cycle through a fixed shuffle of 1..42."""
    order = np.random.default_rng(0).permutation(np.arange(1, 43))
    cfg = DemConfig()
    rows = []
    for b in batch_sizes:
        ns = [int(order[k % 42]) for k in range(b)] if b != 42 else list(range(1, 43))
        scenes = [Scene(n=n) for n in ns]
        ts = _time_run("dem", scenes, cfg, steps, 0, repeats, seed=list(range(b)))
        med = statistics.median(ts)
        wall = statistics.median(_time_run.last_wall)
        rows.append({"batch": b, "mean_n": float(np.mean(ns)), "disks": int(sum(ns)),
                     "us_per_step": med * 1e6, "us_per_system_step": med / b * 1e6,
                     "us_per_disk_step": med / sum(ns) * 1e6, "system_steps_per_s": b / med,
                     "us_min": min(ts) * 1e6, "us_max": max(ts) * 1e6, "wall_us_per_step": wall * 1e6,
                     "steps": steps, "repeats": repeats})
    return pd.DataFrame(rows)

"""How f at N = 26 and 37 moves with MuJoCo's floor stiffness and damping (issue 31, item 2). CGS units.

The floor contact's normal law was the disk-wall contact's until ``MujocoConfig.floor_stiffness`` and
``floor_damping`` made it a setting (defaults: k_f = Y = 8e6 dyn/cm and the wall's fitted damping, 882 1/s at
dt = 3e-4 s). This scan runs the committed floor study's set-up (studies/results/mujoco_floor: solid spheres,
``Scene(inertia_factor=0.4)``, dt = 3e-4 s, 10 + 15 periods, crystal placement per seed) at N = 26 and 37,
mu_floor 0.5 and 0.1, seeds 0 and 1, one factor at a time around the default: the damping x 0.3 and x 3 and
the stiffness x 0.1, x 0.3 and x 2 (x 0.1 added in a second pass: from there down a lone sphere rests without
chatter, docs/engines.md; x 3 is past the stability guard at this dt, sqrt(3 Y / m) dt = 1.14 > 1; x 2 is the
disk-disk contact's K0, the guard's own bound). Each setting's floor restitution (the fit's phase-averaged
probe) and resting penetration are in its rows.

Run (resumes row by row; Ctrl-C keeps the finished rows): ``python -m studies.mujoco_floor_sensitivity run``;
summarise into table.md and summary.csv: ``python -m studies.mujoco_floor_sensitivity``. How often the spheres
touch the floor per setting (airborne.csv; seed 0, 1.5 periods after 3): ``... airborne``. Output in
studies/results/mujoco_floor_sensitivity/ (runs.csv, provenance.json with the command and git revision).
"""

from __future__ import annotations

import json
import math
import sys
import time

import numpy as np
import pandas as pd

from reference_dem.atomic import save_csv
from studies.bench.common import RESULTS, table
from studies.table import git_revision

OUT = RESULTS / "mujoco_floor_sensitivity"
N, MU_FLOORS, SEEDS = (26, 37), (0.5, 0.1), (0, 1)
#: As the committed floor study (studies/mujoco_floor.py: DT, SETTLE, PERIODS).
DT, SETTLE, PERIODS = 3.0e-4, 10, 15
#: (setting, stiffness factor, damping factor) around the default floor contact.
SETTINGS = (("default", 1.0, 1.0), ("damping x0.3", 1.0, 0.3), ("damping x3", 1.0, 3.0),
            ("stiffness x0.3", 0.3, 1.0), ("stiffness x2", 2.0, 1.0), ("stiffness x0.1", 0.1, 1.0))
KEY = ["setting", "mu_floor", "n", "seed"]


def config(mu_floor: float, k_factor: float, b_factor: float):
    """The MujocoConfig of a setting: the default floor (None, None) at factors 1, else the scaled values."""
    from reference_dem import Scene
    from swirl_mujoco import MujocoConfig
    from swirl_mujoco.contact import contact_params

    base = MujocoConfig(dt=DT, floor=True, mu_floor=mu_floor)
    if k_factor == 1.0 and b_factor == 1.0:
        return base
    k0, b0 = contact_params(Scene(n=1, inertia_factor=0.4), base)["floor"]
    kw = {}
    if k_factor != 1.0:
        kw["floor_stiffness"] = k_factor * Scene().stiffness
    if b_factor != 1.0:
        kw["floor_damping"] = b_factor * b0
    return MujocoConfig(dt=DT, floor=True, mu_floor=mu_floor, **kw)


def _row(name: str, k_factor: float, b_factor: float, mu: float, n: int, seed: int) -> dict:
    from reference_dem import Scene, observables
    from swirl_mujoco import simulate
    from swirl_mujoco.contact import contact_params, floor_restitution, resting_penetration

    scene = Scene(n=n, inertia_factor=0.4)
    cfg = config(mu, k_factor, b_factor)
    k0, b0 = contact_params(scene, cfg)["floor"]
    t0 = time.process_time()
    tr = simulate(scene, cfg, periods=PERIODS, settle=SETTLE, seed=seed, fields=("vel",))
    est = observables.f(tr)
    return {"setting": name, "mu_floor": mu, "n": n, "seed": seed, "stiffness_factor": k_factor,
            "damping_factor": b_factor, "floor_stiffness": k0 * scene.mass, "floor_damping": b0,
            "e_floor": floor_restitution(scene, cfg)[0], "resting_penetration": resting_penetration(scene, cfg),
            "f": est.value, "f_err": est.err, "cpu_s": time.process_time() - t0, "engine": "mujoco",
            "config": json.dumps(cfg.to_dict(), sort_keys=True), "git_rev": git_revision()}


def run() -> int:
    """Run every missing row, each saved as it finishes (the whole file, atomically)."""
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / "runs.csv"
    done = pd.read_csv(path) if path.exists() else pd.DataFrame(columns=KEY)
    have = set(map(tuple, done[KEY].astype(str).values.tolist()))
    prov = OUT / "provenance.json"
    runs = json.loads(prov.read_text()) if prov.exists() else []
    runs.append({"command": "python -m studies.mujoco_floor_sensitivity run", "git_rev": git_revision(),
                 "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                 "settings": {"n": list(N), "mu_floor": list(MU_FLOORS), "seeds": list(SEEDS), "dt": DT,
                              "settle": SETTLE, "periods": PERIODS, "scene": {"inertia_factor": 0.4},
                              "grid": [list(s) for s in SETTINGS]}})
    prov.write_text(json.dumps(runs, indent=1) + "\n")
    for mu in MU_FLOORS:
        for n in N:
            for name, kf, bf in SETTINGS:
                for seed in SEEDS:
                    if tuple(map(str, (name, mu, n, seed))) in have:
                        continue
                    row = _row(name, kf, bf, mu, n, seed)
                    print({k: row[k] for k in ("setting", "mu_floor", "n", "seed", "f", "f_err", "cpu_s")}, flush=True)
                    done = pd.DataFrame([row]) if done.empty else pd.concat([done, pd.DataFrame([row])],
                                                                          ignore_index=True)
                    save_csv(done, path, index=False)
    return 0


#: The floor-contact sample: seed 0, after AIR_SETTLE periods, AIR_SAMPLES samples AIR_EVERY steps apart.
AIR_SETTLE, AIR_SAMPLES, AIR_EVERY = 3, 400, 5


def floor_contact_sample(scene, cfg) -> dict:
    """How often MuJoCo's spheres touch the floor in ``scene`` run with ``cfg`` (a floor MujocoConfig): from the
    crystal placement of seed 0, after AIR_SETTLE periods, AIR_SAMPLES samples AIR_EVERY steps apart, the fraction
    of sphere-samples without a floor contact and the centre's height above touching [cm] (mean, 99th percentile,
    max)."""
    from reference_dem.placement import initial_state
    from swirl_mujoco.engine import MujocoSystem

    system = MujocoSystem(scene, cfg)
    system.set(*initial_state(scene, 0))
    system.step(round(AIR_SETTLE * scene.period / cfg.dt))
    floor = system.model.geom("floor").id
    air, height = [], []
    for _ in range(AIR_SAMPLES):
        system.step(AIR_EVERY)
        geoms = np.asarray(system.data.contact.geom[: system.data.ncon]).reshape(-1, 2)
        touching = geoms[(geoms == floor).any(axis=1)].max(axis=1)  # the sphere's geom of each floor contact
        air.append(1.0 - len(set(system.model.geom_bodyid[touching].tolist())) / scene.n)
        height.append(system.disks()[0][:, 2] - scene.disk_radius)
    h = np.array(height)
    return {"airborne_fraction": float(np.mean(air)), "mean_height": float(h.mean()),
            "height_p99": float(np.quantile(h, 0.99)), "max_height": float(h.max())}


def _airborne(name: str, k_factor: float, b_factor: float, mu: float, n: int) -> dict:
    from reference_dem import Scene

    sample = floor_contact_sample(Scene(n=n, inertia_factor=0.4), config(mu, k_factor, b_factor))
    return {"setting": name, "mu_floor": mu, "n": n, "seed": 0, **sample, "git_rev": git_revision()}


def airborne() -> int:
    """Write airborne.csv: per setting, the fraction of sphere-samples without a floor contact and the centre's
    height above touching [cm] (mean, 99th percentile, max), one seed, periods AIR_SETTLE..AIR_SETTLE + 1.5."""
    rows = []
    for mu in MU_FLOORS:
        for n in N:
            for name, kf, bf in SETTINGS:
                rows.append(_airborne(name, kf, bf, mu, n))
                print(rows[-1], flush=True)
    save_csv(pd.DataFrame(rows), OUT / "airborne.csv", index=False)
    return 0


def summary(runs: pd.DataFrame) -> pd.DataFrame:
    """Per (mu_floor, N, setting): the seed mean of f, half the seed difference (the seed spread), the change
    from the default's mean and that change per factor e (d f / d ln factor) [rad/s]."""
    g = runs.groupby(["mu_floor", "n", "setting"], sort=False)
    out = g.agg(stiffness_factor=("stiffness_factor", "first"), damping_factor=("damping_factor", "first"),
                floor_stiffness=("floor_stiffness", "first"), floor_damping=("floor_damping", "first"),
                e_floor=("e_floor", "first"), f=("f", "mean"), seed_spread=("f", lambda f: f.std(ddof=1)),
                f_err=("f_err", lambda e: math.sqrt((e**2).mean())), seeds=("seed", "nunique")).reset_index()
    base = out[out.setting == "default"].set_index(["mu_floor", "n"]).f
    out["df"] = out.f - [base[(m, n)] for m, n in zip(out.mu_floor, out.n, strict=True)]
    factor = np.where(out.stiffness_factor != 1.0, out.stiffness_factor, out.damping_factor)
    with np.errstate(divide="ignore", invalid="ignore"):
        out["df_per_ln_factor"] = np.where(factor != 1.0, out.df / np.log(factor), np.nan)
    return out


def study_spread() -> pd.DataFrame:
    """The committed floor study's default rows at N = 26, 37 (4 seeds, the same runs: its seeds 0 and 1 are this
    scan's default rows to the last digit): their seed mean and standard deviation per (mu_floor, N) [rad/s]."""
    out = []
    for mu in MU_FLOORS:
        runs = pd.read_csv(RESULTS / "mujoco_floor" / f"mu{mu:g}" / "runs.csv")
        runs = runs[runs.n.isin(N) & (runs.status == "ok")]
        for n, g in runs.groupby("n"):
            out.append({"mu_floor": mu, "n": n, "f_study": g.f.mean(), "spread_study": g.f.std(ddof=1),
                        "seeds_study": g.seed.nunique()})
    return pd.DataFrame(out)


def report() -> int:
    path = OUT / "runs.csv"
    if not path.exists():
        print(f"no rows in {path}: run python -m studies.mujoco_floor_sensitivity run", file=sys.stderr)
        return 1
    s = summary(pd.read_csv(path)).merge(study_spread(), on=["mu_floor", "n"], how="left")
    s["df_over_spread"] = s.df / s.spread_study
    # The error of a seed mean as the project's curves take it (studies.engines.mujoco_scan._curve):
    # max(seed spread, rms block error) / sqrt(seeds), the spread the larger of this setting's 2 seeds and the
    # study's 4; df's error adds the default's in quadrature.
    s["err"] = np.maximum(np.fmax(s.seed_spread, s.spread_study), s.f_err) / np.sqrt(s.seeds)
    base_err = s[s.setting == "default"].set_index(["mu_floor", "n"]).err
    s["df_err"] = np.hypot(s.err, [base_err[(m, n)] for m, n in zip(s.mu_floor, s.n, strict=True)])
    s.loc[s.setting == "default", "df_err"] = np.nan
    s["z"] = s.df / s.df_err
    air = OUT / "airborne.csv"
    if air.exists():
        s = s.merge(pd.read_csv(air)[["setting", "mu_floor", "n", "airborne_fraction"]],
                    on=["setting", "mu_floor", "n"], how="left")
    save_csv(s, OUT / "summary.csv", index=False)
    cols = ["mu_floor", "n", "setting", "floor_stiffness", "floor_damping", "e_floor", "f", "seed_spread", "f_err",
            "df", "df_err", "z", "df_per_ln_factor", "spread_study", "df_over_spread", "seeds"]
    cols += ["airborne_fraction"] if "airborne_fraction" in s else []
    text = ("# MuJoCo floor: f at N = 26 and 37 against the floor contact's stiffness and damping\n\n"
            f"Command: `python -m studies.mujoco_floor_sensitivity run` (then without `run`); git revisions in "
            f"provenance.json and runs.csv. Solid spheres (I = 2/5 m r^2), dt = {DT:g} s, {SETTLE} + {PERIODS} "
            f"periods, seeds {list(SEEDS)}, crystal placement. f, its seed spread (standard deviation of the "
            "seeds), the rms block error f_err, df = f - f(default) and df per e-fold of the factor [rad/s]; "
            "floor_stiffness [dyn/cm], floor_damping [1/s], e_floor the floor's phase-averaged restitution; "
            "spread_study: the seed standard deviation of the committed floor study's default rows (4 seeds, "
            "studies/results/mujoco_floor/), df_over_spread = df / spread_study; df_err: the error of df "
            "(each mean's max(seed spread, rms f_err) / sqrt(seeds), in quadrature), z = df / df_err; "
            "airborne_fraction: sphere-samples "
            "without a floor contact (airborne.csv: seed 0, 1.5 periods after 3).\n\n"
            + table(s[cols], digits=3) + "\n\n"
            "The stiffness x0.1 rows and airborne.csv say git_rev 7c9391a274b8-dirty: the tree differed from "
            "7c9391a only in this report's df_err and z columns (committed next); the engine code was 7c9391a's. "
            "What the table says: docs/engines.md (MuJoCo, the floor contact).\n")
    (OUT / "table.md").write_text(text)
    print(text)
    return 0


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv == ["run"]:
        return run()
    if argv == ["airborne"]:
        return airborne()
    if argv:
        print("usage: python -m studies.mujoco_floor_sensitivity [run | airborne]", file=sys.stderr)
        return 2
    return report()


if __name__ == "__main__":
    raise SystemExit(main())

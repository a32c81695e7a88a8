"""Shared helpers of the tests of the soft engines' full floor grid (``studies/results/floor_full/``): its README
(tests/docs/test_docs_floor_full.py) and its section of docs/results/floor.md and the floor claims of
docs/results/beyond.md and README.md (tests/docs/test_docs_floor_full_page.py). Every number is recomputed from
the committed tables: runs.csv, summary.csv (itself recomputed from runs.csv by test_docs_floor_full.py), n1.csv,
provenance.json, and the reduced pass's (``studies/results/floor/``) where the two are compared."""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pandas as pd

from reference_dem import Scene
from studies.floor_boundary import sign_boundary
from studies.floor_plane import plane_table
from tests.docs.floor_page import ci, listing, pm

__all__ = ["ci", "last"]  # re-exported for the page's tests
from tests.docs.readme_tables import RESULTS, csv, num

FOLDER = RESULTS / "floor_full"
README = FOLDER / "README.md"
LAWS = ("dem", "dem-spring")
#: The grid's floor frictions and rolling resistances (studies.floor_grid), as the folder ran them.
MUS = (0.0, 0.05, 0.1, 0.2, 0.5)
ROLLS = (0.0, 0.002, 0.01)
#: The columns a run's physics decides (wall_s, git_rev, the physics column's code part and the contact_model
#: label are the run's own or its code's words).
PHYSICS = ("status", "f", "f_err", "omega_l", "omega_l_err", "omega_wall", "omega_wall_err", "D", "D_err",
           "phase_lag", "phase_lag_err", "com_radius", "max_overlap", "contacts_per_disk", "block_s", "measured_s",
           "periods", "settle", "dt", "steps", "start")
#: Where the loose pack's f dips at mu_floor = 0.1 (between the plateau near N = 10 and the hump at N = 21-23).
DIP = (12, 19)
HUMP = (20, 25)


def readme_text() -> str:
    """The folder's README, whitespace-normalised."""
    return " ".join(README.read_text().split())


@cache
def full_summary() -> pd.DataFrame:
    """summary.csv of the full grid with each row's verdict (studies.floor_plane), indexed by (engine, mu_floor,
    mu_roll); cached: read it, do not change it."""
    return plane_table([FOLDER]).set_index(["engine", "mu_floor", "mu_roll"]).sort_index()


@cache
def runs() -> pd.DataFrame:
    """runs.csv of the full grid (cached: read it, do not change it)."""
    return csv("floor_full/runs.csv")


def seed_mean_f(engine: str, mu: float, roll: float) -> pd.Series:
    """The seed mean of f per N of one placement cell [rad/s], indexed by N (N > 1)."""
    r = runs()
    g = r[(r.engine == engine) & (r.mu_floor == mu) & (r.mu_roll == roll) & (r.start == "crystal") & (r.n > 1)]
    return g.groupby("n").f.mean()


def last(r: pd.Series) -> str:
    """The last + to - crossing [95 % interval] of a summary row."""
    return f"{r['N_c_last']:.1f} [{r['ci_last_low']:.1f}, {r['ci_last_high']:.1f}]"


def rng(values, spec: str = ".1f") -> str:  # noqa: ANN001
    """"a–b" from the smallest to the largest, in the README's minus sign."""
    v = [float(x) for x in values]
    lo, hi = num(min(v), spec), num(max(v), spec)
    return lo if lo == hi else f"{lo} to {hi}" if min(v) < 0 or "+" in spec else f"{lo}–{hi}"


def table_row(engine: str, mu: float, roll: float) -> str:
    """The README's row of one (cell, engine)."""
    r = full_summary().loc[(engine, mu, roll)]
    first = ci(r) if np.isfinite(r["N_c"]) else "none"
    return (f"| {mu:g} | {roll:g} | `{engine}` | {first} | {last(r)} | {int(r['sign_changes'])} | {pm(r, 10)} | "
            f"{pm(r, 26)} | {pm(r, 37)} | {r['verdict']} |")


def readme_rows() -> list[str]:
    return [table_row(e, mu, roll) for mu in MUS for roll in ROLLS if not (roll and mu == 0) for e in LAWS]


def grid() -> dict:
    """What ran: the run counts, the N, the seeds, the run length, the code and the command."""
    import json

    r = runs()
    prov = json.loads((FOLDER / "provenance.json").read_text())
    assert len(prov) == 1  # one invocation made every row
    p = prov[0]
    placed, locked = r[r.start == "crystal"], r[r.start == "locked"]
    pairs = placed.groupby(["mu_floor", "mu_roll"]).ngroups
    assert (r.status == "ok").all() and sorted(placed.n.unique()) == list(range(1, 43))
    assert set(locked.n) == {1} and set(r.seed) == {0, 1, 2, 3} and set(r.engine) == set(LAWS)
    assert len(placed) == pairs * 42 * 4 * 2 and len(locked) == pairs * 4 * 2 == len(r) - len(placed)
    assert set(r.periods) == {20.0} and set(r.settle) == {10.0} and set(r.dt) == {5e-5}
    assert set(r.git_rev) == {p["git_rev"]} and p["runs"] == len(r) == p["finished_runs"]
    # the laws and the floor the README names, as every row's config records them
    cfg = pd.DataFrame([json.loads(c) for c in r.config]).assign(engine=r.engine.values)
    assert set(cfg.backend) == {"numba"} and set(cfg.floor) == {True}
    assert set(cfg.floor_stiffness) == {8e6} and set(cfg.floor_damping_ratio) == {0.9}
    assert set(cfg[cfg.engine == "dem"].tangential) == {"viscous"}
    assert set(cfg[cfg.engine == "dem-spring"].tangential) == {"spring"} and set(cfg.tangential_coulomb) == {"total"}
    assert set(cfg.tangential_stiffness_ratio) == set(cfg.roll_stiffness_ratio) == {2 / 7}
    assert set(cfg.roll_damping_ratio) == {0.5}
    rolled = r.mu_roll.to_numpy() > 0
    assert set(cfg[rolled].floor_rolling) == {"sds"} and set(cfg[~rolled].floor_rolling) == {"none"}
    codes = {c.split(";")[0].removeprefix("code=") for c in r.physics}
    assert codes == set(p["physics"].values())
    # the locked start is one run repeated per seed (reference_dem.starts: no random draw)
    rep = locked.groupby(["cell", "engine"])[["f", "omega_wall", "com_radius", "phase_lag"]].nunique()
    assert (rep.fillna(1) <= 1).all().all()
    return {"runs": len(r), "pairs": pairs, "placed": len(placed), "locked": len(locked), "rev": p["git_rev"][:7],
            "code": ", ".join(sorted(codes)), "wall": f"{p['wall_s']:.0f}", "min": f"{p['wall_s'] / 60:.0f}",
            "started": p["started"], "command": p["command"]}


def shared() -> dict:
    """The runs the full grid shares with the reduced pass (same cell, engine, N and seed): the same rows."""
    red = csv("floor/runs.csv").query("engine in @LAWS")
    m = red.merge(runs(), on=["cell", "engine", "n", "seed"], suffixes=("_r", "_f"))
    same = np.logical_and.reduce([(m[f"{c}_r"] == m[f"{c}_f"]) | (m[f"{c}_r"].isna() & m[f"{c}_f"].isna())
                                  for c in PHYSICS])
    codes = sorted({c.split(";")[0].removeprefix("code=") for c in m.physics_r})
    on_grid = red[red.cell.isin(set(runs().cell))]
    assert len(on_grid) == len(m)  # every reduced row on a cell of this grid is one of this grid's runs
    return {"shared": len(m), "same": int(same.sum()), "rcodes": listing(codes)}


def compare() -> dict:
    """The full grid against the reduced pass, (cell, engine) by (cell, engine) where both ran."""
    red = csv("floor/summary.csv").query("engine in @LAWS")
    m = red.merge(csv("floor_full/summary.csv"), on=["cell", "engine"], suffixes=("_r", "_f"))
    z = {n: ((m[f"f_{n}_f"] - m[f"f_{n}_r"]) / np.hypot(m[f"f_{n}_err_f"], m[f"f_{n}_err_r"])).abs().max()
         for n in (10, 26, 37)}
    overlap = (m.ci_low_f <= m.ci_high_r) & (m.ci_low_r <= m.ci_high_f)
    assert overlap.all()  # "N_c's 95 % intervals overlap in every pair"
    vr = plane_table([RESULTS / "floor"]).query("engine in @LAWS").set_index(["cell", "engine"]).verdict
    vf = plane_table([FOLDER]).set_index(["cell", "engine"]).verdict
    changed = [(c, e) for c, e in vr.index if (c, e) in vf.index and vr[(c, e)] != vf[(c, e)]]
    assert changed == [("mu0.2", "dem-spring")], changed  # the one verdict the page says moved
    full = csv("floor_full/summary.csv")
    rp, fp = (t.set_index(["cell", "engine"]).loc[("mu0.2", "dem-spring")] for t in (red, full))
    none = m[m.N_c_r.isna()]  # the reduced pass's "none: f <= 0 from N = 10": the full grid crosses below 10
    assert len(none) and (none.n_min_r == 10).all() and (none.N_c_f < 15).all()
    at01 = {e: (red.set_index(["cell", "engine"]).loc[("mu0.1", e)],
                csv("floor_full/summary.csv").set_index(["cell", "engine"]).loc[("mu0.1", e)]) for e in LAWS}
    for r, f in at01.values():  # the reduced pass's N_c at 0.1 is within this grid's last crossing's interval
        assert f.ci_last_low <= r.N_c <= f.ci_last_high and r.ci_low > 30
    fv = full.set_index(["cell", "engine"]).loc[("mu0.2", "dem")]
    assert fp.f_26 - fv.f_26 > 0 and fp.f_26 + 2 * fp.f_26_err < 0  # towards MuJoCo, still counter-rotating
    return {"v26_f": pm(fv, 26), "pshift_f": f"{fp.f_26 - fv.f_26:.2f}",
            "r01": listing([ci(r) for r, _ in at01.values()]), "f01": listing([last(f) for _, f in at01.values()]),
            "pairs": len(m), **{f"z{n}": f"{math.ceil(v * 10) / 10:.1f}" for n, v in z.items()},
            "v_r": vr[("mu0.2", "dem-spring")], "v_f": vf[("mu0.2", "dem-spring")], "p26_r": pm(rp, 26),
            "p26_f": pm(fp, 26), "nnone": len(none), "none_nc": rng(none.N_c_f)}


def low() -> dict:
    """mu_floor <= 0.05: one reversal near 32 in every cell."""
    t = full_summary()
    out = {}
    for e, k in zip(LAWS, ("d", "p"), strict=True):
        out[f"{k}nc0"] = ci(t.loc[(e, 0.0, 0.0)])
        out[f"{k}26_0"] = pm(t.loc[(e, 0.0, 0.0)], 26)
        out[f"{k}37_0"] = pm(t.loc[(e, 0.0, 0.0)], 37)
        out[f"{k}nc005"] = listing([ci(t.loc[(e, 0.05, r)]) for r in ROLLS])
        out[f"{k}26_005"] = listing([pm(t.loc[(e, 0.05, r)], 26) for r in ROLLS])
    cells = t[t.index.get_level_values("mu_floor") <= 0.05]
    assert (cells.verdict == "experiment").all() and (cells.boot_no_crossing == 0).all()
    # one crossing below N = 39 (the N = 40 pack and the full dish, f(42) ~ 0, add the others listed)
    for c, (_, r) in zip(cells.crossings, cells.iterrows(), strict=True):
        at = [float(x[2:]) for x in c.split(";")]
        assert abs(at[0] - r.N_c) < 0.01 and all(x >= 39 for x in at[1:]), c
    out["ncells"] = len(cells)
    out["nclo"], out["nchi"] = f"{cells.N_c.min():.1f}", f"{cells.N_c.max():.1f}"
    out["cilo"], out["cihi"] = f"{cells.ci_low.min():.1f}", f"{cells.ci_high.max():.1f}"
    c005 = t[t.index.get_level_values("mu_floor") == 0.05]
    out["lo005"], out["hi005"] = f"{c005.N_c.min():.1f}", f"{c005.N_c.max():.1f}"
    out["cl005"], out["ch005"] = f"{c005.ci_low.min():.1f}", f"{c005.ci_high.max():.1f}"
    return out


def dip() -> dict:
    """mu_floor = 0.1: the signs at 26 and 37 hold and the last crossing lies near 31, but the loose pack's f dips
    to near zero at N = 12-19, so the first crossing is ill-defined."""
    t = full_summary()
    c = t[t.index.get_level_values("mu_floor") == 0.1]
    assert (c.verdict == "experiment").all() and (c.f_26 - 2 * c.f_26_err > 0).all()
    lows, humps, at = [], [], []
    for (e, mu, roll) in c.index:
        f = seed_mean_f(e, mu, roll)
        d = f.loc[DIP[0]:DIP[1]]
        lows.append(d.min())
        at.append(int(d.idxmin()))
        humps.append(f.loc[HUMP[0]:HUMP[1]].max())
        assert f.loc[10] > d.min() and f.loc[HUMP[0]:HUMP[1]].max() > f.loc[26]  # a dip, then a hump, then 26
    p = c.xs("dem-spring", level="engine")
    assert all(seed_mean_f("dem-spring", 0.1, r).loc[DIP[0]:DIP[1]].min() < 0 for r in ROLLS)  # "below it"
    assert (p.N_c < 20).all() and (p.sign_changes == 3).all()  # the spring law's seed mean crosses in the dip
    assert ((c.N_c_last > 30) & (c.N_c_last < 32)).all()  # "a reversal just below 32"
    d = c.xs("dem", level="engine")
    assert (d.sign_changes == 1).all() and (d.ci_low < 20).all()  # the viscous law's interval reaches into it
    return {"dlo": rng(lows, "+.2f"), "dat": f"{min(at)}–{max(at)}", "hump": rng(humps, "+.2f"),
            "f26": rng(c.f_26, "+.2f"), "f37": rng(c.f_37, "+.2f"), "pnc": rng(p.N_c),
            "cilo": rng(c.ci_low), "citop": rng(c.ci_high), "near": f"{math.ceil(max(lows) * 10) / 10:.1f}",
            "last": rng(c.N_c_last), "dnc": rng(d.N_c), "dci": rng(d.ci_low),
            "pneg": listing([f"{num(seed_mean_f('dem-spring', 0.1, r).loc[DIP[0]:DIP[1]].min(), '+.2f')}"
                             for r in ROLLS])}


def high() -> dict:
    """mu_floor = 0.2 and 0.5: N = 26 counter-rotates in every cell, with either law and every mu_roll."""
    t = full_summary()
    out = {}
    for mu, k in ((0.2, "02"), (0.5, "05")):
        c = t[t.index.get_level_values("mu_floor") == mu]
        assert (c.verdict == "counter at 26").all()
        out |= {f"f26_{k}": rng(c.f_26, "+.2f"), f"nc_{k}": rng(c.N_c), f"sc_{k}": rng(c.sign_changes, ".0f"),
                f"last_{k}": rng(c.N_c_last)}
    return out


def rolling() -> dict:
    """Rolling resistance moves little: the verdict of every mu_floor is the same at every mu_roll, and f(26)
    moves by at most a few tenths of a rad/s."""
    t = full_summary()
    moves = []
    for e in LAWS:
        for mu in MUS[1:]:
            v = {t.loc[(e, mu, r)].verdict for r in ROLLS}
            assert len(v) == 1, (e, mu, v)
            moves += [abs(t.loc[(e, mu, r)].f_26 - t.loc[(e, mu, 0.0)].f_26) for r in ROLLS[1:]]
    c005 = t[t.index.get_level_values("mu_floor") == 0.05]
    return {"df26": f"{math.ceil(max(moves) * 100) / 100:.2f}", "dnc005": f"{c005.N_c.max() - c005.N_c.min():.1f}"}


def boundary() -> dict:
    """Where f(26) changes sign along mu_floor (no rolling resistance), the full grid's cells against the reduced
    pass's fine ones (studies.floor_boundary), and at every mu_roll the bracketing cells."""
    out = {}
    for e, k in zip(LAWS, ("d", "p"), strict=True):
        for name, folder in (("f", "floor_full"), ("r", "floor")):
            b = sign_boundary(csv(f"{folder}/summary.csv"), e)
            out[f"{k}{name}"] = f"{b['mu_c']:.3f} [{b['ci_low']:.3f}, {b['ci_high']:.3f}]"
            out[f"{k}{name}c"] = f"{b['mu_c']:.3f}"
            if name == "f":
                assert (b["below"], b["above"]) == (0.1, 0.2)
                full = b
            else:
                assert b["ci_low"] <= full["mu_c"] <= b["ci_high"]  # the full grid's lies in the fine steps' interval
        for r in ROLLS[1:]:
            b = sign_boundary(csv("floor_full/summary.csv"), e, mu_roll=r)
            assert (b["below"], b["above"]) == (0.1, 0.2)
    return out


def lone() -> dict:
    """N = 1 (n1.csv, runs.csv): the placement start against the start locked to the drive."""
    r = runs().query("n == 1")
    scene = Scene(n=1)
    wall = scene.dish_radius - scene.disk_radius
    n1 = csv("floor_full/n1.csv")
    assert len(n1) == len(r.groupby(["mu_floor", "mu_roll", "engine", "start"]))
    lk = r[r.start == "locked"]
    assert (abs(lk.com_radius - wall) < 0.001).all()
    pl = r[r.start == "crystal"]
    fr = pl[pl.mu_floor == 0.0]
    assert (abs(fr.com_radius - wall) < 0.001).all() and (abs(fr.omega_wall - scene.omega) < 0.25).all()
    at0 = int((fr.phase_lag.abs() < 0.1).sum())
    atpi = int((fr.phase_lag.abs() > 3.0).sum())
    assert at0 + atpi == len(fr)
    roll = pl[(pl.mu_floor >= 0.1) & (pl.mu_roll < 0.01)]
    assert (abs(roll.com_radius - wall) < 0.001).all() and (roll.phase_lag.abs() > 2.9).all()
    sticky = pl[(pl.mu_floor >= 0.1) & (pl.mu_roll == 0.01)]
    assert (sticky.phase_lag.abs() > 2.9).all()
    mid = pl[(pl.mu_floor == 0.05)]
    opp = int((mid.phase_lag.abs() > np.pi / 2).sum())
    return {"omega": f"{scene.omega:.2f}", "llo": f"{lk.omega_wall.min():.2f}", "lhi": f"{lk.omega_wall.max():.2f}",
            "llag": f"{lk.phase_lag.abs().max():.2f}", "w0": rng(fr.omega_wall, ".2f"), "at0": at0, "atpi": atpi,
            "n0": len(fr),
            **{f"w{k}": rng(roll[roll.mu_roll == x].omega_wall, ".2f") for k, x in (("r0", 0.0), ("r2", 0.002))},
            "rlag": f"{np.pi - roll.phase_lag.abs().min():.2f}", "ws": rng(sticky.omega_wall, ".2f"),
            "sgap": f"{math.ceil((wall - sticky.com_radius).max() * 100) / 100:.2f}",
            "soff": int((wall - sticky.com_radius > 0.01).sum()), "ns": len(sticky),
            "wm": rng(mid.omega_wall, ".2f"), "opp": opp, "nm": len(mid)}


def dense() -> dict:
    """The crossings above N = 39 (``dem-spring`` at mu_floor 0 and 0.05): the dense packs near a full dish, the
    seed mean of f within a few hundredths of a rad/s of zero there."""
    t = full_summary()
    late = [k for k, r in t.iterrows() if any(float(x[2:]) > 39 for x in str(r.crossings).split(";"))]
    assert late == [("dem-spring", 0.0, 0.0), ("dem-spring", 0.05, 0.0), ("dem-spring", 0.05, 0.002)], late
    p0 = seed_mean_f(*late[0])
    f42 = [seed_mean_f(*k).loc[42] for k in late[1:]]
    assert abs(p0.loc[40]) < 0.05 and all(abs(x) < 0.01 for x in f42)
    for k in t.index:  # "whose f lies above both neighbours'"
        f = seed_mean_f(*k)
        assert f.loc[40] > max(f.loc[39], f.loc[41]), k
    return {"cells": len(t), "p39": num(p0.loc[39], "+.2f"), "p40": num(p0.loc[40], "+.2f"),
            "p41": num(p0.loc[41], "+.2f"),
            "p42": rng(f42, "+.4f")}


def check() -> dict:
    """The same-physics check (code_check/): each rerun row and the committed row of its cell, engine, N, seed."""
    new = csv("floor_full/code_check/runs.csv")
    old = csv("floor_full/runs.csv").merge(new[["cell", "engine", "n", "seed"]], on=["cell", "engine", "n", "seed"])
    assert len(old) == len(new) >= 4
    m = new.merge(old, on=["cell", "engine", "n", "seed"], suffixes=("_new", "_old"))
    cells = sorted(set(m.cell))
    assert any("roll" in c for c in cells) and any(c.startswith("mu0.") for c in cells)  # rolling, floor friction
    rev = set(new.git_rev)
    diff = {c: float((m[f"{c}_new"] - m[f"{c}_old"]).abs().max()) for c in ("f", "D", "max_overlap", "omega_wall")}
    # every column but the run's own (wall_s, git_rev) and the physics column's code part
    cols = [c for c in new.columns if c not in ("cell", "engine", "n", "seed", "wall_s", "git_rev", "physics")]
    assert set(PHYSICS) <= set(cols) and {"config", "contact_model"} <= set(cols)
    equal = np.logical_and.reduce([(m[f"{c}_new"] == m[f"{c}_old"]) | (m[f"{c}_new"].isna() & m[f"{c}_old"].isna())
                                   for c in cols]
                                  + [m.physics_new.str.split(";").str[1] == m.physics_old.str.split(";").str[1]])
    same = bool(equal.all())
    return {"same": same, "rows": int((~equal).sum()), **{f"d{c}": f"{v:.2g}" for c, v in diff.items()},
            "nrun": len(m), "cells": ", ".join(f"`{c}`" for c in cells),
            "ns": ", ".join(str(n) for n in sorted(set(m.n))), "rev": ", ".join(sorted(rev)),
            "newcode": ", ".join(sorted({c.split(";")[0].removeprefix("code=") for c in new.physics})),
            "oldcode": ", ".join(sorted({c.split(";")[0].removeprefix("code=") for c in m.physics_old})),
            "f": num(m.set_index(["cell", "engine", "n"]).f_new.loc[("mu0.05_roll0.01", "dem", 26)], "+.6f")}

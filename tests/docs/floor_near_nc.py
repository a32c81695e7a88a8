"""Helpers of the tests of studies/results/floor_near_nc (MuJoCo's and Bullet's floor cells at 4 seeds, N dense near
the crossings) and of its section of docs/results/floor.md: the folder's tables, the rows it shares with the
reduced pass (floor/, floor_bullet_ring/), and the numbers its README and the page quote."""

from __future__ import annotations

import json

import pandas as pd

from studies.floor_boundary import sign_boundary
from tests.docs.floor_page import BULLET, listing, pm, sci
from tests.docs.readme_tables import RESULTS, csv, num

FOLDER = "floor_near_nc"
README = RESULTS / FOLDER / "README.md"
ENGINES = ("mujoco", "bullet")
#: Where each engine's reduced-pass rows are (Bullet's: every cell on one code, tests/docs/floor_page.py).
REDUCED = {"mujoco": "floor", "bullet": BULLET}
#: [rad] the round-off allowed in phase_lag between two machines (PHYSICS).
PHASE_TOL = 1e-12
#: The columns a run's physics decides (not wall_s, git_rev, physics, config: the code moved, the config text
#: gained MuJoCo's condim key; the README says so), compared as written; phase_lag, a circular mean whose last
#: digits follow the machine's round-off (tests/docs/test_docs_hops_check.py saw the same), to within PHASE_TOL.
PHYSICS = ["status", "f", "f_err", "omega_l", "omega_l_err", "omega_wall", "omega_wall_err", "D", "D_err",
           "com_radius", "max_overlap", "contacts_per_disk", "block_s", "measured_s", "periods",
           "settle", "dt", "steps", "contact_model", "start"]


def readme_text() -> str:
    return " ".join(README.read_text().split())


def runs() -> pd.DataFrame:
    return csv(f"{FOLDER}/runs.csv")


def summary() -> pd.DataFrame:
    return csv(f"{FOLDER}/summary.csv")


def row(engine: str, mu: float) -> pd.Series:
    """The folder's summary row of ``engine`` at mu_floor ``mu`` (no rolling resistance)."""
    s = summary()
    return s[(s.engine == engine) & (s.mu_floor == mu) & (s.mu_roll == 0)].iloc[0]


def mus(engine: str) -> list[float]:
    s = summary()
    return sorted(s[s.engine == engine].mu_floor)


def fmt_mus(values: list[float]) -> str:
    return listing([f"{m:g}" for m in values])


def grid() -> dict:
    r, prov = runs(), json.loads((RESULTS / FOLDER / "provenance.json").read_text())
    ns = sorted(r.n.unique())
    assert (r.status == "ok").all() and set(r.start) == {"crystal"}
    per = r.groupby(["cell", "engine", "n"]).seed.nunique()
    assert (per == 4).all()
    return {"runs": len(r), "ns": ", ".join(str(n) for n in ns), "nn": len(ns), "m_mus": fmt_mus(mus("mujoco")),
            "b_mus": fmt_mus(mus("bullet")), "invocations": len(prov), "rev": prov[0]["git_rev"][:7],
            "revs": len({p["git_rev"] for p in prov}),
            "wall": round(sum(p.get("wall_s", 0) for p in prov) / 60),
            "m_code": _codes("mujoco"), "b_code": _codes("bullet")}


def _codes(engine: str) -> str:
    r = runs()
    codes = sorted({p.split(";")[0].removeprefix("code=") for p in r[r.engine == engine].physics})
    return listing(codes) if len(codes) > 1 else codes[0]


def shared() -> dict:
    """The rows this folder shares (cell, engine, N, seed) with the reduced pass, and how many are its rows in
    every column a run's physics decides, to the last digit."""
    out = {}
    for engine, folder in REDUCED.items():
        new = runs().query("engine == @engine")
        old = csv(f"{folder}/runs.csv").query("engine == @engine and start == 'crystal'")
        m = new.merge(old, on=["cell", "engine", "n", "seed"], suffixes=("", "_old"))
        same = pd.Series(True, index=m.index)
        for c in PHYSICS:
            same &= (m[c].astype(str) == m[f"{c}_old"].astype(str))
        lag = (m.phase_lag - m.phase_lag_old).abs()
        # the config column: the same fields and values, but MuJoCo's condim key (null), which the older of the
        # reduced pass's rows lack (README)
        cfg = [(json.loads(a), json.loads(b)) for a, b in zip(m.config, m.config_old, strict=True)]
        assert all(a.pop("condim", None) is None and b.pop("condim", None) is None and a == b for a, b in cfg)
        k = engine[0]
        out |= {f"{k}_shared": len(m), f"{k}_same": int((same & (lag < PHASE_TOL)).sum()), f"{k}_folder": folder,
                f"{k}_lagoff": int((lag != 0).sum()), f"{k}_lagmax": sci(lag.max()) if lag.max() else "0",
                f"{k}_cells": fmt_mus(sorted(m.mu_floor.unique())),
                f"{k}_ns": ", ".join(str(n) for n in sorted(m.n.unique())), f"{k}_seeds": _seeds(m)}
    return out


def _seeds(m: pd.DataFrame) -> str:
    """The seeds of the shared rows: "seeds 0 and 1", and where a (mu_floor, N) has more, which."""
    per = m.groupby(["mu_floor", "n"]).seed.apply(lambda s: tuple(sorted(s)))
    assert set(per) <= {(0, 1), (0, 1, 2, 3)}
    more = per[per == (0, 1, 2, 3)]
    if more.empty:
        return "seeds 0 and 1"
    ns = sorted({n for _, n in more.index})
    assert len(ns) == 1  # one N with 4 seeds, at the cells listed
    return (f"seeds 0 and 1, and 0–3 at N = {ns[0]} of μ_floor = "
            f"{listing([f'{mu:g}' for mu in sorted({mu for mu, _ in more.index})])}")


def boundary(engine: str) -> dict:
    return sign_boundary(summary(), engine)


def seed_means(engine: str, mu: float) -> pd.Series:
    r = runs().query("engine == @engine and mu_floor == @mu and mu_roll == 0")
    return r.groupby("n").f.mean()


def f_at(engine: str, mu: float, n: int) -> str:
    """f(n) ± the error of its seed mean [rad/s], as the study's summary computes them (studies.critical)."""
    from studies.critical import seed_means as means_of

    m = means_of(runs().query("engine == @engine and mu_floor == @mu and mu_roll == 0"), "f").set_index("n")
    return pm(pd.Series({f"f_{n}": m.loc[n, "mean"], f"f_{n}_err": m.loc[n, "err"]}), n)


def table_row(engine: str, mu: float) -> str:
    """The README's table row of ``engine`` at mu_floor ``mu``: N_c [95 %], the last crossing and the number of sign
    changes of the seed means, f(10), f(26), f(37), the verdict (studies.floor_plane)."""
    from studies.floor_plane import plane_table
    from tests.docs.floor_page import nc

    t = plane_table([RESULTS / FOLDER])
    r = t[(t.engine == engine) & (t.mu_floor == mu) & (t.mu_roll == 0)].iloc[0]
    last = "—" if pd.isna(r.N_c_last) else f"{r.N_c_last:.1f}"
    return (f"| `{engine}` | {mu:g} | {nc(r)} | {last} | {int(r.sign_changes)} | {pm(r, 10)} | {pm(r, 26)} | "
            f"{pm(r, 37)} | {r.verdict} |")


def readme_rows() -> list[str]:
    return [table_row(e, mu) for e in ENGINES for mu in mus(e)]


def reduced() -> dict:
    """This folder's N_c and f(26) against the reduced pass's cells (2 seeds, 8 or 4 N) of the same engine."""
    from tests.docs.floor_page import ci

    out = {}
    for engine, folder in REDUCED.items():
        old = csv(f"{folder}/summary.csv").query("engine == @engine and mu_roll == 0").set_index("mu_floor")
        for mu in mus(engine):
            k = f"{engine[0]}{str(mu).replace('.', '')}"
            r = row(engine, mu)
            out[f"{k}_nc"] = ci(r) if not pd.isna(r.N_c) else "none"
            out[f"{k}_26"] = pm(r, 26)
            out[f"{k}_sc"] = int(r.sign_changes)
            out[f"{k}_last"] = "none" if pd.isna(r.N_c_last) else f"{r.N_c_last:.1f}"
            if mu in old.index:
                o = old.loc[mu]
                out[f"{k}_nc_old"] = ci(o) if not pd.isna(o.N_c) else "none"
                out[f"{k}_26_old"] = pm(o, 26)
    return out


def soft() -> dict:
    """The soft engines' full grid (floor_full/) at mu_floor = 0.05 without rolling resistance: N_c [95 %]."""
    from tests.docs.floor_page import ci

    t = csv("floor_full/summary.csv").query("mu_floor == 0.05 and mu_roll == 0").set_index("engine")
    return {"d005": ci(t.loc["dem"]), "p005": ci(t.loc["dem-spring"])}


def dip() -> dict:
    """Bullet at mu_floor = 0.1: the loose pack's dip at N = 14-18 between the plateau and N = 22-24, as the soft
    engines' full grid has it (floor_full/, N = 16-18); MuJoCo's shallower one."""
    out = {}
    for engine in ENGINES:
        k = engine[0]
        m = seed_means(engine, 0.1)
        assert min(m.loc[14], m.loc[18]) < min(m.loc[10], m.loc[22], m.loc[24])  # a dip, not a plateau
        out |= {f"{k}14": f_at(engine, 0.1, 14), f"{k}18": f_at(engine, 0.1, 18), f"{k}22": f_at(engine, 0.1, 22),
                f"{k}24": f_at(engine, 0.1, 24), f"{k}10": f_at(engine, 0.1, 10)}
    b = row("bullet", 0.1)
    out |= {"b_ci": f"[{b.ci_low:.1f}, {b.ci_high:.1f}]"}
    full = csv("floor_full/runs.csv").query("mu_floor == 0.1 and mu_roll == 0 and start == 'crystal'")
    lows = {e: full[full.engine == e].groupby("n").f.mean().loc[12:19] for e in ("dem", "dem-spring")}
    out |= {"d_low": num(lows["dem"].min(), "+.2f"), "d_at": int(lows["dem"].idxmin()),
            "p_low": num(lows["dem-spring"].min(), "+.2f"), "p_at": int(lows["dem-spring"].idxmin())}
    return out


def back40() -> dict:
    """f(40) of every cell: MuJoCo's seed mean crosses back above 0 at mu_floor = 0.05 and 0.1."""
    out = {}
    for engine in ENGINES:
        out[f"{engine[0]}40"] = listing([f_at(engine, mu, 40) for mu in mus(engine)])
        out[f"{engine[0]}mus"] = fmt_mus(mus(engine))
    s = summary()

    def back_above_37(crossings: str) -> bool:  # "+-33.05;-+39.85": a - to + crossing between N = 37 and 40
        return any(c.startswith("-+") and float(c[2:]) > 37 for c in str(crossings).split(";"))

    back = s[s.crossings.map(back_above_37)]
    out["back"] = fmt_mus(sorted(back[back.engine == "mujoco"].mu_floor))
    assert set(back.engine) <= {"mujoco"}
    for engine in ENGINES:  # "the dense pack at N = 40 turns slower than at N = 37 in every cell"
        for mu in mus(engine):
            m = seed_means(engine, mu)
            assert abs(m.loc[40]) < abs(m.loc[37])
    return out


def bounds() -> dict:
    """Where f(26) changes sign along mu_floor (studies.floor_boundary) with this folder's 4-seed cells, against the
    reduced pass's."""
    out = {}
    for engine, folder in REDUCED.items():
        k = engine[0]
        b, o = boundary(engine), sign_boundary(csv(f"{folder}/summary.csv"), engine)
        out |= {f"{k}c": f"{b['mu_c']:.3f}", f"{k}ci": f"[{b['ci_low']:.3f}, {b['ci_high']:.3f}]",
                f"{k}br": f"{b['below']:g} and {b['above']:g}", f"{k}c_old": f"{o['mu_c']:.3f}",
                f"{k}ci_old": f"[{o['ci_low']:.3f}, {o['ci_high']:.3f}]"}
    return out


def against_reduced() -> dict:
    """Each cell both passes ran (this folder's cells of an engine that the reduced pass has without rolling
    resistance): whether its verdict is the same, and where both have a first crossing whether their 95 % intervals
    overlap (studies.floor_plane)."""
    from studies.floor_plane import verdict

    same, cells, overlap, apart, new = 0, 0, 0, [], []
    for engine, folder in REDUCED.items():
        old = csv(f"{folder}/summary.csv").query("engine == @engine and mu_roll == 0").set_index("mu_floor")
        for mu in mus(engine):
            if mu not in old.index:
                continue
            r, o = row(engine, mu), old.loc[mu]
            cells += 1
            same += verdict(r) == verdict(o)
            if pd.isna(o.N_c) and not pd.isna(r.N_c):
                assert o.n_min == 26  # "where the reduced pass had none: it ran N = 26 and 37 only there"
                new.append(f"{'MuJoCo' if engine == 'mujoco' else 'Bullet'}'s {mu:g}")
            elif not (pd.isna(o.N_c) or pd.isna(r.N_c)):
                if r.ci_low <= o.ci_high and o.ci_low <= r.ci_high:
                    overlap += 1
                else:
                    apart.append(f"{'MuJoCo' if engine == 'mujoco' else 'Bullet'}'s {mu:g}")
    def words(items: list[str]) -> str:
        return listing(items) if len(items) > 1 else "".join(items)

    return {"cells": cells, "same": same, "overlap": overlap, "both": overlap + len(apart), "apart": words(apart),
            "new": words(new)}

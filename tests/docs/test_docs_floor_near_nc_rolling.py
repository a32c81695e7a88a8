"""studies/results/floor_near_nc_rolling/README.md: MuJoCo at mu_floor = 0.2 and 0.3 with its rolling friction (mu_roll
= 0.01, condim 6) on floor_near_nc's N and seeds, against the same cells without it. Every number the README quotes is
recomputed from the committed files, and the table is what the study's own summary makes of runs.csv."""

from __future__ import annotations

import io
import json

import numpy as np
import pandas as pd
import pytest

from studies.floor import summaries
from studies.floor_plane import plane_table, verdict
from tests.docs import floor_near_nc as nn
from tests.docs.floor_page import ci, listing, pm, sci
from tests.docs.readme_tables import RESULTS, csv, num

FOLDER = "floor_near_nc_rolling"
README = RESULTS / FOLDER / "README.md"
#: The (mu_floor, mu_roll) cells of the folder.
CELLS = [(0.2, 0.01), (0.3, 0.01)]
ROLL = 0.01


def readme_text() -> str:
    return " ".join(README.read_text().split())


def runs() -> pd.DataFrame:
    return csv(f"{FOLDER}/runs.csv")


def cell(mu: float) -> pd.Series:
    t = plane_table([RESULTS / FOLDER])
    return t[(t.engine == "mujoco") & (t.mu_floor == mu) & (t.mu_roll == ROLL)].iloc[0]


def words(items: list[str]) -> str:
    return listing(items) if len(items) > 1 else "".join(items)


def grid() -> dict:
    r, prov = runs(), json.loads((RESULTS / FOLDER / "provenance.json").read_text())
    assert (r.status == "ok").all() and set(r.engine) == {"mujoco"} and set(r.start) == {"crystal"}
    assert set(zip(r.mu_floor, r.mu_roll, strict=True)) == set(CELLS)
    assert (r.groupby(["mu_floor", "n"]).seed.nunique() == 4).all()
    assert r.groupby("mu_floor").n.nunique().nunique() == 1  # every cell on the same N
    from swirl_mujoco.config import MujocoConfig

    mu_r = {json.loads(c)["floor_rolling_friction"] for c in r.config}
    condim = {MujocoConfig(**json.loads(c)).floor_condim() for c in r.config}  # the rule's: 6 with rolling
    assert len(mu_r) == 1
    codes = {p.split(";")[0].removeprefix("code=") for p in r.physics}
    assert len(codes) == 1
    return {"runs": len(r), "ns": ", ".join(str(n) for n in sorted(r.n.unique())), "nn": r.n.nunique(),
            "mu_r": f"{mu_r.pop():.6g}", "condim": ", ".join(str(c) for c in condim), "code": codes.pop(),
            "revs": words(sorted({p["git_rev"][:7] for p in prov})), "invocations": len(prov),
            "mus": listing([f"{mu:g}" for mu, _ in CELLS]),
            "wall": round(sum(p.get("wall_s", 0) for p in prov) / 60)}


def against(mu: float) -> dict:
    """The cell at ``mu`` against floor_near_nc's without rolling friction, on the same N and seeds."""
    from studies.critical import seed_means

    r, o = cell(mu), nn.row("mujoco", mu)
    new = seed_means(runs().query("mu_floor == @mu"), "f").set_index("n")
    old = seed_means(nn.runs().query("engine == 'mujoco' and mu_floor == @mu and mu_roll == 0"), "f").set_index("n")
    assert list(new.index) == list(old.index)
    z = (new["mean"] - old["mean"]).abs() / np.hypot(new["err"], old["err"])
    return {"mu": f"{mu:g}", "nc": ci(r), "nc0": ci(o), "f26": pm(r, 26), "f26_0": pm(o, 26), "f37": pm(r, 37),
            "f37_0": pm(o, 37),
            "zmax": f"{z.max():.1f}", "zat": int(z.idxmax()), "n2": int((z > 2).sum()), "nall": len(z),
            "v": verdict(r), "v0": verdict(o)}


def hops() -> dict:
    r = runs()
    a, p = r.airborne_fraction, r.mean_floor_penetration
    assert a.notna().all() and p.notna().all()
    return {"air_lo": f"{100 * a.min():.0f}", "air_hi": f"{100 * a.max():.0f}", "air_med": f"{100 * a.median():.0f}",
            "pen_lo": sci(p.min()), "pen_hi": sci(p.max()), "hop": num(r.max_hop.max(), ".3f")}


def code_check() -> dict:
    """code_check/: floor_near_nc's row of mu0.2, N = 26, seed 0 (code 45c0d66f9d53) rerun with this folder's code."""
    new = csv(f"{FOLDER}/code_check/runs.csv").iloc[0]
    old = nn.runs().query("engine == 'mujoco' and cell == 'mu0.2' and n == 26 and seed == 0").iloc[0]
    differ = [c for c in nn.PHYSICS if str(new[c]) != str(old[c])]
    assert abs(new.phase_lag - old.phase_lag) < nn.PHASE_TOL
    code = {p.split(";")[0].removeprefix("code=") for p in runs().physics}.pop()
    assert new.physics.split(";")[0] == f"code={code}" and new.physics.split(";")[1] == old.physics.split(";")[1]
    return {"same": "every" if not differ else f"all but {differ}", "f": num(new.f, "+.6f"),
            "old_code": old.physics.split(";")[0].removeprefix("code=")}


def table_rows() -> list[str]:
    return [table_row(mu) for mu, _ in CELLS]


def table_row(mu: float) -> str:
    r = cell(mu)
    last = "—" if pd.isna(r.N_c_last) else f"{r.N_c_last:.1f}"
    from tests.docs.floor_page import nc

    return (f"| `mujoco` | {mu:g} | {ROLL:g} | {nc(r)} | {last} | {int(r.sign_changes)} | {pm(r, 10)} | {pm(r, 26)} | "
            f"{pm(r, 37)} | {r.verdict} |")


#: Per cell, against the same cell without rolling friction: (phrase, fields) with the cell's mu_floor bound.
AGAINST = [
    ("at μ_floor = {mu}: N_c = {nc} against {nc0} without rolling friction, f(26) = {f26} against {f26_0} rad/s, "
     "f(37) = {f37} against {f37_0}"),
    ("over the {nall} N the seed means of f differ by at most {zmax} combined errors of their seed means (at N = "
     "{zat}), by more than 2 at {n2} of them"),
    "the verdict is \"{v}\" with it and \"{v0}\" without",
]

README_CLAIMS = [
    ("{runs} runs, all `ok`, from the placement start: MuJoCo at μ_floor = {mus} with μ_roll = 0.01 (its rolling "
     "friction μ_r = μ_roll R = {mu_r} cm, condim {condim}), N = {ns} ({nn} values), 4 seeds each", grid),
    ("at git {revs}, {invocations} invocations (`provenance.json`; {wall} min of wall time); engine code "
     "fingerprint of every row: `mujoco` {code}", grid),
    *[(phrase, lambda mu=mu: against(mu)) for mu, _ in CELLS for phrase in AGAINST],
    ("`code_check/`: floor_near_nc's row of the cell mu0.2 at N = 26, seed 0 (code {old_code}), rerun with this "
     "folder's code, is that row in {same} column a run's physics decides (f = {f} rad/s)", code_check),
    ("airborne {air_lo}–{air_hi} % of the recorded frames (median {air_med} %), mean floor penetration "
     "{pen_lo}–{pen_hi} cm, highest hop {hop} cm", hops),
]


#: The results page's sentence on this folder (docs/results/floor.md, "MuJoCo and Bullet near the crossings").
PAGE_CLAIMS = [(AGAINST[i], lambda mu=mu: against(mu)) for mu, _ in CELLS for i in (0, 2)]


@pytest.mark.parametrize("phrase, compute", PAGE_CLAIMS, ids=[p[:40] for p, _ in PAGE_CLAIMS])
def test_the_page_quotes_the_tables(phrase, compute):
    from tests.docs.floor_page import page

    expected = " ".join(phrase.format(**compute()).split())
    assert expected in page(), f"docs/results/floor.md should say: {expected!r}"


def test_the_committed_table_is_the_runs():
    table, _ = summaries(RESULTS / FOLDER, write=False)
    made = pd.read_csv(io.StringIO(table.to_csv(index=False)))
    pd.testing.assert_frame_equal(made, csv(f"{FOLDER}/summary.csv"), check_dtype=False, rtol=1e-9)


def test_the_readme_tables_every_cell():
    for row in table_rows():
        assert " ".join(row.split()) in readme_text()


@pytest.mark.parametrize("phrase, compute", README_CLAIMS, ids=[p[:40] for p, _ in README_CLAIMS])
def test_the_readme_quotes_the_tables(phrase, compute):
    expected = " ".join(phrase.format(**compute()).split())
    assert expected in readme_text(), f"studies/results/{FOLDER}/README.md should say: {expected!r}"


if __name__ == "__main__":
    print("\n".join(table_rows()))
    for phrase, compute in README_CLAIMS:
        print("\n" + phrase.format(**compute()))

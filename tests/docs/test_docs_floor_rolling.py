"""MuJoCo's floor with rolling friction (condim 6; studies/results/floor_mujoco_rolling/, studies.floor_mujoco_rolling):
its summary.csv recomputed from the cells' runs.csv, what every row ran, the route check (the floor study's MuJoCo
cell rerun as ``swirl study reversal`` runs it gives the committed row to the last digit), and the numbers
docs/results/floor.md quotes of it, beside MuJoCo's cells without rolling resistance and the soft engines' rolling
cells (studies/results/floor). Helpers: tests/docs/floor_page.py."""

from __future__ import annotations

import json
import math
from collections.abc import Callable

import pandas as pd
import pytest

from reference_dem import Scene
from studies.floor_grid import parse_cell
from studies.floor_mujoco_rolling import cell_folders
from studies.floor_mujoco_rolling import summary as rolling_summary
from studies.floor_plane import verdict
from tests.docs.floor_page import BULLET, Claim, assert_on_page, listing, nc, page, pm, summary
from tests.docs.readme_tables import RESULTS, csv

ROLL = "floor_mujoco_rolling"
#: The columns a run's physics decides (wall_s, git_rev and the physics column's code part are the run's own).
PHYSICS = ("f", "D", "omega_l", "omega_wall", "max_overlap", "steps", "dt", "config", "contact_model", "start")
MUS, ROLLS = (0.1, 0.5), (0.002, 0.01)


def _cells() -> pd.DataFrame:
    return csv(f"{ROLL}/summary.csv").set_index(["mu_floor", "mu_roll"])


def test_the_summary_is_its_runs():
    """summary.csv is what studies.floor_mujoco_rolling makes of the committed runs, to the byte."""
    fresh = rolling_summary(RESULTS / ROLL, write=False).to_csv(index=False)
    assert fresh == (RESULTS / ROLL / "summary.csv").read_text()
    assert set(_cells().index) == {(m, r) for m in MUS for r in ROLLS}


@pytest.mark.parametrize("sub", cell_folders(RESULTS / ROLL), ids=lambda p: p.name)
def test_each_cell_ran_mujocos_condim_6_floor_as_the_floor_study_runs_mujoco(sub):
    """The folder's name is what ran: mu_floor m and floor_rolling_friction = r R (condim 6), at the floor study's
    dt, run length, seeds, start and sphere inertia; every run finished."""
    mu, roll = parse_cell(sub.name)
    runs = csv(f"{ROLL}/{sub.name}/runs.csv")
    assert (runs.status == "ok").all() and (runs.engine == "mujoco").all()
    for c in runs.config.map(json.loads):
        assert c["floor"] is True and c["mu_floor"] == mu and c["dt"] == 2e-4
        assert c["floor_rolling_friction"] == pytest.approx(roll * Scene().disk_radius, rel=1e-12)
        assert c["floor_torsional_friction"] == 0 and c["floor_damping"] is None and c["floor_stiffness"] is None
    assert runs.contact_model.str.contains(f"MuJoCo condim 6, μ_floor = {mu:g} (elliptic cone), rolling friction "
                                           f"μ_r = {roll * Scene().disk_radius:g} cm", regex=False).all()
    assert set(runs.periods) == {20.0} and set(runs.settle) == {10.0} and set(runs.start) == {"crystal"}
    assert set(runs.inertia_factor) == {0.4} and set(runs.seed) == {0, 1}
    floor = csv("floor/runs.csv").query("engine == 'mujoco' and cell == @sub.name.split('_')[0]")
    assert set(runs.n) <= set(floor.n)  # the N of the cell without rolling resistance, to set beside it


def test_the_route_is_the_floor_studys_own_row():
    """The floor study's MuJoCo cell mu0.1 at N = 26, seed 0, run as the cells here are (``swirl study reversal``
    with the floor config, ``checks/route_mu0.1``), is the committed row to the last digit, its settings hash too:
    the rolling cells differ from the floor study's MuJoCo cells by the rolling friction alone."""
    new = csv(f"{ROLL}/checks/route_mu0.1/runs.csv")
    assert len(new) == 1
    r = new.iloc[0]
    old = csv("floor/runs.csv").query("engine == 'mujoco' and cell == 'mu0.1' and n == @r.n and seed == @r.seed")
    assert len(old) == 1
    o = old.iloc[0]
    assert all(r[c] == o[c] for c in PHYSICS)
    assert r.physics.split(";")[1] == o.physics.split(";")[1] and r.physics != o.physics  # other code, same row


def _row(path: str) -> pd.Series:
    rows = csv(path)
    assert len(rows) == 1, path
    return rows.iloc[0]


def test_the_floor_studys_own_route_differs_by_one_bit_of_mu_r():
    """``swirl study floor``'s MuJoCo cell mu0.1_roll0.01 (N = 26, seed 0; ``checks/floor_route_mu0.1_roll0.01``)
    against this folder's row: the configs differ in floor_rolling_friction alone, 0.01 R in floating point against
    the typed 0.006115, one unit in the last place; the reversal study with the study's value gives the floor
    route's row (``checks/reversal_route_mu_r_ulp``) and with the typed one at the new code this folder's row
    (``checks/code_edf7153cd899/reversal_mu0.1_roll0.01``), in every column a run's physics decides. The README's
    numbers are recomputed here."""
    route = _row(f"{ROLL}/checks/floor_route_mu0.1_roll0.01/runs.csv")
    old = csv(f"{ROLL}/mu0.1_roll0.01/runs.csv").query("n == 26 and seed == 0").iloc[0]
    assert (route.cell, route.mu_floor, route.mu_roll, route.n, route.seed) == ("mu0.1_roll0.01", 0.1, 0.01, 26, 0)
    mine, theirs = json.loads(route.config), json.loads(old.config)
    assert {k for k in mine if mine[k] != theirs[k]} == {"floor_rolling_friction"}
    assert mine["floor_rolling_friction"] == 0.01 * Scene().disk_radius == 0.006115000000000001
    assert theirs["floor_rolling_friction"] == 0.006115
    assert math.nextafter(0.006115, 1.0) == 0.006115000000000001  # one unit in the last place
    ulp = _row(f"{ROLL}/checks/reversal_route_mu_r_ulp/runs.csv")
    assert all(ulp[c] == route[c] for c in PHYSICS) and ulp.physics == route.physics
    typed = _row(f"{ROLL}/checks/code_edf7153cd899/reversal_mu0.1_roll0.01/runs.csv")
    assert all(typed[c] == old[c] for c in (*PHYSICS, "f_err", "D_err", "phase_lag", "phase_lag_err"))
    assert typed.physics.split(";")[1] == old.physics.split(";")[1] != route.physics.split(";")[1]
    assert route.physics.startswith("code=edf7153cd899;") and old.physics.startswith("code=45c0d66f9d53;")
    text = (RESULTS / ROLL / "README.md").read_text()
    said = [f"f = {route.f:+.4f} against {old.f:+.4f} rad/s", f"D = {route.D:.1f} against {old.D:.1f}",
            f"Ω_wall = {route.omega_wall:.4f} against {old.omega_wall:.4f} rad/s",
            f"f moves by {route.f - old.f:.2f} rad/s, "
            f"{(route.f - old.f) / math.hypot(route.f_err, old.f_err):.1f} combined errors",
            f"(f_err {route.f_err:.3f} and {old.f_err:.3f})", f"settings hash ({route.physics.split('=')[-1]})"]
    flat = " ".join(text.split())
    assert all(" ".join(p.split()) in flat for p in said), [p for p in said if " ".join(p.split()) not in flat]


def test_the_new_mujoco_code_reruns_the_committed_floor_row():
    """MuJoCo's code fingerprint moved (floor_settings); the committed floor row mu0.1, N = 26, seed 0 rerun with it
    (``checks/code_edf7153cd899/floor_mu0.1``) is that row in every physics column but phase_lag_err's 17th digit,
    which main's code before the change (ee10e78) gives alike on today's machine."""
    new = _row(f"{ROLL}/checks/code_edf7153cd899/floor_mu0.1/runs.csv")
    before = _row(f"{ROLL}/checks/code_edf7153cd899/floor_mu0.1_main_ee10e78/runs.csv")
    old = csv("floor/runs.csv").query("engine == 'mujoco' and cell == 'mu0.1' and n == 26 and seed == 0").iloc[0]
    same = (*PHYSICS, "f_err", "omega_l_err", "omega_wall_err", "D_err", "phase_lag", "com_radius",
            "contacts_per_disk")
    assert all(new[c] == old[c] for c in same)
    assert new.physics == "code=edf7153cd899;settings=3b6e4ee5" and old.physics == "code=e8732adf09ab;settings=3b6e4ee5"
    assert before.physics == "code=45c0d66f9d53;settings=3b6e4ee5"
    assert all(before[c] == new[c] for c in (*same, "phase_lag_err"))
    assert new.phase_lag_err != old.phase_lag_err and math.isclose(new.phase_lag_err, old.phase_lag_err, rel_tol=1e-15)
    text = " ".join((RESULTS / ROLL / "README.md").read_text().split())
    assert f"({float(new.phase_lag_err)!r} against {float(old.phase_lag_err)!r})" in text


# ---- the page ---------------------------------------------------------------------------------------------------

HEADER = ("| model (folder) | μ_floor | μ_roll (MuJoCo's μ_r = μ_roll R) | N_c [95 % interval] | "
          "f(10) [rad/s] | f(26) [rad/s] | f(37) [rad/s] | against the experiment |")


def table_rows() -> list[str]:
    """The page's table of MuJoCo's rolling cells, with the floor study's MuJoCo cells without rolling resistance
    at the same mu_floor."""
    base = summary("mujoco")
    rows = [(base.loc[(m, 0.0)], "floor/", m, 0.0) for m in MUS]
    rows += [(r, f"{ROLL}/", m, x) for (m, x), r in _cells().iterrows()]
    rows.sort(key=lambda t: (t[2], t[3]))
    return [f"| `mujoco` ({where}) | {m:g} | {x:g} | {nc(r)} | {pm(r, 10)} | {pm(r, 26)} | {pm(r, 37)} | "
            f"{verdict(r)} |" for r, where, m, x in rows]


def test_the_page_tables_mujocos_rolling_cells():
    text = page()
    assert " ".join(HEADER.split()) in text
    missing = [row for row in table_rows() if " ".join(row.split()) not in text]
    assert not missing, f"docs/results/floor.md should have the rows {missing}"


def _z(a: pd.Series, b: pd.Series, n: int) -> float:
    """|f_a(n) - f_b(n)| in combined errors of the two seed means."""
    return abs(a[f"f_{n}"] - b[f"f_{n}"]) / math.hypot(a[f"f_{n}_err"], b[f"f_{n}_err"])


def _beside(rolled: pd.DataFrame, base: pd.DataFrame, mu: float, ns: tuple[int, ...]) -> dict:
    """One model's cells at ``mu`` with mu_roll = 0.002 and 0.01 (``rolled``) beside its cell without (``base``):
    f at each of ``ns`` and N_c as the page lists them, and the largest change in combined errors."""
    rows = [rolled.loc[(mu, r)] for r in ROLLS]
    b = base.loc[(mu, 0.0)]
    out = {f"f{n}": listing([pm(r, n) for r in rows]) for n in ns} | {f"b{n}": pm(b, n) for n in ns}
    out |= {"nc": listing([nc(r) for r in rows]), "bnc": nc(b)}
    out["z"] = f"{math.ceil(max(_z(r, b, n) for r in rows for n in ns) * 10) / 10:.1f}"
    return out


def _mujoco(mu: float) -> Callable[[], dict]:
    return lambda: _beside(_cells(), summary("mujoco"), mu, (10, 26, 37))


def _bullet(mu: float) -> Callable[[], dict]:
    def compute() -> dict:
        t = csv(f"{BULLET}/summary.csv").set_index(["mu_floor", "mu_roll"])
        dn = [t.loc[(mu, 0.0)].N_c - t.loc[(mu, r)].N_c for r in ROLLS]
        return _beside(t, t, mu, (26, 37)) | {"dn": listing([f"{x:.1f}" for x in dn])}
    return compute


def _f20() -> dict:
    """MuJoCo at mu_floor = 0.5, N = 20 (seed means of runs.csv): with rolling friction and without."""
    from studies.critical import seed_means

    rows = [seed_means(csv(f"{ROLL}/mu0.5_roll{r:g}/runs.csv").query("n == 20"), "f").iloc[0] for r in ROLLS]
    b = seed_means(csv("floor/runs.csv").query("engine == 'mujoco' and cell == 'mu0.5' and n == 20"), "f").iloc[0]
    z = [abs(r["mean"] - b["mean"]) / math.hypot(r["err"], b["err"]) for r in rows]
    text = [f"{r['mean']:+.2f} ± {r['err']:.2f}".replace("-", "−") for r in (*rows, b)]
    nc = [_cells().loc[(0.5, r)].N_c for r in ROLLS]
    dn = [summary("mujoco").loc[(0.5, 0.0)].N_c - x for x in nc]
    return {"r20": listing(text[:2]), "b20": text[2], "z20": listing([f"{x:.1f}" for x in z]),
            "dn": listing([f"{x:.1f}" for x in dn])}


def _soft() -> dict:
    """The soft engine's rolling cells at mu_floor = 0.1: the largest shift of N_c, either law, either mu_roll."""
    shift = max(abs(summary(e).loc[(0.1, r)].N_c - summary(e).loc[(0.1, 0.0)].N_c) for e in ("dem", "dem-spring")
                for r in ROLLS)
    return {"dnc": f"{math.ceil(shift * 10) / 10:.1f}"}


SENTENCES: list[Claim] = [
    ("as in the soft engine's rolling cells there (N_c moves by at most {dnc} spheres with either law)", _soft),
    ("At μ_floor = 0.1, μ_roll = 0.002 and 0.01 give f(10) = {f10}, f(26) = {f26} and f(37) = {f37} rad/s, against "
     "{b10}, {b26} and {b37} without rolling friction, and N_c = {nc} against {bnc}", _mujoco(0.1)),
    ("At μ_floor = 0.5 they give f(10) = {f10}, f(26) = {f26} and f(37) = {f37} rad/s, against {b10}, {b26} and "
     "{b37} without, and N_c = {nc} against {bnc}", _mujoco(0.5)),
    ("the intervals overlap and every f at N = 10, 26 and 37 lies within {z} combined errors of the cell without "
     "rolling friction", _mujoco(0.1)),
    ("at 0.5 f at N = 10, 26 and 37 lies within {z} combined errors of the cell without", _mujoco(0.5)),
    ("but the crossing, between N = 20 and 26, moves down by {dn} spheres (the interval at μ_roll = 0.01 lies below "
     "the one without), since f(20) = {r20} rad/s against {b20} without ({z20} combined errors)", _f20),
    ("Bullet's rolling friction at μ_floor = 0.1 (μ_roll = 0.002 and 0.01) gives f(26) = {f26} and f(37) = {f37} "
     "rad/s, against {b26} and {b37} without (within {z} combined errors)", _bullet(0.1)),
    ("at 0.5 f(26) = {f26} and f(37) = {f37} rad/s against {b26} and {b37} (within {z})", _bullet(0.5)),
    ("its N_c = {nc} against {bnc}: the reversal moves down by {dn} spheres, beyond the interval at μ_roll = 0.01",
     _bullet(0.1)),
    ("as the viscous law's rolling cells slow it there (f(26) = {f26} against {b26})",
     lambda: _beside(summary("dem"), summary("dem"), 0.1, (26,))),
]


def test_bullets_rolling_cells_keep_the_verdicts():
    """Bullet's verdict with rolling friction is its verdict without, at mu_floor = 0.1 and 0.5; at 0.1 its N_c
    moves."""
    t = csv(f"{BULLET}/summary.csv").set_index(["mu_floor", "mu_roll"])
    assert all(verdict(t.loc[(m, r)]) == verdict(t.loc[(m, 0.0)]) for m in MUS for r in ROLLS)
    # "beyond the interval at mu_roll = 0.01" at mu_floor = 0.1 (and within it at 0.002)
    assert t.loc[(0.1, 0.01)].ci_high < t.loc[(0.1, 0.0)].ci_low <= t.loc[(0.1, 0.002)].ci_high


def test_what_rolling_friction_moves_in_mujoco():
    """What the page says of the table: at mu_floor = 0.1 the rolling cells' N_c intervals overlap the cell's
    without; at 0.5 mu_roll = 0.01's lies wholly below it; every verdict is the cell's without rolling friction."""
    c, b = _cells(), summary("mujoco")
    for r in ROLLS:
        rolled, base = c.loc[(0.1, r)], b.loc[(0.1, 0.0)]
        assert rolled.ci_low <= base.ci_high and base.ci_low <= rolled.ci_high
        assert c.loc[(0.5, r)].N_c < b.loc[(0.5, 0.0)].ci_low
        for m in MUS:
            assert verdict(c.loc[(m, r)]) == verdict(b.loc[(m, 0.0)])
    assert c.loc[(0.5, 0.01)].ci_high < b.loc[(0.5, 0.0)].ci_low


@pytest.mark.parametrize("phrase, compute", SENTENCES, ids=[p[:40] for p, _ in SENTENCES])
def test_the_page_quotes_the_rolling_cells(phrase, compute):
    assert_on_page(phrase, compute)


if __name__ == "__main__":  # print the table and the sentences to paste into the page
    print(HEADER)
    print("|" + " --- |" * HEADER.count(" | ") + " --- |")
    print("\n".join(table_rows()))
    for phrase, compute in SENTENCES:
        print("\n" + phrase.format(**compute()))

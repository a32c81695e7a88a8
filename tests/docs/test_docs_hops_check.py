"""studies/results/floor/hops_check/README.md: the floor-contact columns' same-physics check (its rows against main's
code rerun and against the committed rows, column by column) and the numbers it quotes, recomputed from the
folder's tables and the committed diagnostics it compares with. Both ways: a sentence the tables no longer
support fails."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from reference_dem import Scene
from reference_dem.dem import DemConfig
from reference_dem.dem.floor import GRAVITY, resting_penetration
from tests.docs.readme_tables import RESULTS, num, span

HERE = RESULTS / "floor" / "hops_check"
KEY = ["cell", "engine", "n", "seed"]
#: The columns a run's own circumstances decide (not its physics).
OWN = ("wall_s", "git_rev", "physics")
FLOOR = ("airborne_fraction", "max_hop", "max_floor_penetration", "mean_floor_penetration")
SUP = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")
ORDER = {"dem": 0, "dem-spring": 1, "mujoco": 2, "bullet": 3}


def text() -> str:
    return " ".join((HERE / "README.md").read_text().split())


def table(name: str) -> pd.DataFrame:
    return pd.read_csv(name, dtype=str, keep_default_na=False)


def runs() -> pd.DataFrame:
    return pd.read_csv(HERE / "runs.csv")


def sci(x: float) -> str:
    m, e = f"{x:.2e}".split("e")
    return f"{m}·10{str(int(e)).translate(SUP)}"


def committed() -> pd.DataFrame:
    """The committed rows this folder reran: the floor folder's for the soft engines and MuJoCo, floor_bullet_ring's
    for Bullet."""
    floor = table(RESULTS / "floor" / "runs.csv")
    ring = table(RESULTS / "floor_bullet_ring" / "runs.csv")
    return pd.concat([floor[floor.engine != "bullet"], ring[ring.engine == "bullet"]])


def paired(other: pd.DataFrame) -> pd.DataFrame:
    new = table(HERE / "runs.csv")
    m = new.merge(other, on=KEY, suffixes=("", "_old"))
    assert len(m) == len(new) == 8 and set(new.engine) == set(ORDER) and set(new.cell) == {"mu0.1", "mu0.5"}
    return m


def differing(m: pd.DataFrame, columns: list[str]) -> dict[str, list[tuple[str, str]]]:
    return {c: [(r.cell, r.engine) for _, r in m.iterrows() if r[c] != r[f"{c}_old"]] for c in columns
            if (m[c] != m[f"{c}_old"]).any()}


def test_main_rerun_is_this_folder_to_the_last_digit_in_every_column():
    main = table(HERE / "main_rerun.csv")
    m = paired(main)
    cols = [c for c in main.columns if c not in (*KEY, *OWN)]
    assert not set(FLOOR) & set(cols) and {"f", "phase_lag_err", "config"} <= set(cols)  # main has no floor columns
    assert differing(m, cols) == {}
    assert (m.physics.str.split(";").str[1] == m.physics_old.str.split(";").str[1]).all()
    code = m.physics.str.split(";").str[0]
    assert (code != m.physics_old.str.split(";").str[0]).all()  # another code fingerprint, the same rows
    assert set(main.git_rev) == {"unknown"}
    phrase = ("every column is the same to the last digit but `wall_s`, `git_rev` and the code part of `physics` "
              "(its settings part is the same)")
    assert phrase in text()


def test_committed_rows_differ_only_where_the_readme_says():
    old = committed()
    m = paired(old)
    cols = [c for c in table(HERE / "runs.csv").columns if c not in (*KEY, *OWN, *FLOOR)]
    diff = differing(m, cols)
    assert set(diff) == {"phase_lag_err", "config"}
    assert diff["config"] == [("mu0.5", "mujoco")]
    row = m[(m.engine == "mujoco") & (m.cell == "mu0.5")].iloc[0]
    new_cfg, old_cfg = json.loads(row.config), json.loads(row.config_old)
    assert new_cfg == {**old_cfg, "condim": None} and "condim" not in old_cfg
    lag = diff["phase_lag_err"]
    rel = max(abs(float(r.phase_lag_err) / float(r.phase_lag_err_old) - 1) for _, r in m.iterrows())
    assert rel <= 6e-16
    # main's code gives this folder's phase_lag_err, not the committed one
    main = paired(table(HERE / "main_rerun.csv"))
    assert (main.phase_lag_err == main.phase_lag_err_old).all()
    assert old.physics[(old.engine == "bullet") & (old.cell.isin(["mu0.1", "mu0.5"])) & (old.n == "26")
                       & (old.seed == "0")].str.contains("code=41fb83128ed3").all()
    t = text()
    assert f"`phase_lag_err` differs by 2 in its 16th digit (relative ≤ 6·10⁻¹⁶) in {len(lag)} of the 8 rows" in t
    assert "even for Bullet's rows, made at main's fingerprint 41fb83128ed3" in t
    assert "MuJoCo's mu0.5 row's `config` lacks the `condim` key" in t


def test_the_fingerprints_the_readme_names_are_the_rows():
    t = text()
    new = runs()
    main = pd.read_csv(HERE / "main_rerun.csv")
    for engine in ORDER:
        a = set(main[main.engine == engine].physics.str.extract(r"code=(\w+)")[0])
        b = set(new[new.engine == engine].physics.str.extract(r"code=(\w+)")[0])
        assert len(a) == len(b) == 1
        assert f"{a.pop()} → {b.pop()}" in t, engine


def test_the_table_is_the_folders_rows():
    r = runs().assign(o=lambda d: d.engine.map(ORDER)).sort_values(["o", "mu_floor"])
    t = (HERE / "README.md").read_text()
    for _, x in r.iterrows():
        line = (f"| {x.engine} | {x.mu_floor:g} | {num(x.f, '+.3f')} | {100 * x.airborne_fraction:.1f} % | "
                f"{x.max_hop:.3f} | {sci(x.max_floor_penetration)} | {sci(x.mean_floor_penetration)} |")
        assert line in t, line
    assert (r.status == "ok").all() and set(r.n) == {26} and set(r.seed) == {0}


def test_the_readings_of_the_table():
    r, t = runs(), text()
    sc = Scene(inertia_factor=0.4)
    rest = resting_penetration(sc, DemConfig(floor=True))
    soft = r[r.engine.str.startswith("dem")]
    assert (abs(soft.mean_floor_penetration / rest - 1) < 0.015).all()
    assert f"m g/k_f = {sci(rest)} cm within 1.5 %" in t
    assert f"{span(100 * soft.airborne_fraction, '.0f')} % of the sphere-frames are in the air" in t
    assert f"reach {span(soft.max_floor_penetration / rest, '.0f')} m g/k_f" in t
    assert f"highest hops {soft.max_hop.max() / sc.disk_radius:.2f} R" in t
    mj = r[r.engine == "mujoco"]
    assert f"{span(100 * mj.airborne_fraction, '.0f')} % of the sphere-frames in the air" in t
    assert f"hops up to {mj.max_hop.max():.3f} cm" in t
    assert f"{span(rest / mj.mean_floor_penetration, '.0f')} times smaller than the soft floor's" in t
    pytest.importorskip("mujoco")
    from swirl_mujoco import MujocoConfig
    from swirl_mujoco.contact import contact_params

    cfg = MujocoConfig(floor=True)
    k0 = contact_params(Scene(n=1, inertia_factor=0.4), cfg)["floor"][0]
    assert k0 == pytest.approx(DemConfig(floor=True).floor_stiffness / sc.mass, rel=1e-12)  # "the soft floor's k_f/m"
    d = cfg.impedance
    assert f"{(1 - d) / d * GRAVITY / k0:.1e}" == "2.1e-06"
    assert f"d = {d:g} holds a resting sphere at about (1 − d)/d of g/K0 (2.1·10⁻⁶ cm;" in t
    bt = r[r.engine == "bullet"]
    assert f"{span(100 * bt.airborne_fraction, '.0f')} % in the air" in t
    low, high = bt.max_floor_penetration.min() * 1e3, bt.max_floor_penetration.max() * 1e3
    assert f"penetration {low:.1f}–{high:.1f}·10⁻³ cm" in t
    from swirl_bullet.floor import RESTING_PENETRATION

    ratio = bt.mean_floor_penetration / RESTING_PENETRATION
    assert f"a mean {ratio.min():.0f}–{ratio.max():.0f} times its resting slop" in t


def test_mujocos_airborne_fraction_against_the_diagnostics():
    r, t = runs(), text()
    mj = r[r.engine == "mujoco"].set_index("mu_floor")
    diag = pd.read_csv(RESULTS / "floor" / "airborne.csv").set_index("n")
    sens = pd.read_csv(RESULTS / "mujoco_floor_sensitivity" / "airborne.csv").query(
        "setting == 'default' and n == 26").set_index("mu_floor")
    assert (diag.cell == "mu0.2").all()
    a26, a37 = 100 * diag.airborne_fraction[26], 100 * diag.airborne_fraction[37]
    assert f"{a26:.1f} % and {a37:.1f} % at N = 26 and 37" in t
    assert (f"{100 * sens.airborne_fraction[0.1]:.1f} % at μ_floor = 0.1 and {100 * sens.airborne_fraction[0.5]:.1f} % "
            "at 0.5 (N = 26)") in t
    assert f"This table's {100 * mj.airborne_fraction[0.1]:.1f} % and {100 * mj.airborne_fraction[0.5]:.1f} %" in t
    every = [*mj.airborne_fraction, *diag.airborne_fraction, *sens.airborne_fraction[[0.1, 0.5]]]
    assert 0.35 < min(every) and max(every) < 0.6  # "the same 40-60 %" (rounded)
    rep = {row["n"]: row for row in json.loads((HERE / "airborne_samplers.json").read_text())["rows"]}
    for n in (26, 37):
        assert rep[n]["contact_list"] == diag.airborne_fraction[n]  # reproduces airborne.csv to the last digit
        assert rep[n]["contact_list_after_mj_forward"] == rep[n]["airborne_fraction"]  # one definition
        assert rep[n]["airborne_fraction"] < rep[n]["contact_list"]
    assert rep[26]["max_hop"] == diag.max_height[26]
    gap = [100 * (rep[n]["contact_list"] - rep[n]["airborne_fraction"]) for n in (26, 37)]
    assert f"by {min(gap):.1f}–{max(gap):.1f} points" in t
    assert (f"gives {100 * rep[26]['airborne_fraction']:.1f} % and {100 * rep[37]['airborne_fraction']:.1f} %") in t
    air = pd.read_json(RESULTS / "dem_floor_bounce" / "airborne.jsonl", lines=True).query(
        "n == 26 and floor_damping_ratio == 0.9").airborne_fraction.iloc[0]
    dem = r[(r.engine == "dem") & (r.mu_floor == 0.5)].airborne_fraction.iloc[0]
    assert f"gave {100 * air:.1f} % at N = 26 on the default floor; this table's {100 * dem:.1f} %" in t

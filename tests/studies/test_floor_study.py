"""swirl study floor: the engines asked for a floor mode, the cells, the start locked to the drive, a tiny study
end to end with show and plot, and a non-floor engine not offered the study."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from reference_dem import Scene, starts
from reference_dem.placement import initial_state
from studies import cli, engines
from studies.engines.base import Engine
from studies.floor import MU_FLOORS, MU_ROLLS, floor_cells
from studies.show import show_text
from studies.sweep import Cell, Sweep
from tests.helpers import assert_labelled, capture_figures


def test_engines_say_whether_they_have_a_floor_mode():
    assert engines.with_floor() == [e for e in engines.names() if engines.get(e).has_floor]
    assert {"dem", "dem-spring", "mujoco"} <= set(engines.with_floor())
    assert not engines.get("pymunk").has_floor and not engines.get("box2d").has_floor

    class Bare(Engine):  # the generic answer: no floor mode
        name = "bare"

    assert Bare().floor_settings(0.1) is None and not Bare().has_floor
    dem = engines.get("dem").floor_settings(0.1, 0.002)
    assert dem == {"floor": True, "mu_floor": 0.1, "floor_rolling": "sds", "mu_roll": 0.002}
    assert engines.get("dem").config_from_dict({**engines.get("dem").default_config().to_dict(), **dem}).floor
    # MuJoCo: its floor fields as before without rolling resistance (the committed folders' cells compare equal),
    # with it MuJoCo's rolling friction mu_r = mu_roll R [cm], Bullet's map to the last bit
    mujoco = engines.get("mujoco")
    assert mujoco.floor_settings(0.1) == {"floor": True, "mu_floor": 0.1}
    for mu, roll in ((0.1, 0.002), (0.5, 0.01), (0.15, 0.002)):
        fields = mujoco.floor_settings(mu, roll)
        assert fields == {"floor": True, "mu_floor": mu, "floor_rolling_friction": roll * Scene().disk_radius}
        assert fields["floor_rolling_friction"] == engines.get("bullet").floor_settings(mu, roll)[
            "floor_rolling_friction"]
        config = mujoco.config_from_dict({**mujoco.default_config().to_dict(), **fields})
        assert config.floor_condim() == 6 and config.floor_torsional_friction == 0.0  # torsional at its default


def test_floor_cells():
    cells = floor_cells()
    names = [c.tags["cell"] for c in cells]
    assert len(names) == len(set(names))
    placement = [c for c in cells if c.start is None]
    # every mu_floor without rolling resistance, and each rolling value at every mu_floor > 0
    assert len(placement) == len(MU_FLOORS) + (len(MU_FLOORS) - 1) * len(MU_ROLLS)
    assert not any(c.tags["mu_roll"] and c.tags["mu_floor"] == 0 for c in cells)
    for c in cells:
        assert c.scene == {"inertia_factor": 0.4}
        assert set(c.engines) == set(c.config) and set(c.engines) <= set(engines.with_floor())
        for name in c.engines:
            assert c.config[name] == engines.get(name).floor_settings(c.tags["mu_floor"], c.tags["mu_roll"])
        # every floor engine in every cell: each maps the rolling resistance to its own model (MuJoCo's condim 6)
        assert set(c.engines) == set(engines.with_floor())
    locked = [c for c in cells if c.start is not None]
    assert len(locked) == len(placement) and all(c.start == "locked" and c.n == (1,) for c in locked)
    assert {c.tags["cell"] for c in locked} == {c.tags["cell"] + "_locked" for c in placement}


def test_locked_start_co_moves_with_the_drive():
    sc = Scene(n=1)
    st = starts.initial("locked", sc, 0)
    rel = st.pos[0] - sc.dish_position(0.0)
    # at the wall, on the side the dish is displaced to, touching it
    assert np.hypot(*rel) == pytest.approx(sc.dish_radius - sc.disk_radius, rel=1e-12)
    d = sc.dish_position(0.0)
    assert rel[0] * d[1] - rel[1] * d[0] == pytest.approx(0.0, abs=1e-12)
    w = sc.sense * sc.omega
    assert st.vel[0] == pytest.approx(sc.dish_velocity(0.0) + w * np.array([-rel[1], rel[0]]), rel=1e-12)
    # co-moving with the dish's circular motion: the centre moves on a circle about the drive's centre at omega
    assert np.hypot(*st.vel[0]) == pytest.approx(w * np.hypot(*st.pos[0]), rel=1e-12)
    assert st.spin[0] == w
    sc = Scene(n=12)
    st = starts.initial("locked", sc, 3)
    pos, _ = initial_state(sc, 3)
    assert np.array_equal(st.pos, pos)  # the placement's pack, turned rigidly
    assert "locked" in starts.ENGINE_FREE and "locked" not in starts.PACK_STARTS


def test_a_cell_start_and_n_limit_its_runs(tmp_path):
    cells = (Cell({"cell": "a"}), Cell({"cell": "b"}, start="locked", n=(1,)))
    sweep = Sweep("t", tmp_path, (1, 2, 3), {"dem": [0]}, 1.0, 0.0, {"dem": engines.get("dem").default_config()
                                                                      .to_dict()}, ("dem",), cells, ("cell",),
                  ("cell",))
    sweep.validate()
    tasks, _ = sweep.plan(sweep.table(), "rev")
    points = {(t.tags["cell"], t.start): sorted(p for p in t.points) for t in tasks}
    by_cell: dict = {}
    for (cell, start), pts in points.items():
        by_cell.setdefault((cell, start), []).extend(pts)
    assert sorted(by_cell) == [("a", "crystal"), ("b", "locked")]
    assert sorted(by_cell[("b", "locked")]) == [(1, 0)] and len(by_cell[("a", "crystal")]) == 3
    # cells without their own start or N are recorded as before (the committed grid folders compare equal)
    assert set(Cell({"cell": "a"}).to_json()) == {"tags", "scene", "config", "engines"}
    assert cells[1].to_json()["start"] == "locked" and cells[1].to_json()["n"] == [1]


def test_a_non_floor_engine_is_not_offered(capsys):
    assert cli.main(["study", "floor", "--help"]) == 0
    text = capsys.readouterr().out
    engines_line = text[text.index("--engines"):].split("\n")[0]
    assert "pymunk" not in engines_line and "dem-spring" in engines_line
    assert cli.main(["study", "floor", "--engines", "pymunk", "--out", "/nonexistent/x"]) == 2
    err = capsys.readouterr().err
    assert "--engines" in err and "pymunk" in err


@pytest.mark.slow
def test_tiny_floor_study_show_and_plot(tmp_path, monkeypatch):
    out = tmp_path / "floor"
    argv = ["study", "floor", "--n", "1,2,3", "--periods", "1", "--settle", "0", "--seeds", "1", "--engines", "dem",
            "--set-dem", "backend=numpy", "--only", "mu0.1,mu0.1_locked,mu0.5_roll0.01", "--jobs", "1",
            "--n-boot", "20", "--out", str(out)]
    assert cli.main(argv) == 0
    runs = pd.read_csv(out / "runs.csv")
    assert (runs["status"] == "ok").all() and len(runs) == 3 + 1 + 3
    locked = runs[runs["cell"] == "mu0.1_locked"]
    assert list(locked["n"]) == [1] and list(locked["start"]) == ["locked"]
    assert set(runs[runs["cell"] != "mu0.1_locked"]["start"]) == {"crystal"}
    assert all('"floor": true' in c for c in runs["config"])
    roll = runs[runs["cell"] == "mu0.5_roll0.01"]["config"].iloc[0]
    assert '"floor_rolling": "sds"' in roll and '"mu_roll": 0.01' in roll
    summary = pd.read_csv(out / "summary.csv")
    assert set(summary["cell"]) == {"mu0.1", "mu0.5_roll0.01"}
    n1 = pd.read_csv(out / "n1.csv")
    assert set(zip(n1["mu_floor"], n1["start"], strict=True)) >= {(0.1, "crystal"), (0.1, "locked")}
    assert np.isfinite(n1["com_radius"]).all()
    assert cli.main(argv) == 0  # resumes: nothing left to do
    assert len(pd.read_csv(out / "runs.csv")) == len(runs)
    text = show_text(out)
    assert "mu0.1" in text and "locked" in text
    figs = capture_figures(monkeypatch)
    assert cli.main(["plot", "floor", str(out)]) == 0
    assert_labelled(figs["fig_floor.png"], legend=("μ_floor = 0.1", "μ_roll = 0.01"))


def test_the_figure_names_each_engines_own_rolling_resistance_model(tmp_path, monkeypatch):
    """The legend beside mu_roll names the model that ran: Bullet's rolling friction for Bullet's rows (it said
    "(sds)", the soft engine's model, for every engine), sds for the soft engine's."""
    from studies.floor import plot_floor

    root = Path(__file__).resolve().parents[2] / "studies" / "results"
    for folder, model, other in (("floor_bullet", "Bullet's rolling friction", "sds"),
                                 ("floor", "sds", "Bullet's rolling friction")):
        copy = tmp_path / folder
        copy.mkdir()
        for p in (root / folder).iterdir():
            if p.is_file():
                (copy / p.name).write_bytes(p.read_bytes())
        figs = capture_figures(monkeypatch)
        plot_floor(copy, tmp_path / f"out_{folder}")
        labels = [t.get_text() for ax in figs["fig_floor.png"].axes if ax.get_legend()
                  for t in ax.get_legend().get_texts()]
        rolled = [t for t in labels if "μ_roll" in t]
        assert rolled and all(model in t and other not in t for t in rolled), rolled


def test_the_nc_panel_draws_an_interval_that_misses_its_nc(tmp_path, monkeypatch):
    """floor_bullet_ring's mu0.5_roll0.01 has its first crossing outside its bootstrap interval (N_c 10.0, [10.2,
    15.9]: 2 seeds, f(10) = +0.00 +- 0.32). The N_c panel draws that interval as it is; the figure failed there
    ("'yerr' must not contain negative values": errorbar's offsets from N_c)."""
    from studies.floor import plot_floor

    src = Path(__file__).resolve().parents[2] / "studies" / "results" / "floor_bullet_ring"
    copy = tmp_path / src.name
    copy.mkdir()
    for p in src.iterdir():
        if p.is_file():
            (copy / p.name).write_bytes(p.read_bytes())
    row = pd.read_csv(copy / "summary.csv").query("cell == 'mu0.5_roll0.01'").iloc[0]
    assert row.N_c < row.ci_low  # the case
    figs = capture_figures(monkeypatch)
    plot_floor(copy, tmp_path / "out")
    spans = [tuple(np.round(sorted(seg[:, 1]), 3)) for ax in figs["fig_floor.png"].axes for c in ax.collections
             for seg in getattr(c, "get_segments", lambda: [])() if len(seg) == 2 and seg[0, 0] == seg[1, 0]]
    assert tuple(np.round([row.ci_low, row.ci_high], 3)) in spans


def _floor_settings(*argv: str) -> dict:
    from studies.floor import PRESETS, floor_settings

    args = cli.build_parser().parse_args(["study", "floor", "--only", "mu0.2", *argv])
    return floor_settings(args, PRESETS["reduced"], floor_cells())


@pytest.mark.parametrize(("engine", "item", "field", "value"), [
    ("mujoco", "floor_damping=4000", "floor_damping", 4000.0),
    ("mujoco", "floor_stiffness=4e6", "floor_stiffness", 4e6),
    ("bullet", "floor_restitution=0.1", "floor_restitution", 0.1),
    ("dem", "floor_stiffness=4e6", "floor_stiffness", 4e6),
    ("dem-spring", "floor_damping_ratio=0.5", "floor_damping_ratio", 0.5),
    ("dem", "roll_stiffness_ratio=0.5", "roll_stiffness_ratio", 0.5)])
def test_the_floor_study_takes_its_engines_floor_settings_without_floor_true(engine, item, field, value):
    """Every run of the floor study is on the floor: ``--set-mujoco floor_damping=4000`` was refused ("used with
    floor=True only") unless floor=true was written beside it. Each engine's floor setting is recorded as given,
    and the short command records what the committed controlled test's longer one did (either resumes it)."""
    settings = _floor_settings("--engines", engine, f"--set-{engine}", item)
    assert settings["configs"][engine][field] == value
    longer = _floor_settings("--engines", engine, f"--set-{engine}", "floor=true", f"--set-{engine}", item)
    if engine in ("mujoco", "bullet"):  # their configs refuse a floor setting without the floor: recorded with it
        assert settings == longer
    # each cell's config over it builds (the sweep checks every cell before any run)
    entry = engines.get(engine)
    for cell in floor_cells():
        if engine in cell.config:
            config = entry.config_from_dict({**settings["configs"][engine], **cell.config[engine]})
            assert config.floor is True and getattr(config, field) == value


def test_the_committed_controlled_tests_command_records_its_folders_settings():
    import json

    folder = Path(__file__).resolve().parents[2] / "studies" / "results" / "floor_mujoco_floordamping4000"
    recorded = json.loads((folder / "settings.json").read_text())["configs"]["mujoco"]
    now = _floor_settings("--engines", "mujoco", "--set-dem", "backend=numba", "--set-mujoco", "floor_damping=4000")
    mine = now["configs"]["mujoco"]
    assert {k: mine[k] for k in recorded} == recorded


@pytest.mark.parametrize(("engine", "item"), [
    ("mujoco", "floor=false"), ("dem", "floor=false"), ("bullet", "floor=0"), ("dem-spring", "floor=maybe"),
    ("mujoco", "mu_floor=0.3"), ("dem", "mu_floor=0.3"), ("dem-spring", "mu_roll=0.01"),
    ("dem", "floor_rolling=sds"), ("bullet", "floor_rolling_friction=0.01"), ("bullet", "mu_floor=0.2"),
    ("mujoco", "floor_rolling_friction=0.01")])
def test_a_setting_that_contradicts_the_floor_study_is_refused_in_one_line(engine, item, tmp_path, capsys):
    """floor=false, or a value of a field the cells set (mu_floor, the rolling resistance), was taken and then
    silently replaced by the cell's (rows of mu_floor = 0.2 made from --set mu_floor=0.3); MuJoCo's rolling
    friction (condim 6) in rows tagged mu_roll = 0 would be another floor's. Refused before any work."""
    out = tmp_path / "out"
    argv = ["study", "floor", "--engines", engine, f"--set-{engine}", item, "--only", "mu0.2", "--n", "2",
            "--periods", "1", "--settle", "0", "--seeds", "1", "--set-dem", "backend=numpy", "--jobs", "1",
            "--out", str(out)]
    if engine != "dem":
        argv += ["--engines", engine, "dem"]  # --set-dem needs dem among --engines (dem's runs never start here)
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"--set-{engine} {item}" in err, err
    key = item.split("=")[0]
    assert key in err and ("true" in err if key == "floor" else "leave it out" in err), err
    assert not (out / "runs.csv").exists()

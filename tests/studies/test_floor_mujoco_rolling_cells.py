"""MuJoCo's rolling cells of ``swirl study floor`` (mu<m>_roll<r>: MuJoCo's rolling friction, condim 6, mu_r =
mu_roll R): the config a rolling cell gives MuJoCo, the refusal of ``--set-mujoco floor_rolling_friction``, a tiny
folder in the settings shape recorded before those cells (its rolling cells without MuJoCo) resuming as recorded,
the committed floor folders' cells read as they recorded them, and the plane's "not in this model" following the
folder's settings."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from reference_dem import Scene
from studies import cli, engines
from studies.floor import MU_ROLLS, as_recorded, floor_cells, not_recorded, study_cells
from studies.floor_plane import planned, plot_plane
from studies.labels import floor_words_of
from tests.helpers import capture_figures

RESULTS = Path(__file__).resolve().parents[2] / "studies" / "results"
#: The committed floor study folders recorded before MuJoCo's rolling cells were mapped (floor_near_nc, written at
#: ee10e78, once it is committed).
BEFORE = ("floor", "floor_bullet", "floor_bullet_ring", "floor_full", "floor_mujoco_floordamping4000",
          "floor_mujoco_impratio10", "floor_near_nc")
COMMITTED = [name for name in BEFORE if (RESULTS / name / "settings.json").exists()]
#: Every committed floor study folder (those recorded since too).
EVERY = sorted(p.parent.name for p in RESULTS.glob("*/settings.json")
               if json.loads(p.read_text()).get("study") == "floor")


def test_a_rolling_cell_gives_mujoco_its_rolling_friction_condim_6():
    mujoco, bullet = engines.get("mujoco"), engines.get("bullet")
    cells = [c for c in floor_cells() if c.tags["mu_roll"]]
    assert cells and all("mujoco" in c.engines for c in cells)
    for c in cells:
        mu, roll = c.tags["mu_floor"], c.tags["mu_roll"]
        fields = c.config["mujoco"]
        assert fields == {"floor": True, "mu_floor": mu, "floor_rolling_friction": roll * Scene().disk_radius}
        assert fields["floor_rolling_friction"] == c.config["bullet"]["floor_rolling_friction"]  # Bullet's map
        config = mujoco.config_from_dict({**mujoco.default_config().to_dict(), **fields})
        assert config.floor_condim() == 6 and config.floor_torsional_friction == 0.0
        words = mujoco.floor_words(config)
        assert "condim 6" in words and f"rolling friction μ_r = {roll * 0.6115:g} cm" in words
        assert "torsional friction μ_t = 0 (MuJoCo's least, 1e-5 cm)" in words  # torsional at its default
        assert words in floor_words_of("mujoco", pd.Series([json.dumps(config.to_dict())]))
    # without rolling resistance: condim 3 as before (1 at mu_floor = 0), the cells' fields as committed
    plain = [c for c in floor_cells() if not c.tags["mu_roll"]]
    for c in plain:
        assert c.config["mujoco"] == {"floor": True, "mu_floor": c.tags["mu_floor"]}
    assert "rolling friction" in mujoco.rolling_model and "torsional" in mujoco.rolling_model
    assert bullet.floor_settings(0.1, 0.0)["floor_rolling_friction"] == 0.0


@pytest.mark.parametrize("name", COMMITTED)
def test_each_committed_floor_folder_resumes_with_the_cells_it_recorded(name):
    """Its rolling cells list no MuJoCo (recorded before they were mapped): read as recorded, every cell of its
    settings.json is the one today's study builds, so a resume compares equal and adds no MuJoCo rolling rows."""
    folder = RESULTS / name
    stored = json.loads((folder / "settings.json").read_text())
    assert [c.to_json() for c in study_cells(folder, None)] == stored["cells"]
    rolling = [c for c in stored["cells"] if c["tags"]["mu_roll"]]
    assert rolling and all("mujoco" not in c["engines"] and "mujoco" not in c["config"] for c in rolling)
    runs = pd.read_csv(folder / "runs.csv", usecols=["engine", "mu_roll"])
    assert not ((runs["engine"] == "mujoco") & (runs["mu_roll"] > 0)).any()
    # the plane: those cells are not in the folder's MuJoCo model; its cells without rolling resistance are
    runs_cell = planned(folder, "mujoco")
    assert not any(runs_cell(0.1, r) for r in MU_ROLLS) and runs_cell(0.1, 0.0) and runs_cell(0.5, 0.0)
    assert planned(folder, "bullet")(0.1, MU_ROLLS[0]) and not runs_cell(0.0, MU_ROLLS[0])


@pytest.mark.parametrize("name", EVERY)
def test_every_committed_floor_folders_cells_are_the_ones_a_resume_builds(name):
    """Each stored cell is today's with the engines the folder recorded, and an engine the folder never recorded
    (dem_floor_bounce predates Bullet's floor) added as a whole engine is (studies.table.check_settings)."""
    stored = json.loads((RESULTS / name / "settings.json").read_text())
    built = {c.tags["cell"]: c.to_json() for c in study_cells(RESULTS / name, None)}
    for c in stored["cells"]:
        now = built[c["tags"]["cell"]]
        new = [e for e in now["engines"] if e not in stored["configs"]]
        assert [e for e in now["engines"] if e not in new] == c["engines"]
        assert {e: v for e, v in now["config"].items() if e not in new} == c["config"]


def test_as_recorded_drops_only_an_engine_the_folder_knew_and_left_out():
    grid = floor_cells()
    stored = {"configs": {e: {} for e in engines.with_floor()}, "cells": [c.to_json() for c in grid]}
    assert as_recorded(grid, stored) == grid  # today's folder: as built
    old = json.loads(json.dumps(stored))
    for c in old["cells"]:
        if c["tags"]["mu_roll"]:
            c["engines"].remove("mujoco")
            del c["config"]["mujoco"]
    assert [c.to_json() for c in as_recorded(grid, old)] == old["cells"]
    # an engine the folder never recorded (no config of it: a floor mode added since) is not dropped: it joins
    # (studies.table.check_settings' new engine), as before
    unknown = {**old, "configs": {e: {} for e in engines.with_floor() if e != "mujoco"}}
    assert as_recorded(grid, unknown) == grid
    assert as_recorded(grid, None) == grid and as_recorded(grid, {"cells": "x"}) == grid
    held = not_recorded(as_recorded(grid, old), ["mujoco", "dem"], "mu0.1_roll0.01,mu0.1")
    assert held == {"mujoco": ["mu0.1_roll0.01"]}


def _old_shape(out: Path) -> None:
    """``out/settings.json`` in the shape of the folders recorded before MuJoCo's rolling cells."""
    path = out / "settings.json"
    settings = json.loads(path.read_text())
    for c in settings["cells"]:
        if c["tags"]["mu_roll"]:
            c["engines"].remove("mujoco")
            c["config"].pop("mujoco")
    path.write_text(json.dumps(settings, indent=2, sort_keys=True) + "\n")


def test_a_folder_of_the_old_settings_shape_resumes_without_mujoco_rolling_rows(tmp_path, capsys):
    out = tmp_path / "floor"
    base = ["study", "floor", "--n", "2", "--periods", "1", "--settle", "0", "--seeds", "1", "--set-dem",
            "backend=numpy", "--jobs", "1", "--n-boot", "10", "--out", str(out)]
    assert cli.main([*base, "--engines", "dem", "--only", "mu0.1_roll0.01"]) == 0
    _old_shape(out)
    settings, runs = (out / "settings.json").read_bytes(), (out / "runs.csv").read_bytes()
    capsys.readouterr()
    # the same command, and one asking for MuJoCo's rolling cell: no settings refusal, nothing run, one note
    assert cli.main([*base, "--engines", "dem", "--only", "mu0.1_roll0.01"]) == 0
    assert "0 runs to do" in capsys.readouterr().err
    assert cli.main([*base, "--engines", "dem", "mujoco", "--only", "mu0.1_roll0.01", "--estimate"]) == 0
    err = capsys.readouterr().err
    assert "0 runs to do" in err and "other settings" not in err
    note = [line for line in err.splitlines() if line.startswith("note:") and "mujoco" in line]
    assert len(note) == 1 and "mu0.1_roll0.01" in note[0] and "new --out folder" in note[0], err
    assert (out / "settings.json").read_bytes() == settings and (out / "runs.csv").read_bytes() == runs
    # MuJoCo's cell without rolling resistance is still planned there
    assert cli.main([*base, "--engines", "mujoco", "--only", "mu0.1", "--estimate"]) == 0
    assert "1 runs to do" in capsys.readouterr().err
    # MuJoCo's rolling friction by hand in that folder would run in rows tagged mu_roll = 0: refused in one line
    assert cli.main([*base, "--engines", "mujoco", "dem", "--only", "mu0.1", "--set-mujoco",
                     "floor_rolling_friction=0.006"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--set-mujoco floor_rolling_friction=0.006" in err[0] and "leave it out" in err[0]
    assert (out / "runs.csv").read_bytes() == runs
    # a new folder has MuJoCo's rolling cell (planned, not run here)
    fresh = tmp_path / "fresh"
    assert cli.main([*base[:-1], str(fresh), "--engines", "mujoco", "--only", "mu0.1_roll0.01", "--estimate"]) == 0
    assert "1 runs to do" in capsys.readouterr().err and not fresh.exists()


def test_the_refusal_of_mujocos_rolling_friction_says_where_it_would_run(tmp_path, capsys):
    out = tmp_path / "f"
    assert cli.main(["study", "floor", "--engines", "mujoco", "--set-mujoco", "floor_rolling_friction=0.01",
                     "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert ("--set-mujoco floor_rolling_friction=0.01: the floor study's cells set floor_rolling_friction "
            "(0.001223, 0.006115; choose cells with --only)") in err[0]
    assert "run in the rows of the others, tagged otherwise; leave it out" in err[0]
    assert not out.exists()


def _summary_folder(path: Path, settings: dict | None, rows: list[dict]) -> Path:
    path.mkdir(parents=True)
    if settings is not None:
        (path / "settings.json").write_text(json.dumps({"study": "floor", **settings}))
    (path / "runs.csv").write_text("")
    base = {"cell": "", "engine": "mujoco", "seeds": 2, "n_min": 10, "f_at_n_min": 3.0, "n_max": 37,
            "f_at_n_max": -0.5, "f_26": 2.6, "f_26_err": 0.1, "f_37": -0.5, "f_37_err": 0.02, "N_c": 33.5,
            "ci_low": 33.0, "ci_high": 34.0}
    pd.DataFrame([{**base, **r} for r in rows]).to_csv(path / "summary.csv", index=False)
    return path


def _texts(fig) -> list[str]:
    return [t.get_text() for ax in fig.axes for t in ax.texts]


def test_the_plane_marks_mujocos_rolling_cells_by_the_folders_settings(tmp_path, monkeypatch):
    """A folder with MuJoCo's rolling rows draws them (no "not in this model" there); one whose settings record its
    rolling cells without MuJoCo still says "not in this model" in them, and "not run" where they list MuJoCo."""
    today = [c.to_json() for c in floor_cells()]
    rows = [{"mu_floor": 0.1, "mu_roll": 0.0}, {"mu_floor": 0.1, "mu_roll": 0.01}]
    new = _summary_folder(tmp_path / "new" / "floor", {"cells": today}, rows)
    figs = capture_figures(monkeypatch)
    plot_plane(new, tmp_path)
    texts = _texts(figs["fig_floor_plane.png"])
    drawn = [t for t in texts if t.startswith("N_c 33.5")]
    assert len(drawn) == 2  # both cells of the rows, the rolling one among them
    cells = len(floor_cells()) // 2  # placement cells of the grid
    blank = [t for t in texts if t in ("not run", "not in this\nmodel")]
    # the grid's cells without rows: not run, but for the frictionless floor's rolling ones
    assert blank.count("not in this\nmodel") == len(MU_ROLLS) and blank.count("not run") == cells - 2
    old = json.loads(json.dumps(today))
    for c in old:
        if c["tags"]["mu_roll"]:
            c["engines"].remove("mujoco")
            c["config"].pop("mujoco")
    lacking = _summary_folder(tmp_path / "old" / "floor", {"cells": old}, rows[:1])
    figs = capture_figures(monkeypatch)
    plot_plane(lacking, tmp_path)
    blank = [t for t in _texts(figs["fig_floor_plane.png"]) if t in ("not run", "not in this\nmodel")]
    rolling = sum(1 for c in floor_cells() if c.tags["mu_roll"] and c.start is None)
    assert blank.count("not in this\nmodel") == len(MU_ROLLS) + rolling
    assert blank.count("not run") == cells - 1 - rolling
    # no settings at all: today's map (every rolling cell on a rough floor could run)
    bare = _summary_folder(tmp_path / "bare" / "floor", None, rows[:1])
    assert planned(bare, "mujoco")(0.1, 0.01) and not planned(bare, "mujoco")(0.0, 0.01)

"""swirl study floor at floor frictions off its grid (``--only mu0.15``): the name's rule and its one-line refusal,
the cells appended after the grid's in settings.json (the grid and the committed folders' settings unchanged), a
changed stored cell still refused, and a tiny folder grown by two such cells end to end."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pandas as pd
import pytest

from studies import cli
from studies.floor import MU_FLOORS, as_recorded, floor_cells, parse_cell, study_cells
from studies.table import TableError, check_settings

COMMITTED = Path(__file__).resolve().parents[2] / "studies" / "results" / "floor"


def test_a_cell_name_at_another_floor_friction():
    assert parse_cell("mu0.15") == (0.15, 0.0)
    assert parse_cell("mu0.125_locked") == (0.125, 0.0)
    assert parse_cell("mu0.15_roll0.002") == (0.15, 0.002)
    assert parse_cell("mu1") == (1.0, 0.0)
    assert parse_cell("flat") is None  # not of the form: left to the grid's "unknown cell" message
    for bad in ("mu1.5", "mu0.150", "mu0_roll0.002", "mu0.15_roll0.003", "mu0.1.2", "mu-0.1"):
        if bad == "mu-0.1":
            assert parse_cell(bad) is None
            continue
        with pytest.raises(ValueError, match=r"--only .*0 <= m <= 1"):
            parse_cell(bad)


@pytest.mark.parametrize("name", ["mu1.5", "mu0.150"])
def test_a_floor_friction_out_of_range_is_one_line_naming_only(name, tmp_path, capsys):
    out = tmp_path / "f"
    assert cli.main(["study", "floor", "--engines", "dem", "--only", name, "--out", str(out)]) == 2
    # the first-use note of an uncompiled kernel (studies.first_note) may come first: a note, not the error
    err = [line for line in capsys.readouterr().err.strip().splitlines() if not line.startswith("note:")]
    assert len(err) == 1 and f"--only {name}" in err[0] and "0 <= m <= 1" in err[0], err
    assert not out.exists()  # before any work


def test_other_floor_frictions_follow_the_grid_and_stay(tmp_path):
    grid = floor_cells()
    assert sorted({c.tags["mu_floor"] for c in grid}) == sorted(MU_FLOORS)  # the grid itself is unchanged
    folder = tmp_path / "f"
    folder.mkdir()
    shutil.copy(COMMITTED / "settings.json", folder / "settings.json")
    stored = json.loads((folder / "settings.json").read_text())
    # the committed folder's first cells are the grid's as it recorded them (its rolling cells without MuJoCo, recorded
    # before MuJoCo's were mapped: studies.floor.as_recorded), so its resume compares equal; the rest are off it
    assert stored["cells"][:len(grid)] == [c.to_json() for c in as_recorded(grid, stored)]
    differ = [(o["tags"]["cell"], sorted(set(n.engines) - set(o["engines"])))
              for o, n in zip(stored["cells"], grid, strict=False) if o != n.to_json()]
    rolling = [c.tags["cell"] for c in grid if c.tags["mu_roll"]]
    assert differ == [(cell, ["mujoco"]) for cell in rolling] and rolling
    assert all(c["tags"]["mu_floor"] not in MU_FLOORS for c in stored["cells"][len(grid):])
    assert [c.to_json() for c in study_cells(folder, None)] == stored["cells"]
    stored["cells"] = stored["cells"][:len(grid)]  # the grid's folder, before any other floor friction
    (folder / "settings.json").write_text(json.dumps(stored))
    assert [c.to_json() for c in study_cells(folder, "mu0.1,mu0.5_locked")] == stored["cells"]
    cells = study_cells(folder, "mu0.15,mu0.1")
    assert [c.tags["cell"] for c in cells[len(grid):]] == ["mu0.15", "mu0.15_locked"]
    assert [c.to_json() for c in cells[:len(grid)]] == stored["cells"]
    assert cells[len(grid)].config["dem"]["mu_floor"] == 0.15 and cells[len(grid) + 1].start == "locked"
    # recorded: a later run without --only keeps them, and a new one comes after them
    stored["cells"] = [c.to_json() for c in cells]
    (folder / "settings.json").write_text(json.dumps(stored))
    assert [c.tags["cell"] for c in study_cells(folder, None)][len(grid):] == ["mu0.15", "mu0.15_locked"]
    assert [c.tags["cell"] for c in study_cells(folder, "mu0.125")][len(grid):] == [
        "mu0.15", "mu0.15_locked", "mu0.125", "mu0.125_locked"]


def test_settings_may_gain_cells_at_their_end_only(tmp_path):
    cell = {"tags": {"cell": "a"}, "config": {"dem": {"mu_floor": 0.1}}}
    new = {"tags": {"cell": "b"}, "config": {"dem": {"mu_floor": 0.15}}}
    check_settings(tmp_path, {"study": "x", "cells": [cell]})
    write = check_settings(tmp_path, {"study": "x", "cells": [cell, new]}, extend=("cells",), defer=True)
    assert json.loads((tmp_path / "settings.json").read_text())["cells"] == [cell]  # deferred: nothing yet
    write()
    assert json.loads((tmp_path / "settings.json").read_text())["cells"] == [cell, new]
    changed = {**cell, "config": {"dem": {"mu_floor": 0.2}}}
    for cells in ([changed, new, new], [new, cell], [cell]):  # a stored cell changed, moved or left out
        with pytest.raises(TableError, match="other settings"):
            check_settings(tmp_path, {"study": "x", "cells": cells}, extend=("cells",))
    with pytest.raises(TableError, match="other settings"):  # without extend, as before
        check_settings(tmp_path, {"study": "x", "cells": [cell, new, changed]})


@pytest.mark.slow
def test_a_folder_grows_by_other_floor_frictions_and_resumes(tmp_path, capsys):
    out = tmp_path / "floor"
    base = ["study", "floor", "--n", "1", "--periods", "1", "--settle", "0", "--seeds", "1", "--engines", "dem",
            "--set-dem", "backend=numpy", "--jobs", "1", "--n-boot", "10", "--out", str(out)]
    assert cli.main([*base, "--only", "mu0.15"]) == 0
    assert cli.main([*base, "--only", "mu0.125_locked"]) == 0
    assert cli.main([*base, "--only", "mu0.1"]) == 0  # a grid cell, in a folder that records the others
    runs = pd.read_csv(out / "runs.csv")
    assert sorted(runs["cell"]) == ["mu0.1", "mu0.125_locked", "mu0.15"]
    assert list(runs.loc[runs["cell"] == "mu0.15", "mu_floor"]) == [0.15]
    assert '"mu_floor": 0.15' in runs.loc[runs["cell"] == "mu0.15", "config"].iloc[0]
    cells = [c["tags"]["cell"] for c in json.loads((out / "settings.json").read_text())["cells"]]
    assert cells[-4:] == ["mu0.15", "mu0.15_locked", "mu0.125", "mu0.125_locked"]
    capsys.readouterr()
    assert cli.main([*base, "--only", "mu0.15,mu0.125_locked,mu0.1"]) == 0
    assert "0 runs to do" in capsys.readouterr().err
    assert len(pd.read_csv(out / "runs.csv")) == len(runs)


@pytest.mark.slow
def test_the_figures_show_the_cells_off_the_grid(tmp_path, monkeypatch):
    """fig_floor.png's N_c panel, its f(N) keys and fig_floor_plane.png's panels have the committed folder's cells
    at mu_floor 0.125, 0.15 and 0.175 (the plane's f and N_c panels had the grid's ticks only), each floor
    friction its own colour."""
    from studies.floor import plot_floor
    from tests.helpers import keep_figures_unrendered

    figures = keep_figures_unrendered(monkeypatch)
    plot_floor(COMMITTED, out=tmp_path)
    axes = [ax for fig in figures for ax in fig.axes]
    fine = {"0.125", "0.15", "0.175"}
    ticked = [ax.get_title() for ax in axes if fine <= {t.get_text() for t in ax.get_xticklabels()}]
    # dem's and dem-spring's N_c panels in fig_floor.png, their N_c and f panels in fig_floor_plane.png
    assert sum(t.startswith("N_c with") for t in ticked) == 2, ticked
    curves = [t for t in ticked if " against floor friction" in t or "f at the paper's N" in t]
    assert sorted(t.split(":")[0] for t in curves) == ["dem", "dem", "dem-spring", "dem-spring"], ticked
    plane = [ax for ax in axes if "colour: the cell against the experiment" in ax.get_title()]
    assert all({"0.125", "0.15", "0.175"} <= {t.get_text() for t in ax.get_xticklabels()} for ax in plane)
    keys = [t.get_text() for ax in axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    # A key starts with the floor friction, then the floor contact's words (studies.floor labels them).
    assert any(re.match(r"μ_floor = 0\.15\b(?!\d)", k) for k in keys), keys
    colours = {re.match(r"μ_floor = [0-9.]+", c.get_label()).group(0): c.lines[0].get_color()
               for ax in axes for c in ax.containers
               if c.get_label().startswith("μ_floor = ") and "no rolling resistance" in c.get_label()}
    assert {"μ_floor = 0.125", "μ_floor = 0.15", "μ_floor = 0.175", "μ_floor = 0.1"} <= set(colours), colours
    assert len(set(colours.values())) == len(colours), colours

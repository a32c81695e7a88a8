"""The floor-contact diagnostic of a floor study folder (studies.floor_airborne): it samples the physics the
folder's rows ran (their recorded config), and refuses bad input in one line."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from studies.floor_airborne import folder_config, main
from swirl_mujoco import MujocoConfig
from tests.docs.readme_tables import RESULTS


@pytest.mark.parametrize("folder", ["floor", "floor_mujoco_impratio10", "floor_mujoco_floordamping4000"])
def test_the_sampled_config_is_the_one_the_folders_rows_ran(folder):
    config, mu = folder_config(RESULTS / folder, "mu0.2")
    rows = pd.read_csv(RESULTS / folder / "runs.csv").query("engine == 'mujoco' and cell == 'mu0.2'")
    assert len(rows) and mu == 0.2
    defaults = MujocoConfig().to_dict()
    for recorded in map(json.loads, rows.config):
        # rows made before a field existed ran it at its default (MujocoConfig.condim, added later: None)
        assert recorded == {k: v for k, v in config.items() if k in recorded}
        assert all(config[k] == defaults[k] for k in set(config) - set(recorded))
    sampled = pd.read_csv(RESULTS / folder / "airborne.csv").query("cell == 'mu0.2'")
    assert len(sampled) and all(json.loads(c) == config for c in sampled.config)


def test_bad_input_is_one_line_with_exit_status_2(tmp_path, capsys):
    assert main([str(RESULTS / "floor"), "mu0.2"]) == 2  # no N
    assert main([str(RESULTS / "floor"), "mu0.2", "0"]) == 2
    assert main([str(tmp_path), "mu0.2", "26"]) == 2  # not a study folder
    assert main([str(RESULTS / "floor"), "mu7", "26"]) == 2  # no such cell: nothing sampled
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 4 and "FOLDER" in lines[2] and "CELL" in lines[3] and "mu7" in lines[3]

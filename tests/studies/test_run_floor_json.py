"""``swirl run`` on a floor prints the floor study's floor-contact observables (airborne_fraction [-], max_hop,
max_floor_penetration, mean_floor_penetration [cm]), coded once in ``reference_dem.floor_contact``; ``--json``
carries their keys on every run (null off the floor, so the key set is fixed). A short MuJoCo run of 4 spheres."""

from __future__ import annotations

import json
import math

import pytest

from reference_dem import Trajectory
from reference_dem import floor_contact as floor
from studies import cli
from studies.run import FLOOR_KEYS, RUN_JSON_KEYS

pytest.importorskip("mujoco")

RUN = ["run", "--engine", "mujoco", "--n", "4", "--periods", "2", "--settle", "0.5", "--inertia-factor", "0.4"]
FLOOR = ["--set", "floor=true", "--set", "mu_floor=0.1"]


def _json(capsys, argv: list[str]) -> dict:
    assert cli.main(argv) == 0
    out = capsys.readouterr().out
    got = json.loads(out)
    assert list(got) == [*RUN_JSON_KEYS, *(["out"] if "--out" in argv else [])]
    return got


def test_the_json_keys_carry_the_floor_studys_columns():
    from studies.sweep_task import FLOOR_COLUMNS

    assert tuple(FLOOR_KEYS) == floor.KEYS == tuple(FLOOR_COLUMNS)
    assert set(FLOOR_KEYS) <= set(RUN_JSON_KEYS) and len(set(RUN_JSON_KEYS)) == len(RUN_JSON_KEYS)


def test_a_floor_run_prints_the_shared_floor_contact_of_its_trajectory(tmp_path, capsys):
    path = tmp_path / "run.npz"
    stored = _json(capsys, [*RUN, *FLOOR, "--json", "--out", str(path)])
    want = floor.floor_contact(Trajectory.load(path))  # the shared function on the very trajectory of the run
    for key in FLOOR_KEYS:
        assert isinstance(stored[key], float) and math.isfinite(stored[key]), (key, stored[key])
        assert stored[key] == want[key], key
    assert 0 <= stored["airborne_fraction"] <= 1 and stored["mean_floor_penetration"] > 0
    assert stored["max_floor_penetration"] >= stored["mean_floor_penetration"]
    # Without --out the run keeps its last frame only: the floor record the run made over its measured frames
    # (info["floor_contact"]), the same frames' heights summed frame by frame.
    streamed = _json(capsys, [*RUN, *FLOOR, "--json"])
    for key in FLOOR_KEYS:
        assert streamed[key] == pytest.approx(stored[key], rel=1e-12), key
    assert cli.main([*RUN, *FLOOR]) == 0
    text = capsys.readouterr().out
    lines = {ln.split()[0]: ln for ln in text.splitlines() if ln.startswith("  ") and ln.split()}
    assert lines["airborne"].endswith(" fraction") and f"{stored['airborne_fraction']: .5g}" in lines["airborne"]
    for first, key in (("highest", "max_hop"), ("deepest", "max_floor_penetration"),
                       ("mean", "mean_floor_penetration")):
        assert lines[first].endswith(" cm") and f"{stored[key]: .5g}" in lines[first], (key, lines[first])


def test_a_planar_run_has_the_floor_keys_as_null(capsys):
    got = _json(capsys, [*RUN, "--json"])
    assert all(got[key] is None for key in FLOOR_KEYS) and got["f"] is not None
    assert cli.main(RUN) == 0
    assert "floor penetration" not in capsys.readouterr().out


def test_run_help_names_the_floor_keys(capsys):
    assert cli.main(["run", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert all(key in text for key in FLOOR_KEYS) and "null in --json for a run without a floor" in text

"""MuJoCo's contact words follow the condim its model was built with (condim 1 at mu = 0 is frictionless, not
the friction cone), a stored config written before ``MujocoConfig.condim`` existed reads back as the condim 3 it
ran, and a row whose words depend on its Scene keeps them through ``studies.tools.relabel``."""

from __future__ import annotations

import csv
import io
import json
import re

import pytest

pytest.importorskip("mujoco", reason="engine 'mujoco' needs the optional package mujoco: pip install 'swirl[mujoco]'")

from reference_dem import Scene  # noqa: E402
from studies.sweep import upgrade_cells  # noqa: E402
from studies.sweep_task import Task, contact_words, run_task  # noqa: E402
from studies.tools.relabel import relabelled  # noqa: E402
from swirl_mujoco import MujocoConfig  # noqa: E402
from swirl_mujoco.model import mjcf  # noqa: E402

CONE = "regularised friction cone"
FRICTIONLESS = "frictionless (condim 1: no friction rows)"
PARAMS = {"disk": (1.0, 1.0), "wall": (1.0, 1.0)}


def _built_condims(scene: Scene, config: MujocoConfig) -> dict[str, int]:
    """The condim of disk 0's geom and of wall capsule 0 in the MJCF the engine runs (explicit pairs aside)."""
    text = mjcf(scene, config, PARAMS)
    disk = re.search(r'<geom name="g0"[^>]*condim="(\d)"', text)
    wall = re.search(r'<geom name="w0"[^>]*condim="(\d)"', text)
    return {"disk": int(disk.group(1)), "wall": int(wall.group(1))}


@pytest.mark.parametrize("mu_disk, mu_wall", [(0.0, 0.0), (0.0, 0.5), (0.5, 0.0), (0.5, 0.5)])
@pytest.mark.parametrize("config", [MujocoConfig(), MujocoConfig(condim=3), MujocoConfig(floor=True)],
                         ids=["auto", "condim3", "floor"])
def test_contact_words_name_each_kinds_condim_as_built(mu_disk, mu_wall, config):
    scene = Scene(n=3, mu_disk=mu_disk, mu_wall=mu_wall)
    built = _built_condims(scene, config)
    words = contact_words("mujoco", config.to_dict(), scene)
    if built["disk"] == built["wall"]:
        assert (CONE in words) == (built["disk"] == 3) and (FRICTIONLESS in words) == (built["disk"] == 1), words
    else:  # each kind named with its own condim
        for kind in ("disk", "wall"):
            assert f"disk-{kind} {CONE if built[kind] == 3 else FRICTIONLESS}" in words, words
    # The floor's own clause (studies' floor labels) names the floor geom's condim; the disks' and wall's
    # words are the part before it.
    planar, _, floor = words.partition("; floor: ")
    assert ("condim 1" in planar) == (1 in built.values()), words
    if config.floor:
        floor_condim = re.search(r'<geom name="floor"[^>]*condim="(\d)"', mjcf(scene, config, PARAMS))
        assert floor and f"condim {floor_condim.group(1) if floor_condim else 3}" in floor, words


def test_a_sweep_row_at_mu_0_says_frictionless_and_keeps_it_through_relabel():
    # The runs.csv cell of a row that ran condim 1 (mu = 0 on both kinds): it said "regularised friction cone".
    task = Task(engine="mujoco", config=MujocoConfig().to_dict(), points=((2, 0),), periods=0.02, settle=0.0,
                scene={"mu_disk": 0.0, "mu_wall": 0.0})
    (row,) = run_task(task)
    assert row["status"] == "ok", row["status"]
    assert row["contact_model"] == f"soft constraints, {FRICTIONLESS}, no tangential spring (MuJoCo)"
    # Its config (condim None) does not say which condim ran: the words written with the row's Scene are its
    # record, so relabel (which sees the row only) leaves them; a condim-3 row with the cone words stays too.
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["engine", "config", "contact_model"])
    writer.writerow(["mujoco", row["config"], row["contact_model"]])
    writer.writerow(["mujoco", json.dumps(MujocoConfig(condim=3).to_dict()), contact_words("mujoco", {"condim": 3})])
    text = buf.getvalue()
    assert relabelled(text) == (text, {})


def test_a_stored_config_without_condim_reads_back_as_the_condim_3_it_ran():
    # Written before the field (commit d5eaf95): every disk-disk and disk-wall contact ran condim 3, MuJoCo's
    # least friction at mu = 0. It read back as today's automatic choice, condim 1 at mu = 0.
    old = {k: v for k, v in MujocoConfig().to_dict().items() if k != "condim"}
    frictionless = Scene(n=3, mu_disk=0.0, mu_wall=0.0)
    config = MujocoConfig.from_dict(old)
    assert config.condim == 3
    assert config.contact_condims(frictionless) == {"disk": 3, "wall": 3} == _built_condims(frictionless, config)
    assert contact_words("mujoco", old, frictionless) == contact_words("mujoco", old) == \
        "soft constraints, regularised friction cone, no tangential spring (MuJoCo)"
    # The floor model has always run condim 3 there and refuses the field: a stored floor config keeps None.
    floor = MujocoConfig.from_dict({**old, "floor": True})
    assert floor.condim is None and floor.contact_condims(frictionless) == {"disk": 3, "wall": 3}
    # Today's configs round-trip as they are.
    for today in (MujocoConfig(), MujocoConfig(condim=1), MujocoConfig(condim=3)):
        assert MujocoConfig.from_dict(today.to_dict()) == today


def test_a_stored_sweep_without_condim_refuses_todays_default_only_where_it_builds_another_model():
    old = {k: v for k, v in MujocoConfig().to_dict().items() if k != "condim"}
    # At mu = 0 the old condim 3 and today's condim 1 differ: the stored request says 3 (a resume with today's
    # default is refused as a changed setting, one with --set-mujoco condim=3 resumes as run).
    at_zero = upgrade_cells({"engines": {"mujoco": old}, "scene": {"mu_disk": 0.0}})
    assert at_zero["engines"]["mujoco"]["condim"] == 3
    # Where every cell has friction, both build condim 3: no condim recorded, today's value is added on resume.
    assert "condim" not in upgrade_cells({"engines": {"mujoco": old}})["engines"]["mujoco"]
    grid = {"configs": {"mujoco": old}, "cells": [{"tags": {}, "scene": {"inertia_factor": 0.4}, "config": {}},
                                                  {"tags": {}, "scene": {"mu_wall": 0.0}, "config": {}}]}
    assert upgrade_cells(grid)["configs"]["mujoco"]["condim"] == 3


def test_swirl_run_names_the_condim_it_ran(capsys):
    from studies.cli import main

    assert main(["run", "--engine", "mujoco", "--n", "2", "--mu-disk", "0", "--mu-wall", "0.5", "--periods",
                 "0.02", "--settle", "0"]) == 0
    header = next(line for line in capsys.readouterr().out.splitlines() if line.startswith("engine mujoco"))
    assert f"disk-disk {FRICTIONLESS}, disk-wall {CONE}" in header, header

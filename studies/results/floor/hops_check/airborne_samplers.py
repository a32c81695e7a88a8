"""MuJoCo's airborne fraction two ways at the same samples: the diagnostic's contact list and the core's heights.

``studies/results/floor/airborne.csv`` (``python -m studies.floor_airborne``, i.e.
``studies.mujoco_floor_sensitivity.floor_contact_sample``: the floor folder's MuJoCo config of cell mu0.2, seed 0,
400 samples 5 steps apart after 3 periods) counts a sphere airborne when MuJoCo's contact list holds no floor
contact of it. ``reference_dem.floor_contact`` (the floor study's ``airborne_fraction`` column) counts it airborne
when its centre is above touching, z - r > 0. This replays that diagnostic and reads, at each sample, (1) the
contact list as the diagnostic does, (2) the contact list of a copy of the state after ``mj_forward`` (collisions
of the positions read now, the run itself untouched), (3) the core's record of the heights. ``mj_step`` finds the
contacts before it integrates, so (1) describes the positions one step before the ones read.

Run from the repository root: ``PYTHONPATH=$PWD python studies/results/floor/hops_check/airborne_samplers.py``;
writes ``airborne_samplers.json`` beside it.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np

from reference_dem import Scene
from reference_dem.floor_contact import FloorContact
from reference_dem.placement import initial_state
from studies.floor_airborne import folder_config
from studies.mujoco_floor_sensitivity import AIR_EVERY, AIR_SAMPLES, AIR_SETTLE
from studies.table import git_revision
from swirl_mujoco import MujocoConfig
from swirl_mujoco.engine import MujocoSystem

HERE = Path(__file__).resolve().parent


def airborne(system: MujocoSystem, data, floor: int, n: int) -> float:
    """The fraction of spheres without a floor contact in ``data``'s contact list (the diagnostic's count)."""
    geoms = np.asarray(data.contact.geom[: data.ncon]).reshape(-1, 2)
    touching = geoms[(geoms == floor).any(axis=1)].max(axis=1)
    return 1.0 - len(set(system.model.geom_bodyid[touching].tolist())) / n


def replay(cell: str, n: int) -> dict:
    import mujoco

    config, _ = folder_config(HERE.parent, cell)
    scene, cfg = Scene(n=n, inertia_factor=0.4), MujocoConfig(**config)
    system = MujocoSystem(scene, cfg)
    system.set(*initial_state(scene, 0))
    system.step(round(AIR_SETTLE * scene.period / cfg.dt))
    floor = system.model.geom("floor").id
    listed, now, heights = [], [], FloorContact(scene.disk_radius)
    for _ in range(AIR_SAMPLES):
        system.step(AIR_EVERY)
        listed.append(airborne(system, system.data, floor, n))
        fresh = copy.copy(system.data)
        mujoco.mj_forward(system.model, fresh)
        now.append(airborne(system, fresh, floor, n))
        heights.add(system.disks()[0][:, 2])
    return {"cell": cell, "n": n, "seed": 0, "contact_list": float(np.mean(listed)),
            "contact_list_after_mj_forward": float(np.mean(now)), **heights.result()}


if __name__ == "__main__":
    rows = [replay("mu0.2", n) for n in (26, 37)]
    (HERE / "airborne_samplers.json").write_text(json.dumps({"rows": rows, "git_rev": git_revision()}, indent=1)
                                                 + "\n")
    print(json.dumps(rows, indent=1))

"""How often MuJoCo's spheres touch the floor in a floor study folder's set-up (a diagnostic beside its rows).

The floor results page reads MuJoCo's weaker floor as its spheres being off the floor much of the time
(``studies/results/mujoco_floor_sensitivity/airborne.csv``, that scan's settings at dt = 3e-4 s). This samples
the same quantity with a floor study folder's own MuJoCo settings (``settings.json``: the folder's engine config
with the cell's floor fields, ``Scene(inertia_factor=0.4)``, the study's dt), so a controlled test (e.g.
``studies/results/floor_mujoco_impratio10``) can be compared with the default floor at the same cell:
``studies.mujoco_floor_sensitivity.floor_contact_sample`` (seed 0, crystal placement, 400 samples 5 steps
apart after 3 periods). Written to ``FOLDER/airborne.csv``: cell, mu_floor, n, seed, airborne_fraction (the
fraction of sphere-samples without a floor contact), mean_height, height_p99, max_height (the centre's height
above touching [cm]), the config as run and the git revision.

Floor study rows made since the floor-contact columns exist carry ``airborne_fraction`` themselves (the sphere
centres' heights, z - r > 0, at the run's frames: ``reference_dem.floor_contact``); this sampler's contact list is
filled before MuJoCo integrates, so it describes the state one step before the heights it reads
(``studies/results/floor/hops_check/README.md``: 0.2-0.5 points more airborne at the same samples).

Run: ``python -m studies.floor_airborne FOLDER CELL N [N ...]``, e.g. ``python -m studies.floor_airborne
studies/results/floor_mujoco_impratio10 mu0.2 26 37``; rows already in the file are kept (one per cell and N).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pandas as pd

from reference_dem.atomic import save_csv
from studies.table import git_revision
from swirl_mujoco.engine import ENGINE_NAME

KEY = ["cell", "n"]


def folder_config(folder: Path, cell: str) -> tuple[dict, float]:
    """The MuJoCo config (``to_dict`` fields) the folder's rows of ``cell`` ran with (the folder's stored engine
    config with the cell's floor fields, ``settings.json``) and the cell's mu_floor [-]."""
    settings = json.loads((Path(folder) / "settings.json").read_text())
    cells = [c for c in settings["cells"] if c["tags"]["cell"] == cell and ENGINE_NAME in c["config"]]
    if not cells:
        raise ValueError(f"{folder}: no MuJoCo cell {cell!r} in settings.json")
    config = {**settings["configs"][ENGINE_NAME], **cells[0]["config"][ENGINE_NAME]}
    return config, float(cells[0]["tags"]["mu_floor"])


def sample(folder: Path, cell: str, ns: list[int]) -> pd.DataFrame:
    """``FOLDER/airborne.csv`` with the rows of ``cell`` at each of ``ns`` added (the ones missing)."""
    from reference_dem import Scene
    from studies.mujoco_floor_sensitivity import floor_contact_sample
    from swirl_mujoco import MujocoConfig

    path = Path(folder) / "airborne.csv"
    done = pd.read_csv(path) if path.exists() else pd.DataFrame(columns=KEY)
    config, mu = folder_config(folder, cell)
    for n in ns:
        if ((done["cell"].astype(str) == cell) & (done["n"].astype(int) == n)).any():
            continue
        row = {"cell": cell, "mu_floor": mu, "n": n, "seed": 0,
               **floor_contact_sample(Scene(n=n, inertia_factor=0.4), MujocoConfig(**config)),
               "config": json.dumps(config, sort_keys=True), "git_rev": git_revision()}
        print(row, flush=True)
        done = pd.DataFrame([row]) if done.empty else pd.concat([done, pd.DataFrame([row])], ignore_index=True)
        save_csv(done, path, index=False)
    return done


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    try:
        folder, cell, ns = Path(args[0]), args[1], [int(a) for a in args[2:]]
        if not ns or min(ns) < 1:
            raise ValueError
    except (IndexError, ValueError):
        print("usage: python -m studies.floor_airborne FOLDER CELL N [N ...] (N: integers >= 1)", file=sys.stderr)
        return 2
    if not (folder / "settings.json").exists():
        print(f"FOLDER {folder}: no settings.json (a floor study folder)", file=sys.stderr)
        return 2
    try:
        sample(folder, cell, ns)
    except ValueError as exc:
        print(f"CELL: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

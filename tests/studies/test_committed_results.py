"""The committed study tables (studies/results/full, ablation, phase) load, are complete (issue 5
regression), and still resume and plot although they predate columns added since (issue 11)."""

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from reference_dem import Trajectory
from studies import reversal
from studies.cli import main
from studies.figures import engine_style
from studies.sweep_task import FLOOR_COLUMNS
from tests.helpers import assert_labelled, capture_figures, figure_content

RESULTS = Path(__file__).resolve().parents[2] / "studies" / "results"
FULL = RESULTS / "full"
#: Columns added to the study tables after the committed folders were written.
ADDED_SINCE = {"measured_s", "contact_model", "start", "engine_code", "physics"}
#: Engines whose rows in the full study are still being added: their rows must be planned points, every N
#: present with all seeds; the others must be complete. None today (bullet completed N = 1-42 in issue 30); an
#: engine whose long runs are added in several sessions goes here until its last N lands.
PARTIAL: set[str] = set()


def test_full_study_table_is_complete():
    settings = json.loads((FULL / "settings.json").read_text())
    assert settings["n"] == list(range(1, 43)) and len(settings["seeds"]) >= 4 and settings["periods"] >= 50
    df = pd.read_csv(FULL / "runs.csv")
    assert [c for c in reversal.COLUMNS if c in df.columns] == list(df.columns)
    assert set(reversal.COLUMNS) - set(df.columns) <= ADDED_SINCE
    # The three contact models of the main study (dem-spring added by issue 12), mujoco (issue 22), box2d (21),
    # bullet (30).
    assert set(settings["engines"]) == {"dem", "pymunk", "dem-spring", "mujoco", "box2d", "bullet"}
    complete = set(settings["engines"]) - PARTIAL
    expected = {(e, n, s) for e in complete for n in settings["n"] for s in settings["seeds"]}
    got = set(zip(df.engine, df.n, df.seed, strict=True))
    assert {k for k in got if k[0] in complete} == expected
    for engine in PARTIAL:
        ns = set(df[df.engine == engine].n)
        assert {k for k in got if k[0] == engine} == {(engine, n, s) for n in ns for s in settings["seeds"]}
    assert len(df) == len(got)
    assert (df.status == "ok").all()
    ok = df[df.n > 1]
    assert np.isfinite(ok[["f", "f_err", "omega_l", "omega_wall", "D", "phase_lag"]]).all().all()
    prov = json.loads((FULL / "provenance.json").read_text())
    assert prov and all("command" in p and "git_rev" in p for p in prov)


def test_nc_tables_match_the_runs():
    df = pd.read_csv(FULL / "runs.csv")
    for engine in ("dem", "pymunk", "dem-spring", "mujoco", "box2d", "bullet"):
        nc = pd.read_csv(FULL / f"nc_{engine}.csv").set_index("observable")
        point = reversal.critical_n(df[df.engine == engine], "f", n_boot=10)["N_c"]
        assert nc.loc["f", "N_c"] == point
        assert nc.loc["f", "ci_low"] <= point <= nc.loc["f", "ci_high"]


def test_snapshot_trajectories_load():
    for engine in ("dem", "pymunk", "dem-spring"):
        for n in reversal.SNAPSHOT_N:
            traj = Trajectory.load(FULL / "traj" / f"{engine}_N{n}_seed0.npz")
            assert traj.n == n and traj.engine == engine
            assert traj.t[-1] - traj.t[0] >= traj.scene.period


def _copy(name: str, tmp_path: Path) -> Path:
    out = tmp_path / name
    out.mkdir()
    for f in ("runs.csv", "settings.json", "provenance.json"):
        shutil.copy(RESULTS / name / f, out / f)
    return out


# The commands that wrote the committed folders (their provenance.json), run again on copies: nothing to do.
RESUME = {
    # Its dem-spring rows were rerun with the spring law's new default Coulomb rule (issue 19).
    "full": ["study", "reversal", "--full", "--engines", "dem", "pymunk", "dem-spring"],
    # The first invocation's command (two engines): a subset of the folder's engines resumes too.
    "full-two-engines": ["study", "reversal", "--full"],
    "ablation": ["study", "ablation", "--seeds", "2", "--engines", "dem", "--dt-pymunk", "0.001", "--set-pymunk",
                 "check_every=25"],
    "phase": ["study", "phase"],
    # The floor study's first pass and its N = 1 invocation (studies/results/floor/provenance.json).
    "floor": ["study", "floor", "--reduced", "--engines", "dem", "--set-dem", "backend=numba", "--only",
              "mu0,mu0.1,mu0.5"],
    "floor-n1": ["study", "floor", "--reduced", "--engines", "dem", "--set-dem", "backend=numba", "--only",
                 "mu0,mu0.1,mu0.5,mu0_locked,mu0.1_locked,mu0.5_locked", "--n", "1"],
    # Its second pass (the dem code's fingerprint changed between the passes: docs in the folder's README.md).
    "floor-dem": ["study", "floor", "--reduced", "--engines", "dem", "--set-dem", "backend=numba",
                  "--allow-mixed-physics", "--only", "mu0.05,mu0.2,mu0.1_roll0.002,mu0.1_roll0.01,mu0.5_roll0.002,"
                  "mu0.5_roll0.01"],
    "floor-dem-n1": ["study", "floor", "--reduced", "--engines", "dem", "--set-dem", "backend=numba",
                     "--allow-mixed-physics", "--only", "mu0.05,mu0.2,mu0.05_locked,mu0.2_locked", "--n", "1"],
    "floor-mujoco": ["study", "floor", "--reduced", "--engines", "mujoco", "--set-dem", "backend=numba", "--only",
                     "mu0.5"],
    "floor-mujoco02": ["study", "floor", "--reduced", "--engines", "mujoco", "--set-dem", "backend=numba", "--only",
                       "mu0.2", "--n", "20,26,30,32,34,37"],
    "floor-spring": ["study", "floor", "--reduced", "--engines", "dem-spring", "--set-dem", "backend=numba",
                     "--only", "mu0.5"],
    "dem_floor_bounce": ["study", "floor", "--reduced", "--engines", "dem", "--set-dem", "backend=numba",
                         "--set-dem", "floor_damping_ratio=0.1826", "--only", "mu0.5,mu0.1", "--n", "26,37"],
    # The third pass (MuJoCo's low-friction cells and N = 1, dem-spring at mu0.2; the folder's README) and the
    # controlled tests' sibling folders.
    "floor-mujoco-low": ["study", "floor", "--reduced", "--engines", "mujoco", "--set-dem", "backend=numba",
                         "--allow-mixed-physics", "--only", "mu0,mu0.05,mu0.1", "--n", "26,30,32,34,37"],
    "floor-mujoco-loose": ["study", "floor", "--reduced", "--engines", "mujoco", "--set-dem", "backend=numba",
                           "--allow-mixed-physics", "--only", "mu0,mu0.05,mu0.1,mu0.2", "--n", "10,20"],
    "floor-mujoco-n1": ["study", "floor", "--reduced", "--engines", "mujoco", "--set-dem", "backend=numba",
                        "--allow-mixed-physics", "--only", "mu0,mu0.05,mu0.1,mu0.2,mu0.5,mu0_locked,mu0.05_locked,"
                        "mu0.1_locked,mu0.2_locked,mu0.5_locked", "--n", "1"],
    "floor-spring02": ["study", "floor", "--reduced", "--engines", "dem-spring", "--set-dem", "backend=numba",
                       "--allow-mixed-physics", "--only", "mu0.2", "--n", "26,37"],
    # The fourth pass: dem-spring on the rest of the friction axis, its N = 1 cells and its rolling cells.
    "floor-spring-axis": ["study", "floor", "--reduced", "--engines", "dem-spring", "--set-dem", "backend=numba",
                          "--allow-mixed-physics", "--only", "mu0,mu0.05,mu0.1,mu0.2,mu0.5"],
    "floor-spring-n1": ["study", "floor", "--reduced", "--engines", "dem-spring", "--set-dem", "backend=numba",
                        "--allow-mixed-physics", "--only", "mu0,mu0_locked,mu0.05,mu0.05_locked,mu0.1,mu0.1_locked,"
                        "mu0.2,mu0.2_locked,mu0.5,mu0.5_locked", "--n", "1"],
    "floor-spring-roll": ["study", "floor", "--reduced", "--engines", "dem-spring", "--set-dem", "backend=numba",
                          "--allow-mixed-physics", "--only", "mu0.1_roll0.002,mu0.1_roll0.01,mu0.5_roll0.002,"
                          "mu0.5_roll0.01"],
    # The fifth pass: both soft laws at floor frictions off the grid (--only mu0.125: cells appended to the folder's
    # settings.json), and seeds 2, 3 at N = 26-37 for dem-spring at mu_floor 0.1 and 0.15.
    "floor-other-mu": ["study", "floor", "--reduced", "--engines", "dem", "dem-spring", "--set-dem", "backend=numba",
                       "--allow-mixed-physics", "--only", "mu0.125,mu0.15,mu0.175"],
    "floor-more-seeds": ["study", "floor", "--reduced", "--engines", "dem-spring", "--seeds-dem-spring", "4", "--n",
                         "26,30,32,34,37", "--set-dem", "backend=numba", "--allow-mixed-physics", "--only",
                         "mu0.1,mu0.15"],
    "floor_mujoco_impratio10": ["study", "floor", "--reduced", "--engines", "mujoco", "--set-dem", "backend=numba",
                                "--set-mujoco", "impratio=10", "--only", "mu0.2", "--n", "26,37"],
    "floor_mujoco_floordamping4000": ["study", "floor", "--reduced", "--engines", "mujoco", "--set-dem",
                                      "backend=numba", "--set-mujoco", "floor=true", "--set-mujoco",
                                      "floor_damping=4000", "--only", "mu0.2", "--n", "26,37"],
}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(RESUME))
def test_committed_folder_resumes_with_a_warning_naming_new_columns(name, tmp_path, capsys):
    folder = name.split("-")[0]
    out = _copy(folder, tmp_path)
    before = (out / "runs.csv").read_bytes()
    assert main([*RESUME[name], "--jobs", "1", "--n-boot", "10", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "0 runs to do" in err
    # the floor study's tables have its floor-contact columns besides the reversal study's
    columns = set(reversal.COLUMNS) | (set(FLOOR_COLUMNS) if RESUME[name][1] == "floor" else set())
    missing = columns - set(pd.read_csv(RESULTS / folder / "runs.csv").columns)
    if missing:  # a folder written before columns were added resumes, naming them
        warning = next(line for line in err.splitlines() if "predates the columns" in line)
        assert all(c in warning for c in missing)
    else:
        assert "predates the columns" not in err
    assert (out / "runs.csv").read_bytes() == before  # nothing appended: the file is left as it was


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ablation", "phase", "floor"])
def test_committed_grid_folder_plots(name, tmp_path, monkeypatch):
    out = _copy(name, tmp_path)
    figs = capture_figures(monkeypatch)
    assert main(["plot", name, str(out)]) == 0
    assert {p.name for p in (out / "figures").glob("*.png")} <= set(figs) and figs
    for fig in figs.values():  # every engine of the committed table has its legend entry
        assert_labelled(fig, units=False)
    # every engine of the committed table is named in a legend or a panel title
    labels = " | ".join(t for fig in figs.values() for key in ("legend", "titles") for t in figure_content(fig)[key])
    engines_drawn = set(pd.read_csv(out / "runs.csv")["engine"])
    assert all(engine_style(e)["label"] in labels or e in labels for e in engines_drawn), (engines_drawn, labels)


def test_full_folder_refuses_a_resume_with_the_old_spring_rule(tmp_path, capsys):
    """The committed dem-spring rows were made with today's default Coulomb rule ("total"): a resume with the
    old rule by name is refused in one line naming the setting, not relabelled."""
    out = _copy("full", tmp_path)
    assert main(["study", "reversal", "--full", "--engines", "dem", "pymunk", "dem-spring", "--set-dem-spring",
                 "tangential_coulomb=spring_only", "--jobs", "1", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "engines.dem-spring.tangential_coulomb: stored 'total', now 'spring_only'" in err

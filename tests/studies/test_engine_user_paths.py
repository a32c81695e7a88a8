"""What a user does first with an engine, for every registered one (issue 30, item 4): ``swirl run`` on the
paper's dish at N = 37 (the disks stay in the dish, their motion bounded and finite), ``swirl stress --preset
tiny``, the ``swirl bench`` commands that take an engine (``--quick`` where they have it) and a tiny study.
A new engine gets these by registering. The contract test (test_engine_contract.py) runs N = 3 for 0.3
periods; these run what ``swirl`` runs, in-process through ``studies.cli.main``, as a user would type it.

Fast: one period at N = 37 (1-2 s per engine), the quick accuracy bench, the profile and a tiny study. Slow:
``swirl run --n 37`` at its defaults (10 settling + 20 measured periods), the stress test's tiny preset, the
scaling bench's every-engine table and the oblique-impact table.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pandas as pd
import pytest

from reference_dem import Scene, Trajectory
from studies import engines
from studies.cli import main

NAMES = engines.names()
#: The paper's dish at the N of the counter-rotating cluster.
N = 37
#: Largest disk speed relative to the dish, in drive speeds A omega: a wall throws a disk back at up to
#: (1 + e) A omega, collisions share it (measured at N = 37: 1.3-1.6 for every engine); more is a blow-up.
MAX_SPEED = 6.0


def _swirl(argv: list[str], capsys) -> str:  # noqa: ANN001
    """Run ``swirl argv`` in this process; its stdout (the command must succeed)."""
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 0, f"swirl {' '.join(argv)} exited {code}: {err[-2000:]}"
    assert "Traceback" not in err, err[-2000:]
    return out


def _check_in_the_dish(tr: Trajectory, periods: float) -> None:
    sc = Scene(n=N)
    assert tr.pos.shape[1:] == (N, 2) and tr.scene.n == N
    assert tr.t[-1] == pytest.approx(tr.t[0] + periods * sc.period, rel=0.02, abs=2 * sc.period / 50)
    for name in ("pos", "vel", "dish_pos", "dish_vel"):
        assert np.isfinite(getattr(tr, name)).all(), name
    # In the dish: every disk centre at most R - r from the dish centre (a fifth of r of overlap with the
    # wall allowed, as in the contract test), in every frame.
    rel = np.hypot(*(tr.pos - tr.dish_pos[:, None, :]).transpose(2, 0, 1))
    assert rel.max() <= sc.dish_radius - sc.disk_radius + 0.2 * sc.disk_radius, rel.max()
    speed = np.hypot(*(tr.vel - tr.dish_vel[:, None, :]).transpose(2, 0, 1))
    assert speed.max() <= MAX_SPEED * sc.amplitude * sc.omega, speed.max() / (sc.amplitude * sc.omega)
    # In the plane: a planar run has no heights (its library or joints hold the disks in the plane); a run on a
    # floor records the sphere centres' heights, which stay on the floor (above it, below a diameter).
    if tr.z is not None:
        assert np.isfinite(tr.z).all() and tr.z.min() > 0 and tr.z.max() < 2 * sc.disk_radius, (tr.z.min(), tr.z.max())


@pytest.mark.parametrize("name", NAMES)
def test_swirl_run_paper_dish_n37_one_period(name, tmp_path, capsys):
    path = tmp_path / "run.npz"
    out = _swirl(["run", "--engine", name, "--n", str(N), "--periods", "1", "--settle", "0", "--json",
                  "--out", str(path)], capsys)  # fmt: skip
    result = json.loads(out)
    assert result["engine"] == name and result["n"] == N and np.isfinite(result["f"])
    _check_in_the_dish(Trajectory.load(path), 1.0)


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_swirl_run_paper_dish_n37_at_its_defaults(name, tmp_path, capsys):
    """``swirl run --engine E --n 37``: 10 settling and 20 measured periods (the issue's broken first engine
    died at t = 4 s, a tenth of this)."""
    path = tmp_path / "run.npz"
    result = json.loads(_swirl(["run", "--engine", name, "--n", str(N), "--json", "--out", str(path)], capsys))
    assert result["engine"] == name and np.isfinite(result["f"]) and np.isfinite(result["f_err"])
    _check_in_the_dish(Trajectory.load(path), 20.0)


#: The entries whose config has a 3-D floor mode (a ``floor`` field): spheres on a floor carried by the dish.
FLOOR_NAMES = [n for n in NAMES if "floor" in {f.name for f in dataclasses.fields(engines.get(n).config_class)}]


@pytest.mark.slow
@pytest.mark.parametrize("name", FLOOR_NAMES)
def test_swirl_run_paper_dish_n37_on_the_floor(name, tmp_path, capsys):
    """The 3-D mode (``--set floor=true``) for a period: the spheres stay in the dish and on the floor."""
    path = tmp_path / "run.npz"
    _swirl(["run", "--engine", name, "--n", str(N), "--periods", "1", "--settle", "0", "--set", "floor=true",
            "--json", "--out", str(path)], capsys)  # fmt: skip
    _check_in_the_dish(Trajectory.load(path), 1.0)


@pytest.mark.parametrize("name", NAMES)
def test_a_tiny_study_runs_on_the_engine(name, tmp_path, capsys):
    out = tmp_path / "study"
    _swirl(["study", "reversal", "--quick", "--engines", name, "--n", "3", "--seeds", "1", "--jobs", "1", "--yes",
            "--out", str(out)], capsys)  # fmt: skip
    runs = pd.read_csv(out / "runs.csv")
    assert set(runs.engine) == {name} and (runs.status == "ok").all() and len(runs) >= 1


@pytest.mark.parametrize("name", NAMES)
def test_swirl_bench_accuracy_quick_on_the_engine_alone(name, tmp_path, capsys):
    """``swirl bench accuracy --engines pymunk`` raised KeyError: the table named the soft disks' columns."""
    out = tmp_path / "acc"
    _swirl(["bench", "accuracy", "--quick", "--engines", name, "--jobs", "1", "--repeats", "1", "--out", str(out)],
           capsys)  # fmt: skip
    table = pd.read_csv(out / "bench_accuracy_quick_settings.csv")
    assert set(table.engine) == {name}
    own = engines.get(name).bench_family().columns(engines.get(name).default_config())
    assert set(own) <= set(pd.read_csv(out / "bench_accuracy_quick.csv").columns)


@pytest.mark.parametrize("name", NAMES)
def test_swirl_bench_profile_on_the_engine(name, tmp_path, capsys):
    out = tmp_path / "profile"
    _swirl(["bench", "profile", "--engines", name, "--out", str(out)], capsys)
    assert any(out.glob(f"profile_{name}_*.txt"))


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_swirl_bench_scaling_on_the_engine(name, tmp_path, capsys):
    _swirl(["bench", "scaling", "--quick", "--only", "engines", "--engines", name, "--out", str(tmp_path)], capsys)
    df = pd.read_csv(tmp_path / "bench_scaling_engines_quick.csv")
    assert name in set(df.engine)
    # every row names what ran (issue 32, target 7): a backend word and the lab or dish frame
    assert df.backend.notna().all() and not (df.backend == "unreported").any()
    assert set(df.frame) <= {"lab", "dish"}


#: Known failures, each named: strict, so a fix shows as an unexpected pass and the mark goes.
OBLIQUE_FAILS: dict[str, str] = {}


@pytest.mark.slow
@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.xfail(reason=OBLIQUE_FAILS[n], strict=True))
                                  if n in OBLIQUE_FAILS else n for n in NAMES])
def test_swirl_bench_oblique_on_the_engine(name, tmp_path, capsys):
    _swirl(["bench", "oblique", "--engines", name, "--out", str(tmp_path)], capsys)
    assert name in set(pd.read_csv(tmp_path / "oblique_impacts.csv").engine)


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_swirl_stress_tiny_on_the_engine(name, tmp_path, capsys):
    """MuJoCo stopped the whole stress test with exit 2 on scenes its contact cannot map (e = 1 at gamma_N = 0,
    e = 0.96 at 100x Y): those are results, rows classed ``refused``."""
    out = tmp_path / "stress"
    _swirl(["stress", "--preset", "tiny", "--engines", name, "--jobs", "1", "--out", str(out)], capsys)
    for table in ("dt", "drive", "hard"):
        rows = pd.read_csv(out / f"{table}.csv")
        assert set(rows.engine) == {name} and rows.cls.isin(["accurate", "inaccurate", "unstable", "refused"]).all()
    refused = pd.read_csv(out / "hard.csv").query("cls == 'refused'")
    assert refused.reason.str.startswith("the engine refuses the scene: ").all()

import json
import math

import numpy as np
import pandas as pd
import pytest

from reference_dem import Scene, observables
from studies import engines, reversal
from studies.cli import main
from studies.table import TableError


def test_crossing_interpolates_first_sign_change_and_names_the_last():
    ns = np.array([10, 20, 30, 40])
    nc, changes = reversal.crossing(ns, np.array([3.0, 1.0, -1.0, -2.0]))
    assert nc == pytest.approx(25.0) and changes == 1
    nc, changes = reversal.crossing(ns, np.array([3.0, -1.0, 1.0, -1.0]))
    assert nc == pytest.approx(17.5) and changes == 3
    assert reversal.crossing(ns, np.array([3.0, -1.0, 1.0, -1.0]), "last")[0] == pytest.approx(35.0)
    nc, _ = reversal.crossing(ns, np.array([3.0, 2.0, 1.0, 0.5]))
    assert math.isnan(nc)


def test_critical_n_bootstrap_brackets_truth():
    rng = np.random.default_rng(0)
    rows = []
    for n in range(20, 41, 2):
        for seed in range(4):
            value = -0.5 * (n - 31.0) + rng.normal(scale=0.3)
            rows.append({"engine": "x", "n": n, "seed": seed, "status": "ok", "f": value, "f_err": 0.2})
    res = reversal.critical_n(pd.DataFrame(rows), "f", n_boot=300)
    assert res["ci_low"] < 31.0 < res["ci_high"]
    assert res["ci_high"] - res["ci_low"] < 3.0
    assert abs(res["N_c"] - 31.0) < 1.0


def test_parse_int_list():
    assert reversal.parse_int_list("1-3,7,5-6") == [1, 2, 3, 5, 6, 7]
    with pytest.raises(ValueError):
        reversal.parse_int_list("5-2")


def test_tiny_study_writes_resumes_and_refuses_other_settings(tmp_path, capsys):
    out = tmp_path / "rev"
    args = ["study", "reversal", "--n", "2,26", "--seeds", "1", "--periods", "1", "--settle", "0",
            "--jobs", "1", "--n-boot", "50", "--out", str(out)]
    assert main(args) == 0
    df = pd.read_csv(out / "runs.csv")
    assert set(zip(df.engine, df.n, strict=True)) == {("dem", 2), ("dem", 26), ("pymunk", 2), ("pymunk", 26)}
    assert (df.status == "ok").all() and np.isfinite(df.f).all()
    assert (out / "nc_dem.csv").exists() and (out / "nc_pymunk.csv").exists()
    assert sorted(p.name for p in (out / "traj").glob("*.npz")) == ["dem_N26_seed0.npz", "pymunk_N26_seed0.npz"]
    capsys.readouterr()
    # Rerun: nothing left to do.
    assert main(args) == 0
    assert "0 runs to do, 4 already done" in capsys.readouterr().err
    # An interrupted append (half a row) is dropped and redone.
    text = (out / "runs.csv").read_text().splitlines(keepends=True)
    (out / "runs.csv").write_text("".join(text[:-1]) + text[-1][:40])
    assert main(args) == 0
    assert "1 runs to do, 3 already done" in capsys.readouterr().err
    assert len(pd.read_csv(out / "runs.csv")) == 4
    # Other settings in the same folder are refused, naming the difference.
    other = list(args)
    other[other.index("--periods") + 1] = "2"
    assert main(other) == 2
    assert "periods: stored 1.0, now 2.0" in capsys.readouterr().err


def test_bad_n_is_refused_before_work(tmp_path, capsys):
    assert main(["study", "reversal", "--n", "41-43", "--out", str(tmp_path / "x")]) == 2
    assert "--n 43 disks" in capsys.readouterr().err
    with pytest.raises(TableError):
        from studies.table import check_settings

        check_settings(tmp_path / "y", {"a": 1})
        check_settings(tmp_path / "y", {"a": 2})


def test_settings_added_by_a_newer_version_only_warn(tmp_path, capsys):
    from studies.table import check_settings

    check_settings(tmp_path, {"engines": {"dem": {"dt": 5e-5}}})
    check_settings(tmp_path, {"engines": {"dem": {"dt": 5e-5, "max_overlap_fraction": 0.2}}})
    assert "predates the settings ['engines.dem.max_overlap_fraction']" in capsys.readouterr().err
    with pytest.raises(TableError, match="engines.dem.dt: stored 5e-05, now 0.0001"):
        check_settings(tmp_path, {"engines": {"dem": {"dt": 1e-4, "max_overlap_fraction": 0.2}}})


def test_scene_option_is_recorded_and_a_study_grows_with_more_n_and_seeds(tmp_path, capsys):
    out = tmp_path / "big_dish"
    base = ["study", "reversal", "--engines", "dem", "--periods", "1", "--settle", "0", "--jobs", "1",
            "--n-boot", "20", "--out", str(out), "--scene", "dish_radius=5", "--scene", "mu_wall=0.3"]
    assert main([*base, "--n", "5,6", "--seeds", "1"]) == 0
    settings = json.loads((out / "settings.json").read_text())
    assert settings["scene"] == {"dish_radius": 5.0, "mu_wall": 0.3}
    df = pd.read_csv(out / "runs.csv")
    assert (df["dish_radius"] == 5.0).all() and (df["mu_wall"] == 0.3).all() and len(df) == 2
    # The rows are the scene's: a run of the same scene alone gives the same f.
    traj = engines.get("dem").simulate_one(Scene(n=6, dish_radius=5.0, mu_wall=0.3),
                                           engines.get("dem").default_config(), periods=1, settle=0, seed=0)
    assert df.set_index("n").loc[6, "f"] == pytest.approx(observables.f(traj).value, rel=1e-12)
    # More N and seeds extend the finished study: only the new rows are run, settings.json lists them all.
    capsys.readouterr()
    assert main([*base, "--n", "5-7", "--seeds", "2"]) == 0
    assert "4 runs to do, 2 already done" in capsys.readouterr().err
    settings = json.loads((out / "settings.json").read_text())
    assert settings["n"] == [5, 6, 7] and settings["seeds"] == [0, 1]
    assert len(pd.read_csv(out / "runs.csv")) == 6
    # Another scene (or none) in the same folder is refused, naming the field.
    assert main([*base[:-2], "--n", "5", "--seeds", "1"]) == 2
    assert "scene.mu_wall" in capsys.readouterr().err


@pytest.mark.parametrize("item, message", [
    ("radius=3", "the Scene has no field 'radius'"),
    ("n=3", "the number of disks is the study's --n"),
    ("dish_radius=-1", "--scene dish_radius: must be"),
    ("dish_radius", "--scene expects KEY=VALUE"),
    ("disk_radius=3", "--scene: "),
])
def test_bad_scene_option_is_one_line_before_work(tmp_path, capsys, item, message):
    out = tmp_path / "x"
    assert main(["study", "reversal", "--n", "5", "--scene", item, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (out / "settings.json").exists()

"""The engines' Python API names a bad argument (reference_dem.arguments), Scene refuses absurd fields at
construction as the command line does, and a file that is not a swirl trajectory says what it is (issue 20)."""

from __future__ import annotations

import numpy as np
import pytest

import reference_dem
import swirl_pymunk
from reference_dem import Scene, Trajectory, TrajectoryFileError

ENGINES = [reference_dem.simulate, swirl_pymunk.simulate]


@pytest.mark.parametrize("simulate", ENGINES, ids=["dem", "pymunk"])
@pytest.mark.parametrize("seed, kind", [(1.5, TypeError), (-1, ValueError), ("0", TypeError)])
def test_bad_seed_is_named(simulate, seed, kind):
    with pytest.raises(kind, match=r"^seed must be an integer >= 0, got"):
        simulate(Scene(n=3), periods=1.0, seed=seed)


def test_batch_seeds_are_checked_one_by_one():
    with pytest.raises(TypeError, match=r"seed\[1\] must be an integer >= 0, got 1.5"):
        reference_dem.simulate([Scene(n=3), Scene(n=4)], periods=1.0, seed=[0, 1.5])


@pytest.mark.parametrize("simulate", ENGINES, ids=["dem", "pymunk"])
def test_wrongly_shaped_initial_is_named(simulate):
    with pytest.raises(ValueError, match=r"^initial: \w+ must have shape \(\d, 2\), got \(\d, 2\)"):
        simulate(Scene(n=3), periods=1.0, initial={"pos": np.zeros((2, 2)), "vel": np.zeros((3, 2))})


def test_initial_without_velocities_is_named():
    with pytest.raises(ValueError, match=r"^initial: missing vel"):
        reference_dem.simulate(Scene(n=3), periods=1.0, initial={"pos": np.zeros((3, 2))})


@pytest.mark.parametrize("field, value", [("dish_radius", 1e300), ("stiffness", 1e30), ("mu_wall", 1e12),
                                          ("gamma_n", 1e300),
                                          ("disk_radius", 1e-300)])
def test_scene_refuses_absurd_fields_at_construction(field, value):
    with pytest.raises(ValueError, match=rf"^Scene\.{field} must be"):
        Scene(**{field: value})


def test_cli_accepts_no_scene_the_api_refuses():
    from reference_dem.scene import SCENE_MAX
    from studies.cli import SCENE_RANGES

    assert all(SCENE_RANGES[k].high <= high for k, high in SCENE_MAX.items())


@pytest.fixture(scope="module")
def gsd_file(tmp_path_factory):
    from reference_dem.gsd_export import write_gsd

    path = tmp_path_factory.mktemp("gsd") / "run.gsd"
    write_gsd(reference_dem.simulate(Scene(n=3), periods=1.0), path)
    return path


@pytest.mark.parametrize("make, says", [
    (lambda p, g: p.write_text("step,x,y\n0,1,2\n"), "a text file (it starts 'step,x,y 0,1,2')"),
    (lambda p, g: p.write_bytes(g.read_bytes()), "a GSD file (HOOMD-blue, OVITO"),
    (lambda p, g: np.save(p.with_suffix(".npy"), np.zeros(3)) or p.with_suffix(".npy").rename(p),
     "a single numpy array (.npy)"),
    (lambda p, g: p.write_bytes(b""), "an empty file"),
])  # fmt: skip
def test_a_file_that_is_not_a_trajectory_says_what_it_is(make, says, gsd_file, tmp_path):
    path = tmp_path / "state.npz"
    make(path, gsd_file)
    with pytest.raises(TrajectoryFileError) as info:
        Trajectory.load(path)
    assert says in str(info.value) and "allow_pickle" not in str(info.value)


def test_cli_state_names_the_option_and_what_the_file_is(tmp_path, capsys):
    from studies.cli import main

    state = tmp_path / "state.npz"
    state.write_text("step,x,y\n0,1,2\n")
    assert main(["run", "--start", "pour", "--state", str(state), "--n", "4", "--periods", "1"]) == 2
    err = capsys.readouterr().err
    assert f"--state: {state}: a text file" in err  # a GSD file is a state: tests/core/test_gsd.py


def test_floor_start_keys_are_split_off_and_checked_in_one_line():
    """The floor modes' extra start keys (reference_dem.state.FLOOR_KEYS: z, vz, spin_xyz) come off the planar
    start as float arrays; a wrong shape names the key and ``what``; ``finite`` (Bullet's floor) refuses a NaN."""
    from reference_dem.state import FLOOR_KEYS, State, split_floor_initial

    planar = {"pos": np.zeros((3, 2)), "vel": np.zeros((3, 2))}
    rest, extra = split_floor_initial({**planar, "z": [0.6, 0.6, 0.7], "spin_xyz": np.ones((3, 3))}, 3)
    assert set(rest) == set(planar) and set(extra) == {"z", "spin_xyz"} <= set(FLOOR_KEYS)
    assert extra["z"].dtype == float and extra["spin_xyz"].shape == (3, 3)
    st = State(**planar)
    assert split_floor_initial(st, 3) == (st, {}) and split_floor_initial(planar, 3) == (planar, {})
    with pytest.raises(ValueError, match=r"^initial\[1\]: vz must have shape \(3,\), got \(2,\)$"):
        split_floor_initial({**planar, "vz": [0.0, 0.0]}, 3, "initial[1]")
    nan = {**planar, "z": [0.6, np.nan, 0.6]}
    assert np.isnan(split_floor_initial(nan, 3)[1]["z"][1])  # the soft engine's guard stops that run
    with pytest.raises(ValueError, match=r"^initial: z must be finite with shape \(3,\), got \(3,\)$"):
        split_floor_initial(nan, 3, finite=True)

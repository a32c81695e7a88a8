import numpy as np
import pytest

from reference_dem import Trajectory, TrajectoryFileError
from tests.helpers import rigid_rotation


def test_save_load_round_trip(tmp_path):
    traj = rigid_rotation(frames=50)
    path = traj.save(tmp_path / "run.npz")
    back = Trajectory.load(path)
    for name in ("t", "pos", "vel", "angle", "spin", "dish_pos", "dish_vel"):
        assert np.array_equal(getattr(back, name), getattr(traj, name))
    assert back.scene == traj.scene and back.engine == "hand" and back.seed == 0


def test_optional_fields_may_be_absent(tmp_path):
    traj = rigid_rotation(frames=20)
    lean = Trajectory(**{**traj.__dict__, "angle": None, "spin": None})
    back = Trajectory.load(lean.save(tmp_path / "lean.npz"))
    assert back.angle is None and back.spin is None
    with pytest.raises(ValueError, match="did not record"):
        back.require("spin")


def test_truncated_file_is_refused(tmp_path):
    path = rigid_rotation(frames=50).save(tmp_path / "run.npz")
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(TrajectoryFileError, match="truncated or corrupt"):
        Trajectory.load(path)


def test_corrupt_bytes_are_refused(tmp_path):
    path = rigid_rotation(frames=50).save(tmp_path / "run.npz")
    data = bytearray(path.read_bytes())
    mid = len(data) // 3
    data[mid : mid + 64] = bytes(64)
    path.write_bytes(bytes(data))
    with pytest.raises(TrajectoryFileError):
        Trajectory.load(path)


def test_foreign_files_are_refused(tmp_path):
    foreign = tmp_path / "other.npz"
    np.savez(foreign, x=np.arange(3))
    with pytest.raises(TrajectoryFileError, match="not a swirl trajectory"):
        Trajectory.load(foreign)
    text = tmp_path / "notes.npz"
    text.write_text("hello")
    with pytest.raises(TrajectoryFileError):
        Trajectory.load(text)
    with pytest.raises(TrajectoryFileError, match="no such"):
        Trajectory.load(tmp_path / "missing.npz")


def test_shapes_are_checked():
    traj = rigid_rotation(frames=20)
    with pytest.raises(ValueError, match="Trajectory.pos must have shape"):
        Trajectory(**{**traj.__dict__, "pos": traj.pos[:, :3]})
    with pytest.raises(ValueError, match="strictly increasing"):
        Trajectory(**{**traj.__dict__, "t": traj.t[::-1].copy()})


def test_dish_frame_view():
    traj = rigid_rotation(frames=20)
    rel, relv = traj.dish_frame()
    assert np.allclose(rel, traj.pos - traj.dish_pos[:, None])
    assert np.allclose(relv, traj.vel - traj.dish_vel[:, None])

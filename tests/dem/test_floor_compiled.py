"""The compiled floor (reference_dem.dem.compiled.floor) runs the numpy floor's model: the same trajectories,
records and guard messages. Each law set compiles once per machine (cached on disk, ~15 s cold), so the cases
share configs."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba")

from reference_dem import Scene  # noqa: E402
from reference_dem.dem import DemConfig, simulate  # noqa: E402
from reference_dem.errors import SimulationError  # noqa: E402

K = 0.4
CASES = [{"tangential": "viscous"}, {"tangential": "spring"},
         {"tangential": "viscous", "floor_rolling": "sds", "mu_roll": 0.01}]


@pytest.mark.parametrize("law", CASES, ids=["viscous", "spring", "viscous-sds"])
def test_compiled_floor_is_the_numpy_floor(law):
    """A batch (N = 10 swirled, N = 4 with another wall mu) for 0.2 periods: positions, heights and spin vectors
    agree to 1e-9 (each sphere's forces are summed in another order than numpy's bincount, so round-off may
    differ; measured identical), the records of hops and penetration to 1e-12 cm, the backend is named."""
    scenes = [Scene(n=10, inertia_factor=K), Scene(n=4, inertia_factor=K, mu_wall=0.2)]
    cfg = DemConfig(floor=True, mu_floor=0.3, **law)
    fast = simulate(scenes, cfg.replace(backend="numba"), periods=0.2, seed=[1, 2])
    ref = simulate(scenes, cfg.replace(backend="numpy"), periods=0.2, seed=[1, 2])
    for a, b in zip(fast, ref, strict=True):
        assert a.info["backend"] == "numba" and b.info["backend"] == "numpy"
        for name in ("pos", "vel", "spin", "angle", "z", "spin_xyz"):
            assert np.abs(getattr(a, name) - getattr(b, name)).max() < 1e-9, name
        for key, value in b.info["floor"].items():
            assert a.info["floor"][key] == pytest.approx(value, abs=1e-12), key


def test_compiled_floor_streams_and_auto_picks_it():
    """keep_frames: the accumulated summary and the floor record are the numpy floor's; ``auto`` runs compiled."""
    sc = Scene(n=10, inertia_factor=K)
    cfg = DemConfig(floor=True, mu_floor=0.3)
    a = simulate(sc, cfg, periods=2, seed=3, keep_frames=1)
    b = simulate(sc, cfg.replace(backend="numpy"), periods=2, seed=3, keep_frames=1)
    assert a.info["backend"] == "numba"
    assert a.info["summary"]["f"] == pytest.approx(b.info["summary"]["f"], abs=1e-6)
    assert a.info["floor"]["max_hop"] == pytest.approx(b.info["floor"]["max_hop"], abs=1e-12)
    assert a.z is None and b.z is None


def test_compiled_floor_guard_says_what_numpy_says():
    """A floor too soft for the sphere (k_f = 1e4 dyn/cm: m g / k_f = 0.27 R, past the 0.2 R guard) stops both
    backends with the same one-line message, sphere and time."""
    sc = Scene(n=2, inertia_factor=K, amplitude=0.0)
    start = {"pos": [[-1.0, 0.0], [1.0, 0.0]], "vel": [[0.0, 0.0], [0.0, 0.0]], "z": [sc.disk_radius] * 2}
    msgs = []
    for backend in ("numba", "numpy"):
        cfg = DemConfig(floor=True, mu_floor=0.3, floor_stiffness=1e4, backend=backend)
        with pytest.raises(SimulationError, match="floor penetration") as exc:
            simulate(sc, cfg, periods=0.25, initial=start)
        msgs.append(str(exc.value))
    assert msgs[0] == msgs[1]


def test_compiled_floor_size_limit_is_said_and_auto_falls_back(monkeypatch):
    """Past COMPILED_MAX_N spheres a system runs on numpy under ``auto`` (and says so in info["backend"]);
    ``backend="numba"`` refuses it in one line."""
    from reference_dem.dem import floor_run

    monkeypatch.setattr(floor_run, "COMPILED_MAX_N", 3)
    sc = Scene(n=4, inertia_factor=K)
    assert simulate(sc, DemConfig(floor=True), periods=0.02, sample_every=10).info["backend"] == "numpy"
    with pytest.raises(ValueError, match=r"DemConfig.backend='numba' runs the floor for N <= 3") as exc:
        simulate(sc, DemConfig(floor=True, backend="numba"), periods=0.02, sample_every=10)
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("law", CASES[1:], ids=["spring", "viscous-sds"])
def test_compiled_floor_neighbour_list_is_all_pairs_bit_for_bit(law):
    """The compiled floor's pairs come from the planar engine's Verlet list (in-plane distances, skin): the default
    skin, one rebuilding every few steps (0.005 cm) and one listing every pair of the dish at one build (20 cm > the
    dish's diameter, i.e. the all-pairs loop) give the same run bit for bit -- a swirled N = 37 pack at mu_floor
    0.5 for 0.2 periods, pairs touching and parting, the Cundall-Strack (or the sds rolling) springs' history
    carried through every rebuild (the old all-pairs kernel gave these runs bit for bit too, checked by hand at
    N = 37 + 10, 1 period, all four law sets). Agreement with numpy: the first test (N = 37 drifts to 2.6e-9 rad/s
    in 0.2 periods, 1e-10 of the spins, by round-off in a chaotic pack, as it did all-pairs)."""
    sc = Scene(n=37, inertia_factor=K)
    cfg = DemConfig(floor=True, mu_floor=0.5, backend="numba", **law)
    runs = {skin: simulate(sc, cfg.replace(skin=skin), periods=0.2, seed=5, sample_every=8)
            for skin in (cfg.skin, 0.005, 20.0)}
    base = runs[cfg.skin]
    assert runs[20.0].info["neighbour_builds"] == 1
    assert runs[0.005].info["neighbour_builds"] > 10 * base.info["neighbour_builds"] > 10
    d = np.linalg.norm(np.concatenate([base.pos, base.z[..., None]], axis=2)[:, :, None]
                       - np.concatenate([base.pos, base.z[..., None]], axis=2)[:, None], axis=-1)
    touching = d < 2 * sc.disk_radius
    assert (touching[1:] & ~touching[:-1]).sum() > 20 and (~touching[1:] & touching[:-1]).sum() > 20  # form, break
    for skin in (0.005, 20.0):
        for name in ("pos", "vel", "spin", "angle", "z", "spin_xyz"):
            np.testing.assert_array_equal(getattr(runs[skin], name), getattr(base, name), err_msg=f"{skin} {name}")
        assert runs[skin].info["floor"] == base.info["floor"]

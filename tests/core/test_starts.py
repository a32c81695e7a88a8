"""Start protocols (reference_dem/starts.py): crystal unchanged, compress overlap-free and seeded, continuation
exact up to rotation, pour/remove bookkeeping, independence of seeds (and that the check can fail), bad input."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from reference_dem import Scene, placement, starts
from reference_dem.state import State
from studies import engines

SCENE = Scene()
R, r = SCENE.dish_radius, SCENE.disk_radius
#: Two packs are "the same configuration" if their sorted distances from the dish centre agree within this
#: [cm]: the crystal seeds at N = 40 (one stored packing, turned, mirrored, jiggled) agree within 0.032 cm,
#: independent random packs differ by 0.3 cm or more.
SAME_TOL = 0.1


def all_different(packs: list[np.ndarray]) -> bool:
    """No two packs (n, 2, dish frame) are the same configuration up to rotation, mirror and relabelling."""
    return not any(starts.same_configuration(a, b, SAME_TOL) for a, b in itertools.combinations(packs, 2))


def rel0(init: State, scene: Scene = SCENE) -> np.ndarray:
    return init.pos - scene.dish_position(0.0)[None, :]


def test_crystal_is_todays_start():
    """crystal hands the placement to the engine (initial None), so a sweep row is today's row bit for bit."""
    from reference_dem import observables
    from studies.sweep import Task, run_task

    assert starts.initial("crystal", Scene(n=40), 3) is None
    pym = engines.get("pymunk")
    cfg = pym.default_config()
    (row,) = run_task(Task("pymunk", cfg.to_dict(), ((40, 3),), 1.0, 0.0, start="crystal"))
    direct = observables.summary(pym.simulate_one(Scene(n=40), cfg, periods=1.0, settle=0.0, seed=3))
    assert row["start"] == "crystal" and row["f"] == direct["f"] and row["omega_l"] == direct["omega_l"]


@pytest.mark.slow
def test_compress_is_overlap_free_seeded_and_not_crystal():
    a, over = starts.compress_positions(40, R, r, seed=1)
    b, _ = starts.compress_positions(40, R, r, seed=1)
    assert over == 0.0 and placement._valid(a, R, r)
    np.testing.assert_array_equal(a, b)
    assert not starts.same_configuration(a, placement.place_disks(40, R, r, seed=1), SAME_TOL)


@pytest.mark.slow
def test_independence_compress_and_fails_on_crystal():
    crystal = [placement.place_disks(40, R, r, seed=s) for s in range(4)]
    compress = [starts.compress_positions(40, R, r, seed=s)[0] for s in range(4)]
    assert all_different(compress)
    assert not all_different(crystal)  # the check can fail: today's N = 40 seeds are one configuration
    # and it is not fooled by a turned, mirrored, relabelled copy
    c, s = np.cos(1.1), np.sin(1.1)
    turned = (compress[0] @ np.array([[c, -s], [s, c]]).T * [1, -1])[::-1]
    assert not all_different([compress[0], turned])


def chain_to_40(seeds: range) -> list[np.ndarray]:
    """A short pour chain per seed: compress at N = 36, then drop-ins up to 40, one period each (dem)."""
    dem = engines.get("dem")
    cfg = dem.default_config()
    packs = []
    for seed in seeds:
        scene = Scene(n=36)
        init = starts.initial("compress", scene, seed)
        while True:
            traj = dem.simulate_one(scene, cfg, periods=1.0, settle=0.0, seed=seed, initial=init)
            if scene.n == 40:
                break
            scene, init = starts.drop_in(traj, seed)
        packs.append(rel0(starts.continue_state(traj)))
    return packs


@pytest.mark.slow
def test_independence_pour():
    packs = chain_to_40(range(4))
    assert all_different(packs)


def test_continuation_is_exact_up_to_rotation():
    """A frame at an arbitrary drive phase, turned back to t = 0 and run on, follows the original run."""
    dem = engines.get("dem")
    cfg = dem.default_config().replace(backend="numpy")
    scene = Scene(n=20)
    every = 37  # frames at a phase that is no multiple of the period
    # The original runs past the continuation's last frame (frame 9 + 0.1 periods: 1130 of its 1600 steps).
    orig = dem.simulate_one(scene, cfg, periods=0.2, settle=0.0, seed=2, sample_every=every)
    j = 9
    cont = dem.simulate_one(scene, cfg, periods=0.1, settle=0.0, seed=2, sample_every=every,
                            initial=starts.continue_state(orig, j))
    phase = -scene.sense * scene.omega * orig.t[j]
    rot = np.array([[np.cos(phase), -np.sin(phase)], [np.sin(phase), np.cos(phase)]])
    assert j + cont.n_frames <= orig.n_frames
    for m in range(cont.n_frames):
        want = (orig.pos[j + m] - orig.dish_pos[j + m]) @ rot.T
        np.testing.assert_allclose(cont.pos[m] - cont.dish_pos[m], want, atol=1e-8)
    assert np.isclose(cont.t[0], 0.0)


def test_pour_and_remove_bookkeeping():
    pym = engines.get("pymunk")
    traj = pym.simulate_one(Scene(n=30), pym.default_config(), periods=1.0, settle=0.0, seed=0)
    up, init = starts.drop_in(traj, seed=5)
    assert up.n == 31 and init.pos.shape == (31, 2) and init.spin.shape == (31,)
    new, old = rel0(init, up)[-1], rel0(init, up)[:-1]
    assert np.hypot(*(old - new).T).min() >= 2 * r and np.hypot(*new) <= R - r  # dropped where it fits
    down, init2 = starts.take_out(traj, seed=5)
    last = rel0(starts.continue_state(traj))
    kept = rel0(init2, down)
    assert down.n == 29 and sum(np.isclose(kept[:, None], last[None]).all(-1).any(0)) == 29
    assert starts.take_out(traj, seed=5)[1].pos.tolist() == init2.pos.tolist()  # seeded


def test_bad_input_names_the_option(tmp_path):
    with pytest.raises(starts.StartError, match=r"^--start 'bogus': unknown start protocol; choose from crystal"):
        starts.check_start("bogus")
    with pytest.raises(starts.StartError, match=r"--start compress cannot reach N=60"):
        starts.compress_positions(60, R, r)
    with pytest.raises(starts.StartError, match=r"--start pour needs --state FILE"):
        starts.initial_for("pour", Scene(n=31))
    with pytest.raises(starts.StartError, match=r"--state: .*no such trajectory file"):
        starts.initial_for("pour", Scene(n=31), state=str(tmp_path / "missing.npz"))
    pym = engines.get("pymunk")
    traj = pym.simulate_one(Scene(n=30), pym.default_config(), periods=1.0, settle=0.0, seed=0)
    path = traj.save(tmp_path / "s30.npz")
    with pytest.raises(starts.StartError, match=r"^--state .*s30.npz: holds N=30 disks; --start pour to N=32"):
        starts.initial_for("pour", Scene(n=32), state=str(path))
    with pytest.raises(starts.StartError, match=r"written by engine 'pymunk', this run uses 'dem'"):
        starts.initial_for("remove", Scene(n=29), state=str(path), engine="dem")
    with pytest.raises(starts.StartError, match=r"another scene \(differs in frequency\)"):
        starts.initial_for("remove", Scene(n=29, frequency=3.0), state=str(path))
    with pytest.raises(starts.StartError, match=r"--state is only for --start pour or remove"):
        starts.initial_for("compress", Scene(n=29), state=str(path))

import numpy as np
import pytest

from reference_dem import PlacementError, Scene, initial_state, place_disks
from reference_dem.placement import check_fits, max_disks, max_n

R, r = 4.5, 0.6115


def _check(x, dish_radius=R, radius=r):
    assert np.isfinite(x).all()
    assert (np.sqrt((x * x).sum(1)) <= dish_radius - radius).all(), "a disk sticks out of the dish"
    if len(x) > 1:
        iu, ju = np.triu_indices(len(x), 1)
        d = np.sqrt(((x[iu] - x[ju]) ** 2).sum(1))
        assert (d >= 2 * radius).all(), f"overlap: min distance {d.min()} < {2 * radius}"


@pytest.mark.parametrize("n", [1, 2, 5, 13, 26, 32, 37, 38, 39, 40, 41, 42])
def test_every_n_up_to_close_packing(n):
    for seed in (0, 1):
        x = place_disks(n, R, r, seed=seed)
        assert x.shape == (n, 2)
        _check(x)


def test_reproducible_and_seed_dependent():
    a = place_disks(26, R, r, seed=5)
    assert np.array_equal(a, place_disks(26, R, r, seed=5))
    assert not np.allclose(a, place_disks(26, R, r, seed=6))


def test_paper_dish_holds_exactly_42():
    assert max_disks(R, r) == 42
    assert max_n(Scene()) == 42
    with pytest.raises(PlacementError):
        place_disks(43, R, r)


def test_too_many_disks_fail_where_they_are_placed():
    check_fits(Scene(n=42))
    for call in (lambda: check_fits(Scene(n=43)), lambda: initial_state(Scene(n=43), seed=3)):
        with pytest.raises(PlacementError, match=r"^Scene.n=43 .* allowed range \[1, 42\]") as err:
            call()
        assert isinstance(err.value, ValueError) and "\n" not in str(err.value)


def test_engines_refuse_too_many_disks_before_stepping():
    from reference_dem.dem import simulate

    with pytest.raises(PlacementError, match="Scene.n=43"):
        simulate(Scene(n=43), periods=1.0)


def test_large_dish_same_packing_fraction():
    n = 600
    big = R * np.sqrt(n / 42)
    x = place_disks(n, big, r, seed=2)
    _check(x, big)


def test_initial_state_is_at_rest_in_dish_frame():
    s = Scene(n=10)
    pos, vel = initial_state(s, seed=3)
    assert np.allclose(vel, s.dish_velocity(0.0))
    _check(pos - s.dish_position(0.0))

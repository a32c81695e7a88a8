"""Box2D against the other engines: restitution, a sliding wall impact, N = 10 clusters, the N = 37 pack.

Swirled runs are chaotic, so engines are compared by seed means with a z-test: the difference must lie within
4 combined standard errors of the seed-to-seed spread (as tests/studies/test_agreement.py does for pymunk and
the soft disks). Measured before writing the bounds (8 + 4 periods, seeds 0-2 at N = 10, 0-3 at N = 37):
N = 10 Omega_L 5.7 +- 0.3 (box2d) vs 5.6 +- 0.4 (pymunk) rad/s; N = 37 f -0.75 +- 0.06 vs -0.81 +- 0.02.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from reference_dem import Scene
from reference_dem import observables as obs
from studies import engines

pytest.importorskip("Box2D", reason="the box2d engine needs the optional package box2d: pip install 'swirl[box2d]'")

OBSERVABLES = (("f", obs.f), ("omega_l", obs.omega_l), ("omega_wall", obs.omega_wall))


def _seed_values(name: str, n: int, seeds, periods: float = 8, settle: float = 4) -> dict[str, np.ndarray]:
    """{observable: per-seed values [rad/s]} of engine ``name`` at its default config, the paper's scene."""
    e = engines.get(name)
    trajs = e.simulate([Scene(n=n)] * len(seeds), e.default_config(), periods=periods, settle=settle,
                       seeds=list(seeds))
    return {key: np.array([fn(t).value for t in trajs]) for key, fn in OBSERVABLES}


def _z(a: np.ndarray, b: np.ndarray) -> float:
    sigma = math.hypot(a.std(ddof=1) / math.sqrt(a.size), b.std(ddof=1) / math.sqrt(b.size))
    return (b.mean() - a.mean()) / sigma


@pytest.mark.parametrize("kind", ["disk", "wall"])
def test_head_on_restitution_agrees_with_pymunk(kind):
    """Both impulse engines give the Scene's e exactly (the soft model's is its derived e)."""
    out = {name: engines.get(name).impacts(engines.get(name).default_config()) for name in ("box2d", "pymunk")}
    assert out["box2d"][f"e_{kind}"] == pytest.approx(out["pymunk"][f"e_{kind}"], rel=1e-4)


@pytest.mark.slow
def test_few_disks_cluster_and_wall_rotation_agree():
    """N = 10, three seeds: the rotation regime (co-rotating) in all three engines; Box2D's seed means within
    4 sigma (+ 5 %) of pymunk's and of the soft disks'."""
    seeds = [0, 1, 2]
    box = _seed_values("box2d", 10, seeds)
    for other in ("pymunk", "dem"):
        ref = _seed_values(other, 10, seeds)
        for key, _ in OBSERVABLES:
            a, b = ref[key], box[key]
            assert a.mean() > 0 and b.mean() > 0, (key, other, a, b)
            sigma = math.hypot(a.std(ddof=1) / math.sqrt(3), b.std(ddof=1) / math.sqrt(3))
            assert abs(a.mean() - b.mean()) < 4 * sigma + 0.05 * abs(a.mean()), (key, other, a, b)


@pytest.mark.slow
def test_dense_pack_counter_rotates_as_in_pymunk():
    """N = 37, four seeds: counter-rotation (every seed mean below zero by 4 standard errors) in Box2D, and its
    seed means within 4 sigma of pymunk's for f, Omega_L and the wall layer."""
    seeds = [0, 1, 2, 3]
    box = _seed_values("box2d", 37, seeds)
    pm = _seed_values("pymunk", 37, seeds)
    for key, _ in OBSERVABLES:
        b = box[key]
        assert b.mean() + 4 * b.std(ddof=1) / math.sqrt(b.size) < 0, (key, b)
        assert abs(_z(pm[key], b)) < 4, (key, pm[key], b)

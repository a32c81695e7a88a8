"""Behaviour unchanged: short runs of both engines reproduce the outputs recorded before the restructuring.

The goldens (tests/golden/golden.npz, made by tests/golden/make_golden.py at revision cf33a55, before the
house issue moved any code) hold every frame of a few public-API runs: the reference engine alone, with
Gear-5, a batch of three systems, without friction and with clipping, with different disk and wall mu, and
pymunk. Positions must agree to 1e-9 cm, velocities to 1e-7 cm/s, angles/spins to 1e-7 (rad, rad/s): round-
off from a changed summation order is ~1e-14 here; a changed law, step or placement is >1e-6 at once.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parents[1] / "golden"))
import make_golden  # noqa: E402

GOLDEN = np.load(Path(__file__).parents[1] / "golden" / "golden.npz")
TOL = {"pos": 1e-9, "vel": 1e-7, "angle": 1e-7, "spin": 1e-7}


def _names():
    return sorted({k.split("/")[0] for k in GOLDEN.files})


@pytest.fixture(scope="module")
def runs():
    return dict(make_golden.cases())


@pytest.mark.slow
@pytest.mark.parametrize("name", _names())
def test_golden_reproduced(runs, name):
    trajs = runs[name]
    for s, tr in enumerate(trajs):
        np.testing.assert_array_equal(tr.t, GOLDEN[f"{name}/{s}/t"])
        for field, tol in TOL.items():
            want = GOLDEN[f"{name}/{s}/{field}"]
            got = getattr(tr, field)
            assert got.shape == want.shape, f"{name}[{s}].{field} shape"
            err = float(np.max(np.abs(got - want)))
            assert err <= tol, f"{name}[{s}].{field} differs from the golden by {err:.3g} (> {tol:g})"

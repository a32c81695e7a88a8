"""reference_dem/dem/compiled/kernels.py: the laws' ``np`` in the kernel (SCALAR_NP) gives numba's numbers.

The row loop compiles each law's pointwise function with ``np`` bound to SCALAR_NP, whose maximum and minimum
of two floats are compare-selects (issue 32: numba's np.maximum / np.minimum take three compares and three
selects each, which made the spring law's clamp chain the largest part of its step's distance to a minimal
loop). They must give numba's np.maximum / np.minimum bit for bit on every pair of floats, signed zeros and
NaN included, so that the compiled path keeps agreeing with the numpy path (tests/dem/test_numba_backend.py
checks whole runs).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from reference_dem.dem import compiled, laws

pytestmark = pytest.mark.skipif(not compiled.numba_available(), reason="numba not installed")

#: Every kind of float a clamp meets: signed zeros, infinities, NaNs of both signs, tiny and ordinary numbers.
SPECIAL = [-np.inf, -2.5, -1e-300, -0.0, 0.0, 5e-324, 1e-300, 1.0, 2.5, np.inf, np.nan, -np.nan]


def _bits(x: float) -> int:
    return int(np.float64(x).view(np.int64))


@pytest.mark.parametrize("name", ["maximum", "minimum"])
def test_scalar_maximum_and_minimum_are_numbas_bit_for_bit(name):
    import numba

    from reference_dem.dem.compiled import kernels

    numba_fn = numba.njit({"maximum": lambda a, b: np.maximum(a, b), "minimum": lambda a, b: np.minimum(a, b)}[name])
    ours = getattr(kernels.SCALAR_NP, name)  # a numba dispatcher, called here as compiled on its own
    rng = np.random.default_rng(0)
    values = SPECIAL + list(rng.normal(size=20)) + list(rng.choice([-1.0, 1.0], 10))  # ties among the draws
    for a, b in itertools.product(values, repeat=2):
        assert _bits(ours(a, b)) == _bits(numba_fn(a, b)), (name, a, b)


def test_the_spring_law_compiled_with_scalar_numpy_equals_its_numpy_form():
    """cundall_strack through kernels.scalar_law (as the row loop compiles it) against numpy lifting the same
    function over arrays and against numba compiling it as it stands: the same bits, sliding and sticking rows,
    new and continuing contacts."""
    import numba

    from reference_dem.dem.compiled.kernels import scalar_law

    plain = numba.njit(error_model="numpy", inline="always")(laws.cundall_strack)
    fast = scalar_law(plain)
    assert fast.py_func is not laws.cundall_strack and fast.targetoptions == plain.targetoptions
    assert fast.py_func.__code__ is laws.cundall_strack.__code__ and fast.py_func.__globals__["np"] is not np

    @numba.njit(error_model="numpy")
    def run(f, args):
        out = np.empty((len(args), 2))
        for r in range(len(args)):
            a = args[r]
            out[r, 0], out[r, 1] = f(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10])
        return out

    rng = np.random.default_rng(1)
    n = 4000
    args = np.column_stack([
        rng.normal(0, 30, n),             # vt [cm/s]
        rng.normal(0, 1e-3, n),           # disp [cm]
        rng.normal(2e3, 3e3, n),          # fn [dyn] (some attractive)
        rng.uniform(0, 1e-2, n),          # xi [cm]
        rng.normal(0, 30, n),             # vn [cm/s]
        rng.normal(0, 1e-3, n),           # zeta [cm]
        rng.choice([0.0, 1.0], n),        # touch
        np.full(n, 5e-5), np.full(n, 3e6), np.full(n, 50.0), rng.choice([0.0, 0.2, 0.5], n)])  # dt k_t c_t mu
    numpy_ft, numpy_z = laws.cundall_strack(*args.T)
    got, before = run(fast, args), run(plain, args)
    assert np.array_equal(got.view(np.int64), before.view(np.int64))
    assert np.array_equal(got[:, 0], numpy_ft) and np.array_equal(got[:, 1], numpy_z)
    assert 0.05 < np.mean(np.abs(got[:, 0]) == args[:, 10] * np.abs(args[:, 2])) < 0.95  # both regimes ran

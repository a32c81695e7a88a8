"""Fixtures shared by the soft-disk engine's tests."""

from __future__ import annotations

import functools

import pytest

from reference_dem.dem.impacts import impact_errors


@pytest.fixture(scope="session")
def impacts():
    """``reference_dem.dem.impacts.impact_errors(kind, integrator, tc_over_dt, n_phase=16)``, each case computed
    once per session: the head-on, worst-phase and order tests read the same impacts (t_c/dt = 50.37, 100.37,
    200.37 against the wall; 16 onset phases each). Numpy force kernel only: a test that swaps the kernel (the
    compiled backend's reruns) passes ``impact_errors`` itself."""
    return functools.lru_cache(maxsize=None)(impact_errors)

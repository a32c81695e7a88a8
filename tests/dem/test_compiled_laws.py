"""reference_dem/dem/compiled/build.py: the compiled row loop is built from the registered laws themselves.

A law registered in laws.TANGENTIAL_LAWS runs compiled with no edit in compiled/: its pointwise function's
arguments are matched by name (kernel inputs, its state, its params in the law's own order), and the run
agrees with the numpy path bit for bit. A pointwise function that asks for something the kernel does not
have is refused in one line naming the law and the argument.
"""

from __future__ import annotations

import numpy as np
import pytest

from reference_dem import DemConfig, Scene, simulate
from reference_dem.dem import compiled, laws

pytestmark = pytest.mark.skipif(not compiled.numba_available(), reason="numba not installed")


def toy_drag(fn, vt, mu, c):  # noqa: ANN001, ANN201 - floats or arrays
    """A toy tangential law: half the paper's viscous force, its cap mu |F_N| / 2 (arguments deliberately in
    another order than ``params``)."""
    cap = 0.5 * mu * np.abs(fn)
    return np.minimum(np.maximum(-0.5 * c * vt, -cap), cap)


class ToyDrag(laws.Law):
    name = "toy_drag"
    params = ("c", "mu")
    pointwise = staticmethod(toy_drag)

    @classmethod
    def coefficients(cls, scene, config, kind):
        return {"c": scene.m_eff(kind) * scene.gamma_t, "mu": scene.mu_disk if kind == "disk" else scene.mu_wall}

    def force(self, vt, fn, xi, vn, coef, rows):
        return toy_drag(fn, vt, coef("mu"), coef("c"))


def bad_law(vt, fn, mystery, c):  # noqa: ANN001, ANN201
    return -c * vt


class BadLaw(ToyDrag):
    name = "bad_law"
    pointwise = staticmethod(bad_law)


@pytest.fixture
def registered(monkeypatch):
    monkeypatch.setitem(laws.TANGENTIAL_LAWS, ToyDrag.name, ToyDrag)
    monkeypatch.setitem(laws.TANGENTIAL_LAWS, BadLaw.name, BadLaw)


def test_a_registered_toy_law_runs_compiled_bit_for_bit(registered):
    assert "toy_drag" in compiled.compiled_laws()
    scenes = [Scene(n=20), Scene(n=7, mu_disk=0.3)]
    runs = {be: simulate(scenes, DemConfig(tangential="toy_drag", backend=be, skin=0.05), periods=0.1, seed=[1, 2])
            for be in ("numpy", "numba")}
    for a, b in zip(runs["numpy"], runs["numba"], strict=True):
        assert b.info["backend"] == "numba" and b.info["neighbour_builds"] > 2
        for f in ("pos", "vel", "angle", "spin"):
            np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    viscous = simulate(scenes[0], DemConfig(backend="numba", skin=0.05), periods=0.1, seed=1)
    assert np.abs(viscous.spin - runs["numba"][0].spin).max() > 1e-3  # the toy law really ran


def test_a_pointwise_function_with_an_unknown_argument_is_refused(registered):
    with pytest.raises(TypeError, match=r"law 'bad_law': its pointwise function bad_law\(\) takes 'mystery'"):
        simulate(Scene(n=3), DemConfig(tangential="bad_law", backend="numba"), periods=0.01)


def test_each_law_pair_is_compiled_once_per_process():
    from reference_dem.dem.compiled.build import kernels_for

    n = laws.NORMAL_LAWS[laws.NORMAL_LAW](DemConfig())
    t = laws.TANGENTIAL_LAWS["viscous"](DemConfig())
    assert kernels_for(n, t) is kernels_for(laws.NORMAL_LAWS[laws.NORMAL_LAW](DemConfig()), t)
    clipped = laws.NORMAL_LAWS[laws.NORMAL_LAW](DemConfig(clip_attraction=True))
    assert kernels_for(clipped, t) is not kernels_for(n, t)  # another pointwise variant, another kernel


def test_friction_is_a_compile_time_flag_with_its_own_module():
    """Whether the run integrates spins is a constant of the generated row loop (issue 32: its run-time tests cost
    ~6 % of the spring law's step at N = 1000): a frictionless Layout gets the FRIC = False module, a frictional one
    the FRIC = True module, and the two have different files (numba's cache must not hand one to the other)."""
    from reference_dem.dem.compiled import build
    from reference_dem.dem.compiled.engine import Layout

    cfg = DemConfig(backend="numba")
    n, t = laws.NORMAL_LAWS[laws.NORMAL_LAW](cfg), laws.TANGENTIAL_LAWS["viscous"](cfg)
    (on, stem_on, _), (off, stem_off, _) = build._module_text(n, t, True), build._module_text(n, t, False)
    assert "\nFRIC = True\n" in on and "\nFRIC = False\n" in off and stem_on != stem_off
    frictional, frictionless = Layout([Scene(n=3)], cfg), Layout([Scene(n=3, mu_disk=0.0, mu_wall=0.0)], cfg)
    assert (frictional.dim, frictional.kernels.FRIC) == (3, True)
    assert (frictionless.dim, frictionless.kernels.FRIC) == (2, False)
    assert frictional.kernels is build.kernels_for(n, t) and frictionless.kernels is build.kernels_for(n, t, False)

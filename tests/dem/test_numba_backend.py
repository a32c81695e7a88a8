"""The compiled (numba) backend against the numpy reference path, and the analytic checks on it.

Agreement: the kernel mirrors the numpy path operation for operation (same expressions, bincount's
summation order), so the two agree bit for bit in practice; the tests demand <= 1e-10 relative (issue 15)
and report the level seen in their failure messages. The analytic checks are the numpy engine's own test
functions (tests/dem/test_dem_contact.py, test_dem_engine.py, test_dem_integrators.py), run with ``simulate``
sent to the compiled loop and the impact helpers' force swapped for the compiled force kernel.
Systems are small so that the suite stays fast (the kernels compile once, cached on disk).
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

from reference_dem import DemConfig, Scene, SimulationError, initial_state, simulate
from reference_dem.dem import compiled, impacts
from reference_dem.dem import engine as engine_mod
from reference_dem.dem.contact import ContactForces
from reference_dem.dem.neighbours import NeighbourList

from . import test_dem_contact, test_dem_engine, test_dem_integrators

if compiled.numba_available():
    from reference_dem.dem.compiled import kernels
    from reference_dem.dem.compiled.engine import CompiledForces
#: Tests that need numba (all but those in RUN_WITHOUT_NUMBA, marked at the end of the module).
needs_numba = pytest.mark.skipif(not compiled.numba_available(), reason="numba not installed: pip install -e '.[fast]'")
RUN_WITHOUT_NUMBA = ("test_an_older_config_dict_without_backend_loads_as_auto",
                     "test_without_numba_a_clear_error_or_one_warning")

LAWS = [t for t in compiled.compiled_laws() if t in ("viscous", "spring")]
REL = 1e-10


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


def _both(scenes, cfg: DemConfig, **kw):
    out = {}
    for be in ("numpy", "numba"):
        out[be] = simulate(scenes, cfg.replace(backend=be), **kw)
    return out


# ---- agreement of whole runs ---------------------------------------------------------------------
@pytest.mark.parametrize("clip", [False, True])
@pytest.mark.parametrize("law", LAWS)
def test_backends_agree_after_200_steps_of_a_driven_n37_system(law, clip):
    sc = Scene(n=37)
    cfg = DemConfig(tangential=law, clip_attraction=clip)
    runs = _both(sc, cfg, periods=200 * cfg.dt / sc.period, sample_every=50, seed=3)
    a, b = runs["numpy"], runs["numba"]
    assert a.info["backend"] == "numpy" and b.info["backend"] == "numba"
    assert b.info["steps"] == 200 and b.info["spins_integrated"]
    for f in ("pos", "vel", "angle", "spin"):
        err = _rel(getattr(b, f), getattr(a, f))
        assert err <= REL, f"{law} clip={clip}: {f} differs by {err:.3g} relative"
    assert np.abs(a.spin).max() > 0.1  # friction really acted (spins driven from zero)


@pytest.mark.parametrize("rule", ["total", "spring_only"])
def test_backends_agree_for_both_coulomb_rules_of_the_spring(rule):
    """Each rule of the spring law (laws.COULOMB_RULES) compiled; the rules differ in a driven N = 37 run."""
    sc = Scene(n=37)
    cfg = DemConfig(tangential="spring", tangential_coulomb=rule)
    runs = _both(sc, cfg, periods=400 * cfg.dt / sc.period, sample_every=50, seed=3)
    for f in ("pos", "vel", "angle", "spin"):
        err = _rel(getattr(runs["numba"], f), getattr(runs["numpy"], f))
        assert err <= REL, f"{rule}: {f} differs by {err:.3g} relative"
    other = simulate(sc, cfg.replace(tangential_coulomb="spring_only" if rule == "total" else "total"),
                     periods=400 * cfg.dt / sc.period, sample_every=50, seed=3)
    assert np.abs(other.spin - runs["numba"].spin).max() > 1e-3  # the rule really changed the run


@pytest.mark.parametrize("law", LAWS)
def test_backends_agree_on_a_mixed_batch_and_a_system_in_a_batch_is_the_system_alone(law):
    """Mixed N, sense and mu (per-disk coefficient arrays), long enough for neighbour rebuilds."""
    scenes = [Scene(n=7), Scene(n=1), Scene(n=20, mu_disk=0.3), Scene(n=12, sense=-1)]
    seeds = [3, 1, 2, 5]
    cfg = DemConfig(tangential=law, skin=0.05)
    runs = _both(scenes, cfg, periods=0.1, seed=seeds)
    assert runs["numba"][0].info["neighbour_builds"] == runs["numpy"][0].info["neighbour_builds"] > 2
    for s, sc in enumerate(scenes):
        for f in ("pos", "vel", "angle", "spin"):
            err = _rel(getattr(runs["numba"][s], f), getattr(runs["numpy"][s], f))
            assert err <= REL, f"system {s}: {f} {err:.3g}"
        alone = simulate(sc, cfg.replace(backend="numba"), periods=0.1, seed=seeds[s])
        for f in ("pos", "vel", "angle", "spin"):
            assert np.abs(getattr(alone, f) - getattr(runs["numba"][s], f)).max() <= 1e-12, (s, f)


def test_backends_agree_without_friction_and_only_requested_fields_are_stored():
    sc = Scene(n=6, mu_disk=0.0, mu_wall=0.0)
    pos, vel = initial_state(sc, 0)
    init = {"pos": pos, "vel": vel, "spin": np.full(6, 3.0)}
    runs = _both(sc, DemConfig(), periods=0.05, initial=init, fields=("angle",), sample_every=30, settle=0.01)
    a, b = runs["numpy"], runs["numba"]
    assert b.info["spins_integrated"] is False and b.vel is None and b.spin is None
    assert np.array_equal(a.t, b.t) and _rel(b.pos, a.pos) <= REL and _rel(b.angle, a.angle) <= REL


def test_cell_list_of_a_large_system_gives_the_same_run():
    """N = 150 > BRUTE_MAX_N: the kernel pairs through its cell list (the numpy path through cells.py)."""
    sc = Scene(n=150, dish_radius=12.0)
    assert sc.n > kernels.BRUTE_MAX_N
    runs = _both(sc, DemConfig(skin=0.05), periods=0.02, seed=1)
    assert runs["numba"].info["neighbour_builds"] == runs["numpy"].info["neighbour_builds"]
    assert _rel(runs["numba"].pos, runs["numpy"].pos) <= REL
    assert _rel(runs["numba"].spin, runs["numpy"].spin) <= REL


@pytest.mark.parametrize("seed", range(4))
def test_pair_lists_equal_the_numpy_neighbour_list(seed):
    rng = np.random.default_rng(seed)
    m_per = [30, 1, 90, 2]
    system = np.repeat(np.arange(4), m_per)
    rel = rng.uniform(-4.5, 4.5, size=(sum(m_per), 2))
    nl = NeighbourList(system, 4, 0.6115, 5.2, 0.15)
    nl.build(rel)
    offsets = np.concatenate([[0], np.cumsum(m_per)]).astype(np.int64)
    for brute_max in (0, kernels.BRUTE_MAX_N, 10**6):  # cell list, the default split, brute force
        pi, pj, n = kernels.build_pairs(rel[:, 0].copy(), rel[:, 1].copy(), offsets, np.full(len(rel), 0.6115), 0.15,
                                        4, brute_max)
        assert n == len(nl.i) > 0
        assert np.array_equal(pi[:n], nl.i) and np.array_equal(pj[:n], nl.j)


# ---- forces on random contact sets -----------------------------------------------------------------
def _random_pack(rng, law):
    """Disks near the wall and each other, random velocities and spins: wall and pair contacts, some
    sliding (|c_t v_rel| > mu |F_N|) and some sticking."""
    sc = Scene(n=12, amplitude=float(rng.uniform(0, 1.5)), mu_disk=float(rng.uniform(0.1, 1.0)),
               mu_wall=float(rng.uniform(0.1, 1.0)))
    pos, _ = initial_state(sc, int(rng.integers(1000)))
    t = float(rng.uniform(0, sc.period))
    q = np.zeros((sc.n, 3))
    q[:, :2] = pos + rng.normal(scale=0.05, size=pos.shape)
    q[:, 2] = rng.uniform(-3, 3, sc.n)
    scale = 10.0 ** rng.uniform(-3, 1.5, size=(sc.n, 1))  # slow (sticking) to fast (sliding)
    v = rng.normal(size=(sc.n, 3)) * scale * np.array([30.0, 30.0, 50.0])
    return sc, DemConfig(tangential=law), t, q, v


def _regimes(sc, t, q, v) -> dict[str, int]:
    """Touching wall and pair rows, and how many of them the viscous law slides (c_t |v_rel| > mu |F_N|)."""
    r, out = sc.disk_radius, {"wall": 0, "pair": 0, "slide": 0, "stick": 0}
    xd, vd = sc.dish_position(t), sc.dish_velocity(t)
    rows = [(i, None) for i in range(sc.n)] + [(i, j) for i in range(sc.n) for j in range(i + 1, sc.n)]
    for i, j in rows:
        d = xd - q[i, :2] if j is None else q[i, :2] - q[j, :2]
        dist = np.hypot(*d)
        xi = dist - (sc.dish_radius - r) if j is None else 2 * r - dist
        if xi <= 0:
            continue
        n = d / dist
        dv = v[i, :2] - (vd if j is None else v[j, :2])
        vt = dv[1] * n[0] - dv[0] * n[1] - r * (v[i, 2] + (0.0 if j is None else v[j, 2]))
        kind = "wall" if j is None else "disk"
        fn = sc.stiffness * xi - sc.m_eff(kind) * sc.gamma_n * (dv @ n)
        mu = sc.mu_wall if j is None else sc.mu_disk
        out["wall" if j is None else "pair"] += 1
        out["slide" if sc.m_eff(kind) * sc.gamma_t * abs(vt) > mu * abs(fn) else "stick"] += 1
    return out


@pytest.mark.parametrize("law", LAWS)
def test_forces_equal_on_random_contact_sets_with_walls_sliding_and_sticking(law):
    rng = np.random.default_rng(7)
    seen = {"wall": 0, "pair": 0, "slide": 0, "stick": 0}
    for _ in range(40):
        sc, cfg, t, q, v = _random_pack(rng, law)
        ref, fast = ContactForces([sc], cfg), CompiledForces([sc], cfg)
        for _step in range(3):  # three committed evaluations: the spring's history is exercised too
            a_ref, a_fast = ref(t, q, v), fast(t, q, v)
            assert _rel(a_fast, a_ref) <= 1e-14, f"{law}: {_rel(a_fast, a_ref):.3g}"
            ref.commit()
            fast.commit()
            q = q + 1e-4 * v
            t += 1e-4
        for key, count in _regimes(sc, t, q, v).items():
            seen[key] += count
    assert min(seen.values()) > 10, seen


# ---- the numpy engine's analytic tests, on the compiled backend --------------------------------------
@pytest.fixture
def compiled_backend(monkeypatch):
    """simulate() runs the compiled loop (recorded), the impact helpers use the compiled force kernel."""
    used = []

    def resolve(config):
        assert config.integrator == "verlet"
        used.append(config)
        return "numba"

    monkeypatch.setattr(engine_mod, "resolve_backend", resolve)
    monkeypatch.setattr(impacts, "ContactForces", CompiledForces)
    return used


@pytest.mark.parametrize("kind", ["disk", "wall"])
def test_restitution_and_contact_time_compiled(compiled_backend, kind):
    # impact_errors itself, not the session's cache of the numpy runs: these impacts are the compiled kernel's.
    test_dem_contact.test_head_on_restitution_and_duration("verlet", kind, impacts.impact_errors)
    test_dem_contact.test_clipped_attraction_raises_restitution()


def test_coulomb_sliding_and_rolling_regimes_compiled(compiled_backend):
    test_dem_contact.test_oblique_sliding_regime("verlet")
    for ratio in (0.2, 0.5):
        test_dem_contact.test_oblique_rolling_regime("verlet", ratio)


@pytest.mark.parametrize("sense", [1, -1])
def test_single_disk_rolls_compiled(compiled_backend, sense):
    test_dem_engine.test_single_disk_rolls_along_wall_in_swirl_sense(sense)
    assert compiled_backend


def test_energy_momentum_and_engine_behaviour_compiled(compiled_backend):
    test_dem_integrators.test_energy_conserved_without_dissipation("verlet")
    test_dem_integrators.test_momentum_of_free_disks_conserved("verlet")
    test_dem_engine.test_spins_skipped_without_friction()
    test_dem_engine.test_static_dish_disk_at_rest_stays()
    test_dem_engine.test_escape_and_nan_name_system_disk_time()
    test_dem_engine.test_skin_does_not_change_the_trajectory()
    assert len(compiled_backend) >= 8


def test_impact_helpers_really_ran_compiled(compiled_backend):
    r = impacts.head_on("wall", "verlet", 200.0)
    assert isinstance(impacts.ContactForces([Scene(n=1)]), CompiledForces) and r["e_rel_err"] < 1e-2


# ---- guards --------------------------------------------------------------------------------------
def _deep_pair(sc):
    pos, vel = initial_state(sc, 0)
    pos[1] = pos[0] + np.array([1.2 * sc.disk_radius, 0.0])  # 0.8 r overlap
    return {"pos": pos, "vel": vel}


def _deep_wall(sc):
    pos, vel = initial_state(sc, 0)
    pos[2] = sc.dish_position(0.0) + np.array([sc.dish_radius - 0.5 * sc.disk_radius, 0.0])
    return {"pos": pos, "vel": vel}


@pytest.mark.parametrize("make", [_deep_pair, _deep_wall])
def test_guards_give_the_numpy_messages(make):
    scenes = [Scene(n=3), Scene(n=5)]
    init = [None, make(scenes[1])]
    errs = {}
    for be in ("numpy", "numba"):
        with pytest.raises(SimulationError) as err:
            simulate(scenes, DemConfig(backend=be), periods=0.05, initial=init)
        errs[be] = err.value
    assert str(errs["numba"]) == str(errs["numpy"]) and "overlap" in str(errs["numpy"])
    assert (errs["numba"].system, errs["numba"].disk, errs["numba"].time) == (
        errs["numpy"].system, errs["numpy"].disk, errs["numpy"].time)


def test_a_blow_up_mid_run_stops_both_backends_at_the_same_step():
    sc = Scene(n=8)
    pos, vel = initial_state(sc, 1)
    vel[3] = [4e3, 0.0]
    cfg = DemConfig(check_every=7)
    errs = []
    for be in ("numpy", "numba"):
        with pytest.raises(SimulationError) as err:
            simulate(sc, cfg.replace(backend=be), periods=0.2, initial={"pos": pos, "vel": vel})
        errs.append(err.value)
    assert str(errs[0]) == str(errs[1]) and errs[0].time > 0


# ---- selection ------------------------------------------------------------------------------------
def test_backend_recorded_and_auto_picks_numba_for_verlet_numpy_for_gear5():
    sc = Scene(n=3)
    assert simulate(sc, periods=0.01).info["backend"] == "numba"
    assert simulate(sc, DemConfig(integrator="gear5", dt=1.5e-5), periods=0.01).info["backend"] == "numpy"
    with pytest.raises(ValueError, match="gear5"):
        simulate(sc, DemConfig(integrator="gear5", dt=1.5e-5, backend="numba"), periods=0.01)
    with pytest.raises(ValueError, match="DemConfig.backend"):
        DemConfig(backend="cuda")


def test_an_older_config_dict_without_backend_loads_as_auto():
    d = DemConfig().to_dict()
    del d["backend"]
    assert DemConfig.from_dict(d).backend == "auto"


def test_without_numba_a_clear_error_or_one_warning(monkeypatch):
    monkeypatch.setitem(sys.modules, "numba", None)  # `import numba` now raises ImportError
    monkeypatch.setattr(compiled, "_numba_ok", None)
    monkeypatch.setattr(compiled, "_said", False)
    with pytest.raises(ValueError, match=r"backend='numba' needs numba.*pip install -e '\.\[fast\]'"):
        simulate(Scene(n=2), DemConfig(backend="numba"), periods=0.01)
    with pytest.warns(RuntimeWarning, match="numba is not installed") as record:
        a = simulate(Scene(n=2), periods=0.01)
        b = simulate(Scene(n=2), periods=0.01)
    assert len(record) == 1 and a.info["backend"] == b.info["backend"] == "numpy"


@pytest.mark.skipif("spring" not in compiled.compiled_laws(), reason="spring law not compiled")
def test_compiled_spring_history_survives_a_rebuild_at_every_step():
    """skin = 0: the kernel rebuilds its list at every step (the listed pairs are the touching ones), so
    zeta is carried through a remap each step; the run equals the default-skin run."""
    sc = Scene(n=20, mu_disk=0.5, mu_wall=0.5)
    cfg = DemConfig(tangential="spring", backend="numba")
    base = simulate(sc, cfg, periods=0.1, seed=4)
    every = simulate(sc, cfg.replace(skin=0.0), periods=0.1, seed=4)
    assert every.info["neighbour_builds"] >= every.info["steps"] > 20 * base.info["neighbour_builds"]
    assert np.array_equal(every.pos, base.pos) and np.array_equal(every.spin, base.spin)


for _name, _test in list(globals().items()):
    if _name.startswith("test_") and callable(_test) and _name not in RUN_WITHOUT_NUMBA:  # not the test modules
        globals()[_name] = needs_numba(_test)

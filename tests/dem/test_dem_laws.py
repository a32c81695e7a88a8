"""The contact-law seam of the soft-disk engine: contact rows, registered laws, trial/commit, pair map."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reference_dem import Scene
from reference_dem.dem import DemConfig, laws, simulate
from reference_dem.dem.contact import ContactForces
from reference_dem.dem.neighbours import NeighbourList


def _naive_forces(sc: Scene, q, v, t=0.0):
    """The paper's law by explicit loops over disk pairs and walls (an independent coding)."""
    n = sc.n
    a = np.zeros((n, 3))
    xd, vd = sc.dish_position(t), sc.dish_velocity(t)
    r = sc.disk_radius

    def apply(i, j, nvec, xi, dv, wsum, m_eff, mu):
        tvec = np.array([-nvec[1], nvec[0]])
        fn = sc.stiffness * xi - m_eff * sc.gamma_n * dv @ nvec
        vrel = dv @ tvec - r * wsum
        ft = -math.copysign(min(m_eff * sc.gamma_t * abs(vrel), mu * abs(fn)), vrel)
        force = fn * nvec + ft * tvec
        a[i, :2] += force / sc.mass
        a[i, 2] += -r * ft / sc.inertia
        if j is not None:
            a[j, :2] -= force / sc.mass
            a[j, 2] += -r * ft / sc.inertia

    for i in range(n):
        for j in range(i + 1, n):
            d = q[i, :2] - q[j, :2]
            dist = np.linalg.norm(d)
            if dist < 2 * r:
                apply(i, j, d / dist, 2 * r - dist, v[i, :2] - v[j, :2], v[i, 2] + v[j, 2], sc.mass / 2, sc.mu_disk)
        rel = q[i, :2] - xd
        dist = np.linalg.norm(rel)
        if dist > sc.dish_radius - r:
            apply(i, None, -rel / dist, dist - (sc.dish_radius - r), v[i, :2] - vd, v[i, 2], sc.mass, sc.mu_wall)
    return a


@pytest.mark.parametrize("seed", range(5))
def test_contact_rows_reproduce_a_naive_loop(seed):
    """Pairs and walls as rows of one set of arrays give the law written out contact by contact."""
    rng = np.random.default_rng(seed)
    sc = Scene(n=12, dish_radius=2.2, mu_disk=0.3, mu_wall=0.7)  # crowded: many pair and wall contacts
    t = rng.uniform(0, 1)
    q = np.zeros((sc.n, 3))
    phi = rng.uniform(0, 2 * np.pi, sc.n)
    rho = (sc.dish_radius - sc.disk_radius) * np.sqrt(rng.uniform(0.3, 1.02, sc.n))
    q[:, :2] = sc.dish_position(t) + np.stack([rho * np.cos(phi), rho * np.sin(phi)], axis=1)
    v = rng.normal(size=(sc.n, 3)) * [20.0, 20.0, 30.0]
    got = ContactForces([sc])(t, q, v)
    want = _naive_forces(sc, q, v, t)
    assert np.abs(want).max() > 0
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-9 * np.abs(want).max())


def test_pointwise_laws_work_on_scalars_and_arrays():
    xi, vn, vt = np.array([1e-3, 2e-3]), np.array([-3.0, 4.0]), np.array([0.5, -7.0])
    fn = laws.spring_dashpot(xi, vn, 8e6, 1.3e3)
    ft = laws.viscous_coulomb(vt, fn, 5e3, 0.5)
    for k in range(2):
        f = laws.spring_dashpot(float(xi[k]), float(vn[k]), 8e6, 1.3e3)
        assert f == fn[k]
        assert laws.viscous_coulomb(float(vt[k]), f, 5e3, 0.5) == ft[k]
    assert laws.spring_dashpot_clipped(0.0, 1.0, 8e6, 1.3e3) == 0.0


def test_laws_are_registered_and_supply_the_guard():
    assert "viscous" in laws.TANGENTIAL_LAWS and laws.NORMAL_LAW in laws.NORMAL_LAWS
    rep = DemConfig().stability(Scene())
    assert set(rep["limits"]) == {"normal_disk", "normal_wall", "tangential_viscous"}
    assert rep["dt_limit"] == min(rep["limits"].values())
    assert rep["tangential"]["law"] == "viscous"


def test_config_tangential_field_is_validated_and_round_trips():
    with pytest.raises(ValueError, match=r"DemConfig.tangential must be one of"):
        DemConfig(tangential="sticky")
    cfg = DemConfig()
    assert DemConfig.from_dict(cfg.to_dict()) == cfg
    old = {k: v for k, v in cfg.to_dict().items() if k != "tangential"}  # a results table from before
    assert DemConfig.from_dict(old).tangential == "viscous"
    tr = simulate(Scene(n=2), DemConfig(), periods=0.01)
    assert tr.config["tangential"] == "viscous"


def test_pair_map_follows_pairs_across_rebuilds():
    rng = np.random.default_rng(4)
    m = 60
    nl = NeighbourList(np.zeros(m, dtype=int), 1, 0.3, 5.0, 0.2)
    x = rng.uniform(-3, 3, size=(m, 2))
    nl.build(x)
    assert (nl.pair_map == -1).all()
    for _ in range(5):
        old = list(zip(nl.i.tolist(), nl.j.tolist(), strict=True))
        x = x + rng.normal(scale=0.15, size=x.shape)
        pmap = nl.build(x)
        new = list(zip(nl.i.tolist(), nl.j.tolist(), strict=True))
        assert len(pmap) == len(new)
        for k, pair in enumerate(new):
            if pmap[k] >= 0:
                assert old[pmap[k]] == pair
            else:
                assert pair not in old
        assert (pmap >= 0).sum() > 0 and (pmap < 0).sum() > 0  # both kinds happen


class _Counting(laws.ViscousCoulomb):
    """The viscous law plus a per-row counter of accepted steps in contact (tests the seam's state hooks)."""

    name = "counting"
    stateful = True
    log: list = []

    def start(self, rows):
        self.count = np.zeros(rows)
        self.trial = None
        _Counting.log.append(("start", rows))

    def remap(self, old_row):
        new = np.zeros(len(old_row))
        keep = old_row >= 0
        new[keep] = self.count[old_row[keep]]
        self.count = new
        _Counting.log.append(("remap", len(old_row)))

    def force(self, vt, fn, xi, vn, coef, rows):
        self.trial = (rows, self.count[rows] + 1)
        return super().force(vt, fn, xi, vn, coef, rows)

    def commit(self):
        rows, value = self.trial
        self.count[:] = 0
        self.count[rows] = value
        _Counting.log.append(("commit", None))


@pytest.mark.parametrize("integrator, dt", [("verlet", 5e-5), ("gear5", 1e-5)])
def test_state_hooks_trial_evaluations_and_commit(monkeypatch, integrator, dt):
    """Evaluations are trials (Gear-5's start evaluates three times, and commits nothing); the engine
    commits once per accepted step; state survives rebuilds (remap) and restarts when a contact opens."""
    monkeypatch.setitem(laws.TANGENTIAL_LAWS, "counting", _Counting)
    _Counting.log = []
    # The numpy path (the seam lives there; a compiled backend, when DemConfig has one, has its own loop).
    numpy_path = {"backend": "numpy"} if "backend" in DemConfig.__dataclass_fields__ else {}
    cfg = DemConfig(integrator=integrator, dt=dt, tangential="counting", skin=0.02, **numpy_path)
    periods = 0.05
    ref = simulate(Scene(n=20), DemConfig(integrator=integrator, dt=dt, skin=0.02, **numpy_path), periods=periods,
                   seed=3)
    tr = simulate(Scene(n=20), cfg, periods=periods, seed=3)
    np.testing.assert_array_equal(tr.pos, ref.pos)  # the state hooks do not change the viscous law
    kinds = [k for k, _ in _Counting.log]
    assert kinds[0] == "start" and "remap" in kinds
    assert kinds.count("commit") == tr.info["steps"]

"""The floor-contact record of a run on a floor (reference_dem.floor_contact: airborne_fraction, max_hop,
max_floor_penetration, mean_floor_penetration over the recorded frames), one definition for every floor engine:
against a naive loop over stored heights (random ones, and a stored run's, each engine's record of its own frames
and a streamed run's), against closed forms (a sphere resting on the floor; a sphere thrown up from touching:
its hop v0^2 / 2g and its time in the air 2 v0 / g; the soft floor's mean penetration m g / k_f whether the
spheres rest or hop), and in the floor study's rows (its own columns, NaN in a table that predates them, none in
a planar study's). CGS units."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from reference_dem import Scene
from reference_dem import accumulate as acc
from reference_dem.dem import DemConfig
from reference_dem.dem import simulate as dem_simulate
from reference_dem.dem.floor import GRAVITY, resting_penetration
from reference_dem.floor_contact import AIRBORNE_TOLERANCE, KEYS, FloorContact, floor_contact, no_floor, recorded
from studies import cli

G = GRAVITY
K = 0.4
STATIC = Scene(n=1, inertia_factor=K, amplitude=0.0)  # a dish at rest, centred on the origin
RESULTS = Path(__file__).resolve().parents[2] / "studies" / "results"


def naive(z: np.ndarray, r: float) -> dict[str, float]:
    """The four keys by a loop over every sphere-frame (the module docstring's definitions)."""
    count = air = 0
    top, deep, depth = 0.0, 0.0, 0.0
    for frame in np.asarray(z):
        for zi in frame:
            count += 1
            air += (zi - r) > AIRBORNE_TOLERANCE
            top = max(top, zi - r)
            deep = max(deep, r - zi)
            depth += max(0.0, r - zi)
    return {"airborne_fraction": air / count, "max_hop": top, "max_floor_penetration": deep,
            "mean_floor_penetration": depth / count}


def assert_same(a: dict, b: dict, rel: float = 1e-12) -> None:
    assert list(a) == list(KEYS) and set(b) == set(KEYS)
    for key in KEYS:
        assert a[key] == pytest.approx(b[key], rel=rel, abs=1e-18), key


def test_the_record_is_the_naive_loop_in_any_chunking():
    rng = np.random.default_rng(7)
    r = 0.6115
    z = r + rng.normal(0.0, 1e-3, size=(37, 9)) + np.where(rng.random((37, 9)) < 0.1, 0.02, 0.0)
    want = naive(z, r)
    assert 0 < want["airborne_fraction"] < 1 and want["max_hop"] > 0.02 and want["max_floor_penetration"] > 0
    for step in (1, 5, 37):
        c = FloorContact(r)
        for lo in range(0, len(z), step):
            c.add(z[lo:lo + step])
        assert_same(c.result(), want)
    c = FloorContact(r)
    for frame in z:  # one frame (N,) at a time, as the engines' reads hand them over
        c.add(frame)
    assert_same(c.result(), want)


def test_no_frame_no_floor_and_spheres_that_never_leave_or_never_touch():
    assert all(math.isnan(v) for v in FloorContact(1.0).result().values())
    assert list(no_floor()) == list(KEYS)
    c = FloorContact(1.0)
    c.add(np.full((3, 2), 0.999))  # always 1e-3 into the floor: no hop, not 1e-3 below zero
    assert c.result() == pytest.approx({"airborne_fraction": 0.0, "max_hop": 0.0, "max_floor_penetration": 1e-3,
                                        "mean_floor_penetration": 1e-3})
    c = FloorContact(1.0)
    c.add(np.full((3, 2), 1.5))  # always in the air: no penetration
    assert c.result() == pytest.approx({"airborne_fraction": 1.0, "max_hop": 0.5, "max_floor_penetration": 0.0,
                                        "mean_floor_penetration": 0.0})


def test_a_planar_run_has_no_floor_record():
    from studies import engines

    (tr,) = engines.get("pymunk").simulate([Scene(n=3)], None, periods=0.25, seeds=[0])
    assert tr.z is None and not recorded(tr) and "floor_contact" not in tr.info
    assert all(math.isnan(v) for v in floor_contact(tr).values())


def test_the_tolerance_comment_quotes_the_soft_floors_resting_penetration():
    """reference_dem/floor_contact.py's AIRBORNE_TOLERANCE comment: a resting sphere sits m g / k_f = 2.0e-4 cm
    below touching on the soft floor (the paper's spheres, the floor's default stiffness)."""
    assert f"{resting_penetration(Scene(inertia_factor=K), DemConfig(floor=True)):.1e}" == "2.0e-04"


# ---- the engines' records against a naive loop over their stored heights -------------------------------------
def _dem(backend: str) -> tuple:
    return "dem", {"floor": True, "mu_floor": 0.5, "backend": backend}


ENGINES = [_dem("numpy"), _dem("numba"), ("mujoco", {"floor": True, "mu_floor": 0.5}),
           ("bullet", {"floor": True, "mu_floor": 0.5})]


@pytest.mark.parametrize(("name", "settings"), ENGINES, ids=["dem-numpy", "dem-numba", "mujoco", "bullet"])
def test_each_engines_record_is_the_naive_loop_over_its_stored_frames_streamed_or_not(name, settings, monkeypatch):
    """A swirled pack (N = 6, half a period after a quarter): the run's own record (``info["floor_contact"]``, fed
    frame by frame by the engine) is the naive loop over its stored z; a run that keeps 2 frames (streamed in
    chunks of 16 frames: the recorder's buffer made small, so it flushes mid-run) records the same numbers."""
    from studies import engines

    if name == "mujoco":
        pytest.importorskip("mujoco")
    if name == "bullet":
        pytest.importorskip("pybullet")
    entry = engines.get(name)
    cfg = entry.config_from_dict({**entry.default_config().to_dict(), **settings})
    sc = Scene(n=6, inertia_factor=K)
    (stored,) = entry.simulate([sc], cfg, periods=0.5, settle=0.25, seeds=[2], sample_every=10)
    assert stored.z is not None and stored.z.shape == (stored.n_frames, 6)
    want = naive(stored.z, sc.disk_radius)
    assert want["max_floor_penetration"] > 0
    assert_same(floor_contact(stored), want)
    assert_same(stored.info["floor_contact"], want)
    monkeypatch.setattr(acc, "CHUNK_BYTES", 16 * 16 * 6 * 5)  # 16 frames a chunk (chunk_frames)
    (streamed,) = entry.simulate([sc], cfg, periods=0.5, settle=0.25, seeds=[2], sample_every=10, keep_frames=2)
    assert streamed.z is None and streamed.info["frames_recorded"] == stored.n_frames > 16
    assert_same(floor_contact(streamed), want)


# ---- closed forms -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_a_sphere_resting_on_the_soft_floor(backend):
    """Placed at its resting height (the soft floor's default start) on a static dish: penetration m g / k_f at
    every frame (1e-9), never airborne, no hop."""
    cfg = DemConfig(floor=True, backend=backend, mu_floor=0.3)
    start = {"pos": [[0.0, 0.0]], "vel": [[0.0, 0.0]]}
    tr = dem_simulate(STATIC, cfg, periods=0.25, settle=0.25, sample_every=20, initial=start)
    rest = STATIC.mass * G / cfg.floor_stiffness
    rec = floor_contact(tr)
    assert rec["airborne_fraction"] == 0.0 and rec["max_hop"] == 0.0
    assert rec["mean_floor_penetration"] == pytest.approx(rest, rel=1e-9)
    assert rec["max_floor_penetration"] == pytest.approx(rest, rel=1e-9)


def test_spheres_resting_on_mujocos_and_bullets_floors_never_leave_them():
    """Set down touching on a static dish, after a quarter period: MuJoCo's and Bullet's spheres stay in the floor
    (airborne 0, no hop) at a resting depth below the soft floor's m g / k_f (MuJoCo's impedance 0.99 holds a
    sphere at about (1 - 0.99) / 0.99 of it; Bullet at its slop, 1e-5 cm)."""
    pytest.importorskip("mujoco")
    pytest.importorskip("pybullet")
    from swirl_bullet import BulletConfig
    from swirl_bullet import simulate as bullet_simulate
    from swirl_bullet.floor import RESTING_PENETRATION
    from swirl_mujoco import MujocoConfig
    from swirl_mujoco import simulate as mujoco_simulate

    start = {"pos": [[0.0, 0.0]], "vel": [[0.0, 0.0]]}
    soft = STATIC.mass * G / DemConfig(floor=True).floor_stiffness
    mj = floor_contact(mujoco_simulate(STATIC, MujocoConfig(floor=True, mu_floor=0.3), periods=0.25, settle=0.25,
                                       sample_every=5, initial=start))
    bt = floor_contact(bullet_simulate(STATIC, BulletConfig(floor=True, mu_floor=0.3), periods=0.25, settle=0.25,
                                       sample_every=5, initial={**start, "z": [STATIC.disk_radius]}))
    for rec in (mj, bt):
        assert rec["airborne_fraction"] == 0.0 and rec["max_hop"] == 0.0
        assert 0 < rec["mean_floor_penetration"] <= rec["max_floor_penetration"] < soft
    assert mj["mean_floor_penetration"] == pytest.approx(0.01 / 0.99 * soft, rel=0.05)
    assert bt["mean_floor_penetration"] == pytest.approx(RESTING_PENETRATION, rel=1e-6)


APEX_S = 0.01


def _thrown(engine: str, dt: float) -> tuple[dict, float, float, int]:
    """A lone sphere on a static dish thrown up from touching at v0 = 0.01 s g (its apex after 0.01 s, a whole
    number of steps): the record over every step's frame for 0.05 s, the closed-form hop v0^2 / 2g [cm] and
    flight 2 v0 / g [s], the frame count."""
    v0 = APEX_S * G
    start = {"pos": [[0.0, 0.0]], "vel": [[0.0, 0.0]], "z": [STATIC.disk_radius], "vz": [v0]}
    periods = 0.05 / STATIC.period
    if engine == "bullet":
        pytest.importorskip("pybullet")
        from swirl_bullet import BulletConfig, simulate

        tr = simulate(STATIC, BulletConfig(floor=True, mu_floor=0.3, dt=dt), periods=periods, sample_every=1,
                      initial=start)
    else:
        tr = dem_simulate(STATIC, DemConfig(floor=True, backend=engine, mu_floor=0.3, dt=dt), periods=periods,
                          sample_every=1, initial=start)
    return floor_contact(tr), v0 * v0 / (2 * G), 2 * v0 / G, tr.n_frames


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_a_sphere_thrown_up_from_the_soft_floor_hops_v0_squared_over_2g(backend):
    """Velocity Verlet is exact under gravity alone and a frame falls on the apex: max_hop = v0^2 / 2g to 1e-9;
    airborne for the flight 2 v0 / g (400 frames of the 1001 at dt = 5e-5 s, give or take the two frames at
    take-off and landing, the landing's rebound at restitution 1.5e-3 being 2e-7 cm, under one step); the landing
    goes deeper than the resting penetration."""
    rec, hop, flight, frames = _thrown(backend, 5e-5)
    assert rec["max_hop"] == pytest.approx(hop, rel=1e-9)
    assert abs(rec["airborne_fraction"] * frames - flight / 5e-5) <= 2
    assert rec["max_floor_penetration"] > STATIC.mass * G / DemConfig(floor=True).floor_stiffness


def test_a_sphere_thrown_up_from_bullets_floor_hops_v0_squared_over_2g():
    """Bullet's semi-implicit Euler under gravity alone reaches v0 t - g dt^2 k (k + 1) / 2 at step k: the apex
    falls short of v0^2 / 2g by g dt t_apex / 2 (2 %, at dt = 2e-4 s), which is what the record says (1e-6);
    airborne for the flight 2 v0 / g give or take two frames."""
    dt = 2e-4
    rec, hop, flight, frames = _thrown("bullet", dt)
    k = round(APEX_S / dt)
    assert rec["max_hop"] == pytest.approx(APEX_S * G * k * dt - G * dt * dt * k * (k + 1) / 2, rel=1e-6)
    assert rec["max_hop"] == pytest.approx(hop, rel=0.025)
    assert abs(rec["airborne_fraction"] * frames - flight / dt) <= 2


def test_the_soft_floors_mean_penetration_is_m_g_over_k_f_while_spheres_hop():
    """A swirled pack at mu_floor = 0.5 (N = 12, 1 period after half a period): spheres hop (airborne > 0), yet
    the mean floor penetration is the resting m g / k_f within 2 % (the floor's force balances the weight on
    average: momentum balance, the dashpot's force integrating to zero over each contact)."""
    sc = Scene(n=12, inertia_factor=K)
    cfg = DemConfig(floor=True, backend="numba", mu_floor=0.5)
    tr = dem_simulate(sc, cfg, periods=1.0, settle=0.5, seed=0, keep_frames=1)
    rec = floor_contact(tr)
    assert rec["airborne_fraction"] > 0 and rec["max_hop"] > 0.01
    assert rec["mean_floor_penetration"] == pytest.approx(sc.mass * G / cfg.floor_stiffness, rel=0.02)


# ---- the floor study's rows ------------------------------------------------------------------------------
def test_floor_rows_carry_the_columns_planar_rows_do_not(tmp_path):
    from studies.sweep_task import BASE_COLUMNS, FLOOR_COLUMNS

    out = tmp_path / "floor"
    argv = ["study", "floor", "--n", "2", "--periods", "1", "--settle", "0", "--seeds", "1", "--engines", "dem",
            "--set-dem", "backend=numpy", "--only", "mu0.5", "--jobs", "1", "--n-boot", "20", "--out", str(out)]
    assert cli.main(argv) == 0
    runs = pd.read_csv(out / "runs.csv")
    head = list(runs.columns)
    at = head.index("measured_s")
    assert head[at + 1:at + 5] == FLOOR_COLUMNS == list(KEYS) and head[at + 5] == "periods"
    assert (runs.status == "ok").all() and np.isfinite(runs[FLOOR_COLUMNS].to_numpy()).all()
    assert (runs.mean_floor_penetration > 0).all()
    # a planar study's table has none of them
    flat = tmp_path / "flat"
    assert cli.main(["study", "reversal", "--engines", "pymunk", "--n", "2", "--periods", "1", "--settle", "0",
                     "--seeds", "1", "--jobs", "1", "--n-boot", "20", "--out", str(flat)]) == 0
    assert list(pd.read_csv(flat / "runs.csv").columns) == BASE_COLUMNS
    # a table made before the columns resumes with them empty for its rows and filled for the new ones
    runs.drop(columns=FLOOR_COLUMNS).to_csv(out / "runs.csv", index=False)
    assert cli.main([*argv[:3], "3", *argv[4:]]) == 0
    again = pd.read_csv(out / "runs.csv")
    assert list(again.columns) == head
    again = again.set_index("n")
    assert again.loc[2, FLOOR_COLUMNS].isna().all() and np.isfinite(again.loc[3, FLOOR_COLUMNS].to_numpy(float)).all()


def test_committed_floor_tables_read_with_the_columns_nan():
    """studies/results/floor/runs.csv predates the columns: the floor study's reader gives them, NaN."""
    from studies.floor_summary import floor_runs
    from studies.sweep_task import FLOOR_COLUMNS

    df = floor_runs(RESULTS / "floor")
    assert len(df) > 100 and df[FLOOR_COLUMNS].isna().all().all()

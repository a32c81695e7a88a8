"""Hand-built trajectories with known answers, shared by the observable tests."""

from __future__ import annotations

import numpy as np

from reference_dem import Scene, Trajectory


def make_traj(scene: Scene, t: np.ndarray, pos: np.ndarray, vel: np.ndarray, moving_dish: bool = True) -> Trajectory:
    dish_pos = scene.dish_position(t) if moving_dish else np.zeros((t.size, 2))
    dish_vel = scene.dish_velocity(t) if moving_dish else np.zeros((t.size, 2))
    n = scene.n
    return Trajectory(
        t=t,
        pos=pos,
        vel=vel,
        angle=np.zeros((t.size, n)),
        spin=np.zeros((t.size, n)),
        dish_pos=dish_pos,
        dish_vel=dish_vel,
        scene=scene,
        engine="hand",
        config={},
        seed=0,
    )


def locked_single_disk(scene: Scene) -> dict:
    """One disk rolling on the wall at the drive's angular velocity, exactly along the inertial force: the steady
    state of the rotation regime (in the dish frame a pendulum at its stable point). Lab-frame ``pos`` (1, 2) [cm],
    ``vel`` (1, 2) [cm/s], ``spin`` (1,) [rad/s]; the centre at :func:`locked_radius` from the dish centre."""
    rho = locked_radius(scene)
    pos = scene.dish_position(0.0) + np.array([rho, 0.0])
    vel = scene.dish_velocity(0.0) + np.array([0.0, scene.sense * scene.omega * rho])
    spin = -scene.sense * scene.omega * rho / scene.disk_radius  # rolling: no slip at the contact
    return {"pos": pos[None], "vel": vel[None], "spin": np.array([spin])}


def locked_radius(scene: Scene) -> float:
    """The centre's distance [cm] from the dish centre of :func:`locked_single_disk`'s disk (1e-4 cm off the wall)."""
    return scene.dish_radius - scene.disk_radius - 1e-4


def rigid_rotation(n: int = 7, omega: float = 3.0, periods: float = 6.0, frames: int = 600, seed: int = 0):
    """n disks turning rigidly at ``omega`` about their centre of mass, which rides with the dish."""
    scene = Scene(n=n)
    rng = np.random.default_rng(seed)
    body = rng.normal(scale=1.0, size=(n, 2))
    body -= body.mean(0)
    t = np.linspace(0.0, periods * scene.period, frames)
    c, s = np.cos(omega * t), np.sin(omega * t)
    rot = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)  # (T, 2, 2)
    rel = np.einsum("tij,nj->tni", rot, body)
    centre = scene.dish_position(t)
    pos = centre[:, None, :] + rel
    vel = scene.dish_velocity(t)[:, None, :] + omega * np.stack([-rel[..., 1], rel[..., 0]], -1)
    return make_traj(scene, t, pos, vel)


def assert_slides_at_the_coulomb_cap(tr: Trajectory, mu: float, g: float) -> None:
    """A lone sphere on the swirled floor below its rolling threshold (mu < (2/7) A w^2 / g), over the run's
    second half: the contact point keeps slipping (> 1 cm/s, against 1e-3 when it rolls) and the floor's force
    is the Coulomb cap, |dv/dt| = mu g (finite differences of the frames; 2e-3 relative). Shared by the floor
    proofs of every engine with a floor mode (tests/dem/test_floor.py, tests/bullet/test_bullet_floor.py)."""
    import pytest

    scene = tr.scene
    last = tr.t > 0.5 * scene.period
    r, w = scene.disk_radius, tr.spin_xyz[:, 0]
    slip = tr.vel[:, 0] - tr.dish_vel - r * np.stack([w[:, 1], -w[:, 0]], axis=1)
    assert np.linalg.norm(slip[last], axis=1).min() > 1.0
    acc = np.gradient(tr.vel[:, 0], tr.t, axis=0)
    assert np.linalg.norm(acc[last], axis=1) == pytest.approx(mu * g, rel=2e-3)


def assert_floor_fields_survive_a_file(tr: Trajectory, folder) -> Trajectory:  # noqa: ANN001
    """A floor run's heights z (T, N) and spin vectors spin_xyz (T, N, 3) come back from its npz file in
    ``folder`` bit for bit, and the planar spin is spin_xyz's z component; returns the loaded trajectory."""
    back = Trajectory.load(tr.save(folder / "floor.npz"))
    np.testing.assert_array_equal(back.z, tr.z)
    np.testing.assert_array_equal(back.spin_xyz, tr.spin_xyz)
    np.testing.assert_array_equal(back.spin, tr.spin_xyz[..., 2])
    return back


# ---- figures: what a test asserts about a drawn figure (its content, not its file size) ----------------------


def capture_figures(monkeypatch):  # noqa: ANN001, ANN201
    """Every matplotlib Figure saved while the test runs, by file name (each is still written as usual)."""
    from pathlib import Path

    from matplotlib.figure import Figure

    saved: dict = {}
    original = Figure.savefig

    def savefig(self, fname, *args, **kwargs):  # noqa: ANN001, ANN002, ANN003, ANN202
        saved[Path(str(fname)).name] = self
        return original(self, fname, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", savefig)
    return saved


def figure_content(fig) -> dict:  # noqa: ANN001
    """What a reader sees: per axes with data its axis labels, the legend entries of the whole figure, and the
    number of drawn series (lines, error bars, scatter collections, images)."""
    axes = [ax for ax in fig.axes if ax.get_visible() and (ax.lines or ax.collections or ax.images or ax.patches)]
    legends = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    legends += [t.get_text() for lg in fig.legends for t in lg.get_texts()]
    # An axis of categories (variant names as tick labels) is labelled by its ticks.
    ticks = [" ".join(t.get_text() for t in ax.get_yticklabels()).strip() for ax in axes]
    titles = [ax.get_title(loc) for ax in fig.axes for loc in ("left", "center", "right") if ax.get_title(loc)]
    titles += [fig._suptitle.get_text()] if fig._suptitle is not None else []
    return {
        "xlabels": [ax.get_xlabel() for ax in axes],
        "ylabels": [ax.get_ylabel() or tick for ax, tick in zip(axes, ticks, strict=True)],
        "legend": legends,
        "titles": titles,
        "series": sum(len(ax.lines) + len(ax.collections) + len(ax.images) for ax in axes),
        "axes": len(axes),
    }


def assert_labelled(fig, legend: tuple[str, ...] = (), min_series: int = 1, units: bool = True) -> dict:  # noqa: ANN001
    """Every axes with data has an x and a y label (with a unit in brackets where ``units``; colour bars and
    shared axes may carry it on a neighbour), the legend holds each of ``legend`` (substrings), and at least
    ``min_series`` series are drawn. Returns :func:`figure_content`."""
    c = figure_content(fig)
    assert c["axes"] >= 1 and c["series"] >= min_series, c
    assert any(c["xlabels"]) and any(c["ylabels"]), c
    if units:
        assert any("[" in y for y in c["ylabels"]) or any("[" in x for x in c["xlabels"]), c
    text = " | ".join(c["legend"])
    missing = [want for want in legend if want not in text]
    assert not missing, (missing, c["legend"])
    return c


def assert_frame_is_a_checked_setting(config_class) -> None:  # noqa: ANN001
    """An impulse engine's ``frame`` setting: "lab" by default, "dish" survives the config's round trip, and any
    other value is refused naming the field and its choices."""
    import pytest

    assert config_class().frame == "lab"
    assert config_class.from_dict(config_class(frame="dish").to_dict()).frame == "dish"
    with pytest.raises(ValueError, match=rf"{config_class.__name__}.frame must be one of \('lab', 'dish'\)"):
        config_class(frame="disk")


def assert_frames_agree(simulate, config_class, n: int, periods: float = 8, settle: float = 4) -> None:  # noqa: ANN001
    """The dish-frame agreement test of an impulse engine (``simulate(scene, config, ...)`` with a config class
    that has ``frame``): per frame, 4 seeds (6 at N = 37) of ``periods`` after ``settle``; f, Omega_L and the
    wall layer's angular velocity [rad/s] have the same regime (sign) in both frames' seed means, and the two
    means lie within 4 combined standard errors of the seed mean."""
    import math

    from reference_dem import observables as obs

    fns = (("f", obs.f), ("omega_l", obs.omega_l), ("omega_wall", obs.omega_wall))
    seeds = list(range(6 if n == 37 else 4))
    values = {}
    for frame in ("lab", "dish"):
        trajs = [simulate(Scene(n=n), config_class(frame=frame), periods=periods, settle=settle, seed=s,
                          fields=("vel",)) for s in seeds]
        values[frame] = {k: np.array([fn(t).value for t in trajs]) for k, fn in fns}
    sign = 1.0 if n < 32 else -1.0  # co-rotation below N_c, counter-rotation above (both frames)
    for key, _ in fns:
        a, b = values["lab"][key], values["dish"][key]
        assert sign * a.mean() > 0 and sign * b.mean() > 0, (key, a, b)
        sigma = math.hypot(a.std(ddof=1), b.std(ddof=1)) / math.sqrt(len(seeds))
        assert abs(a.mean() - b.mean()) < 4 * sigma, (key, a, b)


def count_cell_pairs(monkeypatch, *modules) -> list[int]:  # noqa: ANN001
    """Count the candidate pairs of every ``cell_pairs`` call (in ``reference_dem.cells`` and in ``modules``,
    which imported it by name) and refuse any all-pairs index array (``np.triu_indices``). Returns the list the
    calls' pair counts are appended to."""
    from reference_dem import cells

    calls: list[int] = []
    real = cells.cell_pairs

    def counting(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        a, b = real(*args, **kwargs)
        calls.append(len(a))
        return a, b

    def refuse(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        raise AssertionError("an all-pairs index array was built")

    for module in (cells, *modules):
        monkeypatch.setattr(module, "cell_pairs", counting)
    monkeypatch.setattr(np, "triu_indices", refuse)
    return calls


def keep_figures_unrendered(monkeypatch) -> list:  # noqa: ANN001
    """Make every figure a plot function closes land in the returned list, open, and its ``savefig`` write an
    empty file instead of rendering (the atomic writer checks that a file was made): a test then reads the
    figures' artists (texts, legends) at no rendering cost."""
    from pathlib import Path

    import matplotlib.figure
    import matplotlib.pyplot

    figures: list = []
    monkeypatch.setattr(matplotlib.pyplot, "close", figures.append)
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig",
                        lambda self, fname, *a, **kw: Path(fname).write_bytes(b""))
    return figures


def tiny_reversal(out, seeds: int, *extra: str) -> int:  # noqa: ANN001
    """``swirl study reversal`` at its smallest (pymunk, N = 2 and 3, ``seeds`` seeds, one period, 10 bootstrap
    replicas, one job) into ``out``: its exit status. The folder-safety tests make, resume and tamper with it."""
    from studies.cli import main

    return main(["study", "reversal", "--engines", "pymunk", "--n", "2,3", "--seeds", str(seeds), "--periods", "1",
                 "--settle", "0", "--jobs", "1", "--n-boot", "10", "--out", str(out), *extra])  # fmt: skip


def copy_of(src, tmp_path):  # noqa: ANN001, ANN201
    """A copy of the folder ``src`` at ``tmp_path / "copy"`` (a test edits the copy, never ``src``)."""
    import shutil

    dst = tmp_path / "copy"
    shutil.copytree(src, dst)
    return dst


def assert_group_gone(pgid: int, what: str, within: float = 10.0) -> None:
    """Wait up to ``within`` s for every process of the process group ``pgid`` (a study and its pool workers) to
    end; an AssertionError saying ``what`` if one outlives it."""
    import os
    import time

    deadline = time.time() + within
    while time.time() < deadline:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return
        time.sleep(0.1)
    raise AssertionError(f"worker processes outlived {what}")


def terminal_signals() -> None:
    """``preexec_fn`` for a child that should get Ctrl-C, SIGTERM and SIGHUP as under a terminal: a suite started
    in the background (``cmd &``) hands its children SIGINT ignored and one under ``nohup`` SIGHUP ignored, and
    the ``swirl`` command rightly keeps an ignored signal ignored (two looped suite runs under nohup failed:
    SIGHUP never arrived and the study ran past the test's 60 s)."""
    import signal

    for sig in (signal.SIGINT, signal.SIGTERM, getattr(signal, "SIGHUP", signal.SIGTERM)):
        signal.signal(sig, signal.SIG_DFL)

"""The floor study's confrontation with the experiment (studies.floor_plane): the verdict of a summary row, the
sibling floor folders (a sixth engine's own folder) drawn as models of their own, and the figure's panels."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from studies.floor_plane import model_folders, plane_table, plot_plane, verdict
from tests.helpers import assert_labelled, capture_figures


def _row(f26: float, f37: float, nc: float, lo: float, hi: float, err: float = 0.1, **kw: float) -> dict:
    return {"f_26": f26, "f_26_err": err, "f_37": f37, "f_37_err": err, "N_c": nc, "ci_low": lo, "ci_high": hi, **kw}


def test_verdict_asks_both_signs_beyond_two_errors_and_nc_near_32():
    assert verdict(_row(1.0, -0.5, 31.1, 30.8, 31.3)) == "experiment"
    assert verdict(_row(1.0, -0.5, 35.3, 35.1, 35.5)) == "both states"  # interval 1.1 past 34
    assert verdict(_row(1.0, -0.5, 34.5, 33.9, 34.8)) == "experiment"  # its interval reaches 34
    assert verdict(_row(-1.14, -0.9, np.nan, 10.2, 21.4)) == "counter at 26"
    assert verdict(_row(3.0, 0.3, 39.0, 38.0, 40.0)) == "co at 37"
    assert verdict(_row(0.15, -0.5, 30.0, 29.0, 31.0)) == "undecided"  # f(26) within 2 errors of 0
    assert verdict(_row(1.0, np.nan, np.nan, np.nan, np.nan)) == "undecided"  # N = 37 not run


def _folder(path: Path, engine: str, rows: list[dict], settings: dict | None = None) -> Path:
    path.mkdir()
    (path / "settings.json").write_text(json.dumps({"study": "floor", **(settings or {})}))
    (path / "runs.csv").write_text("")
    base = {"cell": "", "mu_roll": 0.0, "engine": engine, "seeds": 2, "n_min": 10, "f_at_n_min": 5.0, "n_max": 40,
            "f_at_n_max": -0.1}
    pd.DataFrame([{**base, **r} for r in rows]).to_csv(path / "summary.csv", index=False)
    return path


def test_the_plane_draws_every_model_of_the_folder_and_of_its_floor_siblings(tmp_path, monkeypatch):
    main = _folder(tmp_path / "floor", "dem", [
        {**_row(3.6, -0.7, 33.2, 32.9, 33.5), "mu_floor": 0.0},
        {**_row(-1.1, -0.9, np.nan, 10.2, 21.4), "mu_floor": 0.5, "f_at_n_min": -0.03},
        {**_row(1.0, -0.6, 30.5, 30.1, 30.9), "mu_floor": 0.1, "mu_roll": 0.01}])
    _folder(tmp_path / "floor_bullet", "bullet", [{**_row(2.0, -0.4, 35.0, 34.8, 35.2), "mu_floor": 0.1}])
    (tmp_path / "floor_other").mkdir()  # no study here: not a model
    _folder(tmp_path / "mujoco_floor", "mujoco", [{**_row(1.0, -0.5, 33.0, 32.8, 33.2), "mu_floor": 0.1}])
    assert [p.name for p in model_folders(main)] == ["floor", "floor_bullet"]
    t = plane_table(model_folders(main))
    assert list(t["verdict"]) == ["experiment", "counter at 26", "experiment", "both states"]
    figs = capture_figures(monkeypatch)
    path = plot_plane(main, tmp_path)
    assert path.exists() and path.name == "fig_floor_plane.png"
    fig = figs["fig_floor_plane.png"]
    c = assert_labelled(fig, legend=("the experiment", "N_c, no rolling resistance", "N_c, μ_roll = 0.01",
                                     "f(26), no rolling resistance", "f(37), μ_roll = 0.01",
                                     "no crossing, no rolling resistance: f ≤ 0 from N = 10", "not run"))
    titles = " | ".join(c["titles"])
    assert "floor/" in titles and "floor_bullet/" in titles and "bullet" in titles
    texts = " | ".join(t.get_text() for ax in fig.axes for t in ax.texts)
    assert "N_c 33.2\n[32.9, 33.5]" in texts and "f(26) −1.10 ± 0.10".replace("−", "-") in texts


def test_a_sibling_folder_with_other_engine_settings_is_titled_with_them(tmp_path, monkeypatch):
    """A controlled test's folder (MuJoCo with impratio = 10) is not drawn as the default model: its panels name
    the setting; the cells' own fields (floor, mu_floor) are not named, and a folder at the defaults says so."""
    main = _folder(tmp_path / "floor", "mujoco", [{**_row(0.7, -0.5, 30.7, 30.3, 30.9), "mu_floor": 0.2}],
                   {"configs": {"mujoco": {"impratio": 1.0}}})
    cells = [{"config": {"mujoco": {"floor": True, "mu_floor": 0.2}}}]
    _folder(tmp_path / "floor_mujoco_impratio10", "mujoco", [{**_row(0.5, -0.5, 30.0, 29.5, 30.5), "mu_floor": 0.2}],
            {"configs": {"mujoco": {"impratio": 10.0, "floor": True, "mu_floor": 0.0}}, "cells": cells})
    figs = capture_figures(monkeypatch)
    plot_plane(main, tmp_path)
    titles = [ax.get_title() for ax in figs["fig_floor_plane.png"].axes if "floor/" in ax.get_title()
              or "impratio10/" in ax.get_title()]
    assert len(titles) == 2
    main_title, sibling = sorted(titles, key=lambda t: "impratio10/" in t)
    assert "settings: impratio = 10" in sibling and "floor =" not in sibling and "mu_floor" not in sibling
    assert "the engine's default settings" in main_title and "impratio" not in main_title


def test_an_nc_outside_its_bootstrap_interval_is_drawn_with_that_interval(tmp_path, monkeypatch):
    """A bootstrap percentile interval need not hold its N_c (2 seeds, a crossing near the smallest N: Bullet's
    mu0.5_roll0.01 in floor_bullet_ring, N_c 10.0 [10.2, 15.9]). The N_c panel draws the interval as it is; it
    failed ("'yerr' must not contain negative values": errorbar's offsets from N_c were negative)."""
    main = _folder(tmp_path / "floor", "bullet", [
        {**_row(-1.2, -0.8, 10.03, 10.2, 15.9), "mu_floor": 0.5, "mu_roll": 0.01},
        {**_row(1.3, -0.8, 31.0, 30.8, 31.2), "mu_floor": 0.1, "mu_roll": 0.01}])
    figs = capture_figures(monkeypatch)
    assert plot_plane(main, tmp_path).exists()
    spans = [tuple(np.round(sorted(seg[:, 1]), 2)) for ax in figs["fig_floor_plane.png"].axes for c in ax.collections
             for seg in getattr(c, "get_segments", lambda: [])() if len(seg) == 2 and seg[0, 0] == seg[1, 0]]
    assert (10.2, 15.9) in spans and (30.8, 31.2) in spans

"""The floor results page (docs/results/floor.md): its table of every model and cell, and the README's measured
sensitivities and beyond.md's floor claims, recomputed from the committed tables: the floor study's summary.csv
(itself recomputed from runs.csv by tests/docs/test_docs_floor_study.py), n1.csv and runs.csv, and those of every
sibling floor folder (studies/results/floor_*, e.g. floor_bullet) that holds rows; studies/results/spring_dt,
bench/mujoco, mujoco_friction and full for the README sentence. The page's sentences are checked by
test_docs_floor_models.py (per model) and test_docs_floor_compare.py (the models side by side); shared helpers:
tests/docs/floor_page.py."""

from __future__ import annotations

import math

import pytest

from reference_dem import Scene
from studies.floor_plane import model_folders, plane_table
from tests.docs.floor_page import nc, page, pm
from tests.docs.readme_tables import RESULTS, csv
from tests.docs.test_docs_floor_models import _e_dem
from tests.docs.test_readme_numbers import readme


def test_readme_quotes_the_measured_sensitivities():
    dt = csv("spring_dt/dt_convergence.csv").query("observable == 'f'")
    assert sorted(dt.n) == [20, 33, 37] and set(dt.dt_a) == {2e-5}
    wp = csv("bench/mujoco/bench_mujoco_dt.csv").query("engine == 'mujoco'")
    assert sorted(wp.n.unique()) == [26, 37] and wp.dt.min() == 5e-5 and wp.dt.max() == 3e-4
    full = csv("full/runs.csv").query("status == 'ok' and engine == 'dem'").groupby("n").f.mean()
    slope = full.loc[32] - full.loc[33]
    shift = max(dt["diff"].abs().max(), wp.f_minus_ref.abs().max()) / slope
    scan = csv("mujoco_friction/summary.csv").set_index("friction_damping")
    text = (f"moves f near the reversal by at most {dt['diff'].abs().max():.3f} rad/s in `dem-spring` (dt/2.5 at "
            f"N = 20, 33, 37; `studies/results/spring_dt/`) and by at most {wp.f_minus_ref.abs().max():.2f} rad/s in "
            f"`mujoco` (dt = 5·10⁻⁵ to 3·10⁻⁴ s at N = 26, 37; `studies/results/bench/mujoco/bench_mujoco_dt.md`), "
            f"where f falls by {slope:.2f} rad/s per disk (`dem`, N = 32 to 33): up to {shift:.1f} disks of N_c. "
            f"MuJoCo's friction regularisation moves more: the damping of its friction rows moves its N_c from "
            f"{scan.loc['default (= normal b)', 'N_c']:.1f} to {scan.loc['300', 'N_c']:.1f} (300 s⁻¹) or "
            f"{scan.loc['3000', 'N_c']:.1f} (3000 s⁻¹)")
    assert " ".join(text.split()) in readme(), f"README should say: {text!r}"


# ---- the page's table: one row per (model, cell), formatted from the summary rows -------------------------------

HEADER = ("| model (folder) | μ_floor | μ_roll | N_c [95 % interval] | f(10) [rad/s] | f(26) [rad/s] | f(37) [rad/s] | "
          "against the experiment |")


def table_rows() -> list[str]:
    """The page's table rows, from the summary rows of the floor folder and its siblings (studies.floor_plane)."""
    t = plane_table(model_folders(RESULTS / "floor"))
    t = t.sort_values(["folder", "engine", "mu_roll", "mu_floor"], kind="stable")
    return [f"| `{r.engine}` ({r.folder}/) | {r.mu_floor:g} | {r.mu_roll:g} | {nc(r)} | {pm(r, 10)} | "
            f"{pm(r, 26)} | {pm(r, 37)} | {r.verdict} |" for _, r in t.iterrows()]


def test_the_page_tables_every_model_and_cell():
    text = page()
    assert HEADER in text
    missing = [row for row in table_rows() if " ".join(row.split()) not in text]
    assert not missing, f"docs/results/floor.md should have the rows {missing}"


def _mj_lone() -> dict:
    """MuJoCo's own floor study at N = 1 (studies/results/mujoco_floor/mu0.1, mu0.5: 4 seeds each)."""
    scene = Scene(n=1)
    out = {}
    gaps = []
    for k, name in (("1", "mu0.1"), ("5", "mu0.5")):
        r = csv(f"mujoco_floor/{name}/runs.csv").query("n == 1")
        assert len(r) == 4 and (r.phase_lag.abs() > 2.9).all()  # every seed, opposite the inertial force
        gaps.append((scene.dish_radius - scene.disk_radius - r.com_radius).abs().max())
        out[f"w{k}"] = f"{r.omega_wall.mean():.2f}"
    out["gap"] = f"{math.ceil(max(gaps) * 1000) / 1000:.3f}"
    return out | _e_dem()


#: The rewritten floor claims of docs/results/beyond.md (MuJoCo's paragraph), checked in every user page.
BEYOND = [
    ("at N = 1 the study's runs at μ_floor = 0.1 and 0.5 sit at the wall in all 4 seeds (mean distance from the "
     "dish centre within {gap} cm of R − r), going round at Ω_wall = {w1} and {w5} rad/s, opposite the inertial "
     "force", _mj_lone),
]


@pytest.mark.parametrize("phrase, compute", BEYOND, ids=[p[:40] for p, _ in BEYOND])
def test_beyond_quotes_the_tables(phrase, compute):
    expected = " ".join(phrase.format(**compute()).split())
    assert expected in readme(), f"the docs should say: {expected!r}"


if __name__ == "__main__":  # print the table and the sentences to paste into the page
    from tests.docs import test_docs_floor_compare, test_docs_floor_models

    print(HEADER)
    print("|" + " --- |" * HEADER.count(" | ") + " --- |")
    print("\n".join(table_rows()))
    for phrase, compute in test_docs_floor_models.SENTENCES + test_docs_floor_compare.SENTENCES:
        print("\n" + phrase.format(**compute()))

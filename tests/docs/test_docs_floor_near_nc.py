"""studies/results/floor_near_nc/README.md and its section of docs/results/floor.md: MuJoCo's and Bullet's floor
cells at 4 seeds with N dense near the crossings. The tables are what the study's own summary makes of runs.csv,
and every number the README and the page's section quote is recomputed from the committed files (helpers:
tests/docs/floor_near_nc.py)."""

from __future__ import annotations

import io

import pandas as pd
import pytest

from studies.floor import summaries
from tests.docs import floor_near_nc as nn
from tests.docs.floor_page import page
from tests.docs.readme_tables import csv


def test_the_committed_tables_are_the_runs():
    """summary.csv is what the study's own summary makes of runs.csv (the recorded n_boot)."""
    table, _ = summaries(nn.RESULTS / nn.FOLDER, write=False)
    made = pd.read_csv(io.StringIO(table.to_csv(index=False)))  # as written: an empty cell reads as NaN
    pd.testing.assert_frame_equal(made, csv(f"{nn.FOLDER}/summary.csv"), check_dtype=False, rtol=1e-9)


def test_the_readme_tables_every_cell():
    text = nn.readme_text()
    missing = [r for r in nn.readme_rows() if " ".join(r.split()) not in text]
    assert not missing, f"the README should have the rows {missing}"


#: The README's claims: (phrase with {fields}, how to recompute the fields).
README_CLAIMS = [
    ("{runs} runs, all `ok`, from the placement start: MuJoCo at μ_floor = {m_mus} and Bullet at {b_mus}, no rolling "
     "resistance, N = {ns} ({nn} values), 4 seeds each", nn.grid),
    ("at git {rev}, {invocations} invocations (`provenance.json`; {wall} min of wall time in all", nn.grid),
    ("engine code fingerprints of every row: `mujoco` {m_code}, `bullet` {b_code}", nn.grid),
    ("{m_shared} MuJoCo rows share their cell, N and seed with the reduced pass (`{m_folder}/`: μ_floor = {m_cells}, "
     "N = {m_ns}, {m_seeds}), and {m_same} of them are its rows in every column a run's physics decides",
     nn.shared),
    ("{b_shared} Bullet rows share them with `{b_folder}/` (μ_floor = {b_cells}, N = {b_ns}), and {b_same} of them "
     "are its rows the same way", nn.shared),
    ("to the last digit but `phase_lag` in {m_lagoff} MuJoCo and {b_lagoff} Bullet rows, which differs by at most "
     "{m_lagmax} rad", nn.shared),
    ("All {same} of the {cells} cells both passes ran keep their verdict. Where both passes have a first crossing, "
     "its 95 % interval here overlaps the reduced pass's in {overlap} of {both} cells, all but {apart}",
     nn.against_reduced),
    ("there the seed means change sign {m05_sc} times (first crossing N = {m05_nc}, last {m05_last}; the reduced "
     "pass: {m05_nc_old})", nn.reduced),
    ("New first crossings where the reduced pass had none (it ran N = 26 and 37 only there): {new}",
     nn.against_reduced),
    ("MuJoCo's seed mean crossing back above zero at μ_floor = {back}", nn.back40),
]

#: The page's section: {placeholder: (phrase, fields)} (the placeholder names where it stands in the section).
PAGE = {
    "P_GRID": README_CLAIMS[0],
    "P_M02": ("MuJoCo at μ_floor = 0.2 reverses at N_c = {m02_nc} (the reduced pass: {m02_nc_old}), f(26) = {m02_26} "
              "rad/s", nn.reduced),
    "P_M005": ("at 0.05 and 0.1 N_c = {m005_nc} and {m01_nc} (reduced pass: {m005_nc_old} and {m01_nc_old})",
               nn.reduced),
    "P_M03": ("At μ_floor = 0.3 f(26) = {m03_26} rad/s (\"undecided\"), and the seed means change sign {m03_sc} times "
              "(first crossing N = {m03_nc}, last {m03_last})", nn.reduced),
    "P_B005": ("Bullet reverses at N_c = {b005_nc} at μ_floor = 0.05 and {b01_nc} at 0.1 (the ring's reduced pass at "
               "0.1: {b01_nc_old}), against {d005} and {p005} at 0.05 on the soft engines' full grid (viscous and "
               "Cundall–Strack law)", lambda: nn.reduced() | nn.soft()),
    "P_M0": ("on the frictionless floor {m00_nc} (reduced pass: {m00_nc_old})", nn.reduced),
    "P_M05": ("At 0.5 its seed means change sign {m05_sc} times (first crossing N = {m05_nc}, last {m05_last}; the "
              "reduced pass: {m05_nc_old})", nn.reduced),
    "P_M04": ("at 0.4 f(26) = {m04_26} rad/s, and the seed means change sign {m04_sc} times (first crossing N = "
              "{m04_nc}, last {m04_last})", nn.reduced),
    "P_B0": ("On the frictionless floor Bullet reverses at N_c = {b00_nc} (the ring's reduced pass: {b00_nc_old})",
             nn.reduced),
    "P_B05": ("At 0.5 it crosses once, at N = {b05_nc} (the ring's reduced pass: {b05_nc_old}), f(26) = {b05_26} "
              "rad/s", nn.reduced),
    "P_B01CI": ("the 95 % interval of its N_c, {b_ci},", nn.dip),
    "P_B02": ("at 0.2 its first crossing lies at N = {b02_nc}, f(26) = {b02_26} rad/s", nn.reduced),
    "P_DIP": ("f(14) = {b14} and f(18) = {b18} rad/s against f(10) = {b10} and f(22) = {b22}, f(24) = {b24}", nn.dip),
    "P_DIPSOFT": ("the soft engines' full grid dips at N = 16–18 at the same μ_floor (lowest seed mean over N = "
                  "12–19: {d_low} rad/s at N = {d_at} with the viscous law, {p_low} at N = {p_at} with the "
                  "Cundall–Strack law)", nn.dip),
    "P_MDIP": ("MuJoCo's dip is shallower: f(14) = {m14} and f(18) = {m18} against f(22) = {m22}", nn.dip),
    "P_BOUNDS": ("f(26) changes sign at μ_floor = {mc} {mci} for MuJoCo (between its cells {mbr}; the reduced pass: "
                 "{mc_old} {mci_old}) and {bc} {bci} for Bullet (between {bbr}; the ring's reduced pass: {bc_old} "
                 "{bci_old})", nn.bounds),
    "P_40": ("f(40) = {m40} rad/s (MuJoCo at μ_floor = {mmus}) and {b40} (Bullet at {bmus})", nn.back40),
    "P_BACK": ("MuJoCo's seed mean crosses back above zero between N = 37 and 40 at μ_floor = {back}", nn.back40),
}
PAGE_CLAIMS = list(PAGE.values())


@pytest.mark.parametrize("phrase, compute", README_CLAIMS, ids=[p[:40] for p, _ in README_CLAIMS])
def test_the_readme_quotes_the_tables(phrase, compute):
    expected = " ".join(phrase.format(**compute()).split())
    assert expected in nn.readme_text(), f"studies/results/{nn.FOLDER}/README.md should say: {expected!r}"


@pytest.mark.parametrize("phrase, compute", PAGE_CLAIMS, ids=[p[:40] for p, _ in PAGE_CLAIMS])
def test_the_page_quotes_the_tables(phrase, compute):
    expected = " ".join(phrase.format(**compute()).split())
    assert expected in page(), f"docs/results/floor.md should say: {expected!r}"


if __name__ == "__main__":  # print the rows and sentences to paste
    print("\n".join(nn.readme_rows()))
    for phrase, compute in [*README_CLAIMS, *PAGE_CLAIMS]:
        print("\n" + phrase.format(**compute()))

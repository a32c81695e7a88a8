"""studies/results/floor_full/README.md, the soft engines' full floor grid: its tables are what the study's own
summary makes of runs.csv, and every number the README quotes (what ran, the table, the caveats, the lone sphere,
the rows shared with the reduced pass, the same-physics check) is recomputed from the committed files (helpers:
tests/docs/floor_full.py)."""

from __future__ import annotations

import io

import pandas as pd
import pytest

from studies.floor import summaries
from tests.docs import floor_full as ff
from tests.docs.readme_tables import csv


def test_the_committed_tables_are_the_runs():
    """summary.csv and n1.csv are what the study's own summary makes of runs.csv (the recorded n_boot)."""
    table, lone_table = summaries(ff.FOLDER, write=False)
    for made, name in ((table, "summary.csv"), (lone_table, "n1.csv")):
        made = pd.read_csv(io.StringIO(made.to_csv(index=False)))  # as written: an empty cell reads as NaN
        pd.testing.assert_frame_equal(made, csv(f"floor_full/{name}"), check_dtype=False, rtol=1e-9)


def test_the_readme_tables_every_cell():
    text = ff.readme_text()
    missing = [row for row in ff.readme_rows() if " ".join(row.split()) not in text]
    assert len(ff.readme_rows()) == 26 and not missing, f"the README should have the rows {missing}"


CHECK = (
    "Between 83b0756 and the merge of main this folder was made ready on, the soft engine's kernel changed (the "
    "friction a compile-time flag of the generated row loop, acf9df5), and with it the engines' code fingerprint "
    "(the rows': {oldcode}; today: {newcode}). Before calling these rows what today's code computes, {nrun} of them "
    "were rerun at git {rev} into a scratch folder (`code_check/`, copied here; it names its `--out`, /tmp/ffcheck): "
    "cells {cells} at N = {ns} (the locked cell at N = 1 only), seed 0, both engines")
SAME = ("every column but wall_s, git_rev and the physics column's code part is the committed row's, to the last "
        "digit (e.g. f(26) = {f} rad/s, `dem`, `mu0.05_roll0.01`)")
DIFFERENT = "not what today's code computes"


#: The README's claims: (phrase with {fields}, how to recompute the fields).
CLAIMS = [
    ("at μ_floor = 0 f(39), f(40), f(41) = {p39}, {p40} and {p41} rad/s (the N = 40 pack, whose f lies above both "
     "neighbours' in all {cells} cells here, as in MuJoCo's floor study, docs/results/beyond.md), at 0.05 f(42) = "
     "{p42} rad/s", ff.dense),
    ("at N = {dat} f comes within {near} rad/s of zero, below it with the Cundall–Strack law", ff.dip),
    ("the first crossing's 95 % interval reaches down to N = {cilo} (the six cells) while its top lies at {citop}",
     ff.dip),
    ("the first crossing lies at N = {nc_02} (0.2) and {nc_05} (0.5), and f(N) changes sign {sc_02} and {sc_05} "
     "times before it settles negative (last crossing N = {last_02} and {last_05})", ff.high),
    ("{runs} runs, all `ok`: {pairs} settings of (μ_floor, μ_roll) × N = 1–42 × 4 seeds × 2 engines from the "
     "placement start ({placed} runs) and, at N = 1, the start locked to the drive ({locked} runs)", ff.grid),
    ("at git {rev}, one invocation (`provenance.json`: started {started}, wall time {wall} s, i.e. {min} min",
     ff.grid),
    ("Engine code fingerprint of every row: {code} (both engines", ff.grid),
    ("```sh {command}", ff.grid),
    ("{shared} runs of this folder share their cell, engine, N and seed with the reduced pass (its code "
     "fingerprints {rcodes}), and {same} of them are that pass's row to the last digit", ff.shared),
    ("In the {pairs} (cell, engine) pairs both folders have, f(10), f(26) and f(37) differ by at most {z10}, {z26} "
     "and {z37} combined errors of the two seed means", ff.compare),
    ("`dem-spring` at μ_floor = 0.2: f(26) = {p26_r} rad/s there (\"{v_r}\"), {p26_f} here (\"{v_f}\")", ff.compare),
    ("its N_c there, {r01} (`dem`, `dem-spring`), is the crossing this grid finds last, {f01}", ff.compare),
    ("where the reduced pass found no + to − crossing for N ≥ 10 ({nnone} pairs), this grid's first crossing lies at "
     "N = {none_nc} (it runs N = 2–9 and 11–19, where the reduced pass has only 10)", ff.compare),
    ("At μ_floor = 0 and 0.05, with every μ_roll and either law, f(N) has one + to − crossing below N = 39, at "
     "N_c = {nclo}–{nchi} (95 % intervals within [{cilo}, {cihi}])", ff.low),
    ("the verdict \"experiment\" in all {ncells} of these cells", ff.low),
    ("at μ_floor = 0.05 N_c = {lo005}–{hi005} [{cl005}, {ch005}] for the three μ_roll", ff.low),
    ("At μ_floor = 0.1 f(26) = {f26} and f(37) = {f37} rad/s (the six cells), and the last crossing lies at N = "
     "{last}, but the loose pack's f dips: its seed mean falls to {dlo} rad/s at its lowest over N = 12–19 (at "
     "N = {dat}), then rises to {hump} rad/s at N = 20–25 before it falls to the reversal", ff.dip),
    ("`dem-spring`'s seed mean crosses zero in the dip (N_c = {pnc}; its lowest f over N = 12–19: {pneg} rad/s at "
     "μ_roll = 0, 0.002 and 0.01), `dem`'s first crossing is its last (N_c = {dnc}) but its 95 % interval reaches "
     "down to N = {dci}", ff.dip),
    ("At μ_floor = 0.2 every cell counter-rotates at N = 26 (f(26) = {f26_02} rad/s), and f(N) changes sign "
     "{sc_02} times (first crossing N = {nc_02}, last {last_02})", ff.high),
    ("at 0.5 f(26) = {f26_05} rad/s, first crossing N = {nc_05}", ff.high),
    ("it moves f(26) by at most {df26} rad/s from the cell without it at the same μ_floor, and "
     "changes no verdict", ff.rolling),
    ("The start locked to the drive stays locked in every cell: at the wall, Ω_wall = {llo}–{lhi} rad/s (ω = "
     "{omega} rad/s), phase lag within {llag} rad of 0", ff.lone),
    ("on the frictionless floor the placement start too ends going round with the drive at the wall (Ω_wall = "
     "{w0} rad/s), in {at0} of its {n0} runs on the side the dish is displaced to (phase lag near 0) and in {atpi} "
     "opposite (near ±π)", ff.lone),
    ("At μ_floor ≥ 0.1 without rolling resistance and with μ_roll = 0.002 it ends at the wall (within 0.001 cm of "
     "R − r) opposite the inertial force in every run (phase lag within {rlag} rad of ±π), at Ω_wall = {wr0} and "
     "{wr2} rad/s", ff.lone),
    ("with μ_roll = 0.01 it goes round more slowly still, Ω_wall = {ws} rad/s, and leaves the wall: in {soff} of "
     "those {ns} runs its mean distance from the dish centre lies more than 0.01 cm inside R − r (up to {sgap} cm)",
     ff.lone),
    ("At μ_floor = 0.05 where the placement start ends varies from seed to seed (Ω_wall = {wm} rad/s, {opp} of "
     "{nm} runs on the side opposite the inertial force)", ff.lone),
]


@pytest.mark.parametrize("phrase, compute", CLAIMS, ids=[p[:40] for p, _ in CLAIMS])
def test_the_readme_quotes_the_tables(phrase, compute):
    expected = " ".join(phrase.format(**compute()).split())
    assert expected in ff.readme_text(), f"studies/results/floor_full/README.md should say: {expected!r}"


def test_the_readme_says_what_the_check_found():
    """The README's same-physics paragraph says what the rerun found: the same rows, or, if not, that the
    committed rows are not what today's code computes (never both)."""
    c = ff.check()
    text = ff.readme_text()
    assert " ".join(CHECK.format(**c).split()) in text
    same = " ".join(SAME.format(**c).split())
    if c["same"]:
        assert same in text and DIFFERENT not in text
    else:  # the README must not call them the same rows
        assert same not in text and DIFFERENT in text


if __name__ == "__main__":  # print the table rows and the sentences to paste into the README
    print("\n".join(ff.readme_rows()))
    for phrase, compute in [*CLAIMS, (CHECK, ff.check), (SAME, ff.check)]:
        print("\n" + phrase.format(**compute()))

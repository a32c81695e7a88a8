"""The first-use note (the soft-disk kernels about to be compiled, and how long that takes once) comes before
the command's heavy imports (issue 32, target 1: within 2 s of starting the study; it came after building the
whole parser, ~2.5-5 s on the loaded 2-core machine). Not a timed test: the modules loaded when it prints."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("numba")

ROOT = Path(__file__).resolve().parents[2]
#: Modules that must not be loaded yet when the note prints: numba (~1.3 s), pandas (~1 s), the full parser.
HEAVY = ("numba", "pandas", "matplotlib", "studies.cli", "studies.reversal")

SPY = r"""
import json, os, sys
HEAVY = json.loads(sys.argv[2])
class Spy:
    def __init__(self, real):
        self.real = real
    def write(self, text):
        if text.startswith("note:"):
            self.real.write("LOADED " + json.dumps([m for m in HEAVY if m in sys.modules]) + "\n")
            self.real.flush()
            os._exit(0)  # the note is all this test waits for: no run starts
        return self.real.write(text)
    def flush(self):
        self.real.flush()
sys.stderr = Spy(sys.stderr)
from studies.entry import main
sys.exit(main(json.loads(sys.argv[3]) + ["--out", sys.argv[1]]))
"""
#: The commands: a planar study and the floor study (its notes are the compiled floor's).
COMMANDS = {"reversal": ["study", "reversal", "--quick", "--engines", "dem", "pymunk", "dem-spring", "--jobs", "1"],
            "floor": ["study", "floor", "--reduced", "--engines", "dem", "--jobs", "1"]}


@pytest.mark.parametrize("command", list(COMMANDS))
def test_the_compile_note_prints_before_numba_pandas_and_the_parser_are_imported(command, tmp_path):
    env = dict(os.environ, SWIRL_KERNEL_CACHE=str(tmp_path / "kernels"), NUMBA_CACHE_DIR=str(tmp_path / "numba"),
               PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = subprocess.run([sys.executable, "-c", SPY, str(tmp_path / "study"), json.dumps(HEAVY),
                          json.dumps(COMMANDS[command])], cwd=ROOT, env=env, capture_output=True, text=True,
                         timeout=120)
    lines = [ln for ln in out.stderr.splitlines() if ln.startswith("LOADED ")]
    assert lines, f"no note said (rc {out.returncode}): {out.stderr[-2000:]}"
    assert json.loads(lines[0][len("LOADED "):]) == [], lines[0]
    assert not (tmp_path / "study").exists()  # nothing was written before the note


@pytest.mark.parametrize("argv", [
    ["study", "reversal", "--engines", "dem", "--help"],  # help: nothing but the help
    ["study", "reversal", "--quick"],  # the study's own default engines: its parser says them
    ["study", "reversal", "--engines", "dem", "--set-dem", "integrator=rk4"],  # bad: only the error line
    ["run", "--engine", "dem"],  # swirl run checks its options first
])
def test_the_early_note_says_nothing_when_unsure(argv, tmp_path, monkeypatch, capsys):
    from reference_dem.dem.compiled import build
    from studies import engines, first_note

    monkeypatch.setattr(build, "_BUILT", {})  # as in a new process: nothing compiled yet
    monkeypatch.setenv("SWIRL_KERNEL_CACHE", str(tmp_path))
    monkeypatch.setattr(engines, "_SAID", set())
    monkeypatch.setattr(first_note, "_DONE", [])
    first_note.say_early(argv)
    assert capsys.readouterr().err == ""
    first_note.say_early(["study", "reversal", "--engines", "dem"])  # the same state says it when sure
    assert capsys.readouterr().err.startswith("note: the soft-disk kernels")


def test_the_floor_study_says_the_floor_kernels_note_early(tmp_path, monkeypatch, capsys):
    """``swirl study floor`` (its default engines: every one with a floor mode) says the compiled floor's notes
    before parsing, for both law sets its grid runs per soft model (with and without the sds rolling resistance),
    not the planar kernels' note; with --only (the cells are the grid's to say) nothing early."""
    from reference_dem.dem.compiled import floor_build
    from studies import engines, first_note

    monkeypatch.setattr(floor_build, "_BUILT", {})
    monkeypatch.setenv("SWIRL_KERNEL_CACHE", str(tmp_path))
    monkeypatch.setattr(engines, "_SAID", set())
    monkeypatch.setattr(first_note, "_DONE", [])
    first_note.say_early(["study", "floor", "--only", "mu0.1"])
    assert capsys.readouterr().err == ""
    first_note.say_early(["study", "floor", "--reduced"])
    lines = capsys.readouterr().err.splitlines()
    floor = [ln for ln in lines if ln.startswith("note: the soft engine's floor kernels")]
    assert len(floor) == 4 and sum("sds" in ln for ln in floor) == 2, lines  # dem and dem-spring, each twice
    assert not any("soft-disk kernels" in ln for ln in lines), lines

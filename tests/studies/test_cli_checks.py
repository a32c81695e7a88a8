"""Command-line checks before work (studies.cli): a setting given twice is refused, a Scene option the chosen
engine does not read is warned about once, and a drive too fast for the soft-disk contact model is refused
up front as pymunk refuses it (issue 20)."""

from __future__ import annotations

import pytest

from studies.cli import main

RUN = ["run", "--n", "3", "--periods", "1", "--settle", "0", "--json"]


def one_line(capsys) -> str:  # noqa: ANN001
    err = [line for line in capsys.readouterr().err.splitlines() if not line.startswith("note:")]
    assert len(err) == 1, err
    return err[0]


def test_dt_given_by_set_and_by_option_is_refused(capsys):
    assert main([*RUN, "--set", "dt=1e-5", "--dt", "2e-5"]) == 2
    assert one_line(capsys) == "swirl: error: --set dt=1e-5 and --dt 2e-05 both set the time step; give one"


def test_study_dt_given_twice_is_refused_before_writing(tmp_path, capsys):
    out = tmp_path / "s"
    assert main(["study", "reversal", "--engines", "dem", "--set-dem", "dt=1e-5", "--dt-dem", "2e-5",
                 "--out", str(out)]) == 2
    assert "--set-dem dt=1e-5 and --dt-dem 2e-05 both set the time step" in one_line(capsys)
    assert not out.exists()


@pytest.mark.parametrize("engine, extra", [("pymunk", []), ("dem-spring", []), ("dem", ["--set", "tangential=spring"])])
def test_scene_option_the_engine_does_not_read_is_warned_once(engine, extra, capsys):
    assert main([*RUN, "--engine", engine, *extra, "--gamma-t", "1e6"]) == 0
    err = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
    assert err == [f"swirl: warning: --gamma-t has no effect on engine {engine} with these settings: its contact "
                   "law does not read Scene.gamma_t"]


def test_scene_option_the_engine_reads_is_not_warned(capsys):
    assert main([*RUN, "--engine", "dem", "--gamma-t", "100"]) == 0
    assert "warning" not in capsys.readouterr().err


def test_study_cell_setting_a_field_the_engine_ignores_is_warned(tmp_path):
    import warnings

    from studies import engines
    from studies.sweep import Cell, Sweep

    cfg = engines.get("pymunk").default_config().to_dict()
    sweep = Sweep("t", tmp_path, (2,), {"pymunk": [0]}, 1.0, 0.0, {"pymunk": cfg}, ("pymunk",),
                  (Cell({"cell": "a"}, {"gamma_t": 10.0}),), ("cell",), ("cell",))
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        sweep.validate()
    assert [str(w.message) for w in seen] == ["Scene.gamma_t (set by cells of this study) has no effect on engine "
                                              "pymunk with these settings: its contact law does not read Scene.gamma_t"]


@pytest.mark.parametrize("engine", ["dem", "dem-spring", "pymunk"])
def test_a_drive_past_the_overlap_guard_is_refused_up_front_by_every_engine(engine, capsys):
    """--amplitude 1000 (252 g): pymunk refused it, the soft disks ran it with overlaps of 0.67 r."""
    assert main([*RUN, "--engine", engine, "--amplitude", "1000"]) == 2
    assert one_line(capsys).startswith("swirl: error:")


def test_the_soft_disk_guard_stops_a_forced_run_at_half_a_radius():
    from reference_dem import Scene, SimulationError
    from reference_dem.dem import DemConfig, simulate

    with pytest.warns(RuntimeWarning, match="overlaps .* disk radii"):
        with pytest.raises(SimulationError, match="deeper than max_overlap_fraction"):
            simulate(Scene(n=26, amplitude=1000.0), DemConfig(force=True), periods=1.0)


# ---- default output folders ------------------------------------------------------------------------------


def _out_defaults():  # noqa: ANN202
    """(command, --out default) of every swirl subcommand with an --out option."""
    import argparse

    from studies.cli import build_parser

    found = []

    def walk(parser: argparse.ArgumentParser) -> None:
        parser._fresh_out_defaults()
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for sub in action.choices.values():
                    walk(sub)
            elif action.dest == "out":
                found.append((parser.prog, action.default))

    walk(build_parser())
    return found


def test_no_command_defaults_to_the_committed_results():
    from studies.options import is_committed

    defaults = _out_defaults()
    assert len(defaults) >= 10  # the studies, stress and the benchmarks
    assert [(prog, d) for prog, d in defaults if d is not None and is_committed(d)] == []
    assert ("swirl study reversal", "swirl-results/study-reversal") in defaults


def test_a_study_without_out_writes_a_new_folder_in_the_working_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["study", "reversal", "--engines", "dem", "--n", "2", "--seeds", "1", "--periods", "1", "--settle",
                 "0", "--jobs", "1", "--n-boot", "10"]) == 0
    assert (tmp_path / "swirl-results" / "study-reversal" / "runs.csv").exists()

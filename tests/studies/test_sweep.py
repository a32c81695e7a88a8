"""The one sweep runner (studies.sweep, issue 11): chunking, failure rows, older tables with fewer columns,
columns from one list of summary keys, per-engine options and styles from the registry."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import pandas as pd
import pytest

from reference_dem import Scene, SimulationError, observables
from studies import cli, engines, study_options, sweep
from studies.figures import engine_style
from studies.table import ResultTable, TableError

STUDIES = Path(__file__).resolve().parents[2] / "studies"


def tiny(out: Path, *extra: str) -> int:
    return cli.main(["study", "reversal", "--engines", "dem", "--n", "1-3", "--seeds", "1", "--periods", "1",
                     "--settle", "0", "--jobs", "1", "--n-boot", "10", "--out", str(out), *extra])  # fmt: skip


# ---- columns and older tables -----------------------------------------------------------------------


def test_columns_come_from_the_summary_keys():
    assert [c for c in sweep.BASE_COLUMNS if c in observables.SUMMARY_KEYS] == list(observables.SUMMARY_KEYS)
    assert {"engine", "n", "seed", "status", "contact_model", "config", "git_rev"} <= set(sweep.BASE_COLUMNS)
    old_contract = ("engine", "n", "seed", "f", "f_err", "omega_l", "omega_l_err", "omega_wall", "D", "wall_s",
                    "steps", "dt")  # fmt: skip
    assert set(old_contract) <= set(cli.RUN_JSON_KEYS)
    assert set(observables.SUMMARY_KEYS) <= set(cli.RUN_JSON_KEYS)


def test_older_table_without_a_column_resumes_with_a_warning(tmp_path, capsys):
    out = tmp_path / "old"
    assert tiny(out) == 0
    df = pd.read_csv(out / "runs.csv")
    assert set(df["contact_model"]) == {engines.get("dem").contact_model}
    # What an older version wrote: no contact_model column, and one run still to do.
    old = df.drop(columns=["contact_model"]).iloc[:2]
    old.to_csv(out / "runs.csv", index=False)
    capsys.readouterr()
    assert tiny(out) == 0
    err = capsys.readouterr().err
    assert "predates the columns ['contact_model']" in err and "1 runs to do, 2 already done" in err
    new = pd.read_csv(out / "runs.csv")
    assert list(new.columns) == sweep.BASE_COLUMNS and len(new) == 3
    kept = new.set_index("n").loc[old["n"]]
    assert kept["contact_model"].isna().all()  # unknown for the old rows: left empty, not guessed
    assert (kept["f"].fillna(0).to_numpy() == old.set_index("n")["f"].fillna(0).to_numpy()).all()
    added = new[~new["n"].isin(old["n"])]
    assert (added["contact_model"] == engines.get("dem").contact_model).all()


def test_older_table_without_engine_code_is_not_said_to_leave_it_empty(tmp_path, capsys):
    out = tmp_path / "old"
    assert tiny(out) == 0
    df = pd.read_csv(out / "runs.csv")
    df.drop(columns=["engine_code"]).to_csv(out / "runs.csv", index=False)
    capsys.readouterr()
    assert tiny(out) == 0
    warning = next(line for line in capsys.readouterr().err.splitlines() if "predates the columns" in line)
    assert "['engine_code'] filled from each row's other columns" in warning and "empty" not in warning


def test_result_table_header_rules(tmp_path, capsys):
    path = tmp_path / "t.csv"
    path.write_text("b,a\n2,1\n")
    t = ResultTable(path, ["a", "b", "c"], ["a"])  # fewer columns, other order: resumes
    assert "predates the columns ['c']" in capsys.readouterr().err
    assert t.rows == [{"a": "1", "b": "2", "c": ""}] and path.read_text() == "b,a\n2,1\n"
    t.append({"a": 3, "b": 4, "c": 5})  # the first append writes the new header first
    assert path.read_text() == "a,b,c\n1,2,\n3,4,5\n"
    path.write_text("a,b,zzz\n1,2,3\n")
    with pytest.raises(TableError, match="columns"):
        ResultTable(path, ["a", "b", "c"], ["a"])  # a column this study does not know
    path.write_text("b,c\n1,2\n")
    with pytest.raises(TableError, match="columns"):
        ResultTable(path, ["a", "b", "c"], ["a"])  # the key column is missing


# ---- chunking and cost --------------------------------------------------------------------------------


def test_batched_engine_gets_multi_point_tasks_by_disk_budget():
    dem = engines.get("dem")
    assert dem.batched
    todo = [(n, s) for s in range(2) for n in (10, 20, 30, 40)]
    chunks = sweep.chunk(dem, todo, [0.01 * n for n, _ in todo], batch_disks=100)  # well under MAX_TASK_S
    assert sorted(p for c in chunks for p in c) == sorted(todo)
    assert len(chunks) == 2  # 200 disks at <= ~100 a task
    assert [sum(n for n, _ in c) for c in chunks] == [100, 100]  # balanced by cost
    assert len(sweep.chunk(dem, todo, [1.0] * len(todo), batch_disks=10_000, min_chunks=3)) == 3


def test_unbatched_engine_gets_one_point_per_task_dearest_first():
    pm = engines.get("pymunk")
    assert not pm.batched
    todo = [(10, 0), (40, 0), (20, 1)]
    chunks = sweep.chunk(pm, todo, [1.0, 4.0, 2.0], batch_disks=1000)
    assert chunks == [[(40, 0)], [(20, 1)], [(10, 0)]]


def test_plan_uses_engine_cost_cells_and_engine_limits(tmp_path):
    cfg = {e: engines.get(e).default_config().to_dict() for e in ("dem", "pymunk")}
    cells = (sweep.Cell({"v": "a"}), sweep.Cell({"v": "b"}, {"mu_disk": 0.0}, {"dem": {"clip_attraction": True}},
                                                 ("dem",)))  # fmt: skip
    sw = sweep.Sweep("t", tmp_path, (2, 4), {"dem": [0], "pymunk": [0, 1]}, 2.0, 1.0, cfg, ("dem", "pymunk"),
                     cells, ("v",), ("v",))  # fmt: skip
    tasks, weights = sw.plan(sw.table(), "rev")
    assert weights == sorted(weights, reverse=True)
    by = {(t.tags["v"], t.engine): t for t in tasks}
    assert ("b", "pymunk") not in by  # the cell is limited to dem
    assert by[("b", "dem")].config["clip_attraction"] is True and by[("a", "dem")].config["clip_attraction"] is False
    assert by[("b", "dem")].scene == {"mu_disk": 0.0} and len(by[("b", "dem")].points) == 2
    assert sum(len(t.points) for t in tasks if t.engine == "pymunk") == 4
    with pytest.raises(dataclasses.FrozenInstanceError):
        tasks[0].engine = "x"  # typed, frozen tasks
    k = tasks.index(by[("a", "dem")])
    dem = engines.get("dem")
    config = dem.config_from_dict(cfg["dem"])
    # A batched task's weight is the task's cost: its per-step overhead once, not once per point.
    assert weights[k] == pytest.approx(dem.batch_cost([Scene(n=n) for n, _ in tasks[k].points], config, 2.0, 1.0))
    assert weights[k] < sum(dem.cost(Scene(n=n), config, 2.0, 1.0) for n, _ in tasks[k].points)


# ---- failures -------------------------------------------------------------------------------------------


class _Flaky(engines.DemEngine):
    """The soft-disk engine, but the system with 3 disks fails (a stand-in for a blow-up)."""

    name = "flaky"
    contact_model = "flaky test law"

    def simulate(self, scenes, config, **kw):
        out = super().simulate(scenes, config, **kw)
        return [SimulationError("blew up", system=k) if sc.n == 3 else r
                for k, (sc, r) in enumerate(zip(scenes, out, strict=True))]


def test_failed_system_becomes_an_error_row_and_the_others_are_kept(monkeypatch):
    monkeypatch.setitem(engines.ENGINES, "flaky", _Flaky())
    cfg = engines.get("dem").default_config().to_dict()
    task = sweep.Task("flaky", cfg, ((2, 0), (3, 0), (4, 1)), 0.5, 0.0, "rev", tags={"v": "x"})
    rows = sweep.run_task(task)
    assert [(r["n"], r["seed"]) for r in rows] == [(2, 0), (3, 0), (4, 1)]
    bad = rows[1]
    assert bad["status"].startswith("error: blew up") and bad["f"] != bad["f"]  # NaN observables
    assert [r["status"] for r in (rows[0], rows[2])] == ["ok", "ok"]
    assert all(r["contact_model"] == "flaky test law" and r["v"] == "x" for r in rows)
    assert all(set(sweep.BASE_COLUMNS) <= set(r) for r in rows)


# ---- the registry drives options, choices and styles ------------------------------------------------------


class _Third(engines.SoftDiskEngine):
    name = "third-engine"
    label = "a third engine"


def test_options_and_styles_come_from_the_registry(monkeypatch):
    monkeypatch.setitem(engines.ENGINES, "third-engine", _Third())
    # Only the sweep studies' commands (the other modules' options are their own tests' business).
    monkeypatch.setattr(cli, "SUBCOMMAND_MODULES", ("studies.reversal", "studies.plots", "studies.ablation",
                                                   "studies.phase"))
    parser = cli.build_parser()
    grid = parser.parse_args(["study", "ablation", "--seeds-third-engine", "3", "--engines", "third-engine"])
    assert grid.seeds_third_engine == 3
    args = parser.parse_args(["study", "reversal", "--engines", "dem", "third-engine", "--dt-third-engine", "1e-5",
                              "--set-third-engine", "skin=0.2", "--dt-dem", "2e-5"])  # fmt: skip
    assert args.dt_third_engine == 1e-5 and args.set_third_engine == ["skin=0.2"] and args.dt_dem == 2e-5
    assert parser.parse_args(["study", "reversal"]).engines == list(engines.DEFAULT_STUDY_ENGINES)
    cfgs = study_options.engine_configs(args, args.engines)
    assert cfgs["third-engine"]["dt"] == 1e-5 and cfgs["third-engine"]["skin"] == 0.2
    styles = {e: engine_style(e) for e in engines.ENGINES}
    assert styles["third-engine"]["label"] == "a third engine"
    assert len({(s["color"], s["marker"]) for s in styles.values()}) == len(styles)  # a curve of its own
    assert parser.parse_args(["run", "--engine", "third-engine"]).engine == "third-engine"


def test_a_missing_subcommand_module_fails_loudly(monkeypatch):
    monkeypatch.setattr(cli, "SUBCOMMAND_MODULES", (*cli.SUBCOMMAND_MODULES, "studies.no_such_study"))
    with pytest.raises(ModuleNotFoundError, match="no_such_study"):
        cli.build_parser()


MINE = ["sweep.py", "sweep_grid.py", "grid.py", "critical.py", "figures.py", "reversal.py", "ablation.py", "phase.py",
        "plots.py", "cli.py", "run.py", "table.py", "executor.py", "dask_executor.py", "progress.py", "markdown.py"]


@pytest.mark.parametrize("name", MINE)
def test_no_engine_name_branches_or_hard_coded_choices(name):
    text = (STUDIES / name).read_text()
    assert not re.search(r"""(engine|name) *[!=]= *['"](dem|pymunk)""", text)
    assert not re.search(r"""choices=\(["']dem""", text)


@pytest.mark.slow
def test_a_third_engine_runs_in_a_study_and_draws_its_own_curve(monkeypatch, tmp_path):
    monkeypatch.setitem(engines.ENGINES, "third-engine", _Third())
    monkeypatch.setattr(cli, "SUBCOMMAND_MODULES", ("studies.reversal", "studies.plots"))
    out = tmp_path / "three"
    assert cli.main(["study", "reversal", "--engines", "dem", "third-engine", "--n", "2,3", "--seeds", "1",
                     "--periods", "1", "--settle", "0", "--jobs", "1", "--n-boot", "10", "--out", str(out)]) == 0
    df = pd.read_csv(out / "runs.csv")
    assert set(df["engine"]) == {"dem", "third-engine"} and (df["status"] == "ok").all()
    assert (out / "nc_third-engine.csv").exists()
    import matplotlib.pyplot as plt

    from studies import plots

    drawn = []
    monkeypatch.setattr(plt, "close", lambda fig: drawn.append(fig))
    plots.plot_reversal(out)
    (ax_d,) = [ax for ax in drawn[0].axes if ax.get_ylabel().startswith("$D$")]  # the D panel
    labels = [t.get_text() for t in ax_d.get_legend().get_texts()]
    assert labels == [engines.get("dem").label, "a third engine"]


def test_the_split_sweep_modules_keep_every_import_path():
    """studies.sweep was split by topic (the grid in studies.sweep_grid, a task in studies.sweep_task): every name
    it exported is still importable from it, the same object as in its new home."""
    from studies import sweep_grid, sweep_task

    for name in sweep.__all__:
        assert hasattr(sweep, name), name
    assert sweep.Cell is sweep_grid.Cell and sweep.upgrade_cells is sweep_grid.upgrade_cells
    assert sweep.Task is sweep_task.Task and sweep.run_task is sweep_task.run_task

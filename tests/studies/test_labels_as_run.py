"""Labels follow the settings as run (issue 29, item 2): a dem-spring study at tangential_stiffness_ratio = 1
said "(default k_t = 2/7 Y)" in runs.csv, the report and the run header. Every non-default setting appears in
runs.csv's contact_model words, ``swirl show``, ``swirl report``, the figure legends and ``swirl run``'s header."""

import json

import matplotlib.figure
import matplotlib.pyplot
import pandas as pd
import pytest

from reference_dem import Scene
from studies import engines
from studies.cli import main
from studies.labels import run_label, run_settings
from studies.sweep_task import contact_words
from tests.helpers import keep_figures_unrendered

SPRING = "dem-spring"


@pytest.fixture(scope="module")
def stiff_spring(tmp_path_factory):
    out = tmp_path_factory.mktemp("kt1") / "study"
    assert main(["study", "reversal", "--engines", SPRING, f"--set-{SPRING}", "tangential_stiffness_ratio=1",
                 "--n", "4,5", "--seeds", "1", "--periods", "1", "--settle", "0", "--jobs", "1", "--n-boot", "20",
                 "--out", str(out)]) == 0
    return out


def test_every_entry_describes_its_default_contact_law_as_before():
    # The committed rows' contact_model words are today's words at the defaults (no table reads as changed).
    # At the paper's Scene: MuJoCo's words follow the Scene's friction (condim 1 where a coefficient is 0).
    for entry in engines.ENGINES.values():
        assert contact_words(entry.name, entry.default_config().to_dict(), Scene()) == entry.contact_model
        assert entry.changed_settings(entry.default_config()) == {}


def test_the_rows_name_the_spring_stiffness_as_run(stiff_spring):
    df = pd.read_csv(stiff_spring / "runs.csv")
    assert len(df) == 2
    for words in df["contact_model"]:
        assert "default k_t" not in words and "k_t = 1 Y" in words
    assert run_settings(SPRING, df["config"]) == {"tangential_stiffness_ratio": 1.0}


def test_show_and_report_name_the_non_default_setting(stiff_spring, capsys):
    capsys.readouterr()
    assert main(["show", str(stiff_spring)]) == 0
    shown = capsys.readouterr().out
    assert "tangential_stiffness_ratio = 1" in shown and "default k_t" not in shown
    assert main(["report", str(stiff_spring)]) == 0
    report = (stiff_spring / "report.md").read_text()
    assert "default k_t" not in report
    assert "tangential_stiffness_ratio = 1" in report and "k_t = 1 Y" in report


def test_the_figure_legends_name_the_non_default_setting(stiff_spring, monkeypatch):
    from studies import plots

    figures = []
    monkeypatch.setattr(matplotlib.pyplot, "close", figures.append)
    plots.plot_reversal(stiff_spring, out=stiff_spring / "figs")
    (fig,) = figures
    legends = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    spring = [t for t in legends if t.startswith(engines.get(SPRING).label)]
    assert spring and all("tangential_stiffness_ratio = 1" in t for t in spring)


def test_run_header_names_the_law_as_run(capsys):
    args = ["run", "--engine", SPRING, "--set", "tangential_stiffness_ratio=1", "--n", "3", "--periods", "1",
            "--settle", "0"]
    assert main(args) == 0
    head = capsys.readouterr().out.splitlines()[0]
    assert head.startswith(f"engine {SPRING} (") and "k_t = 1 Y" in head and "default k_t" not in head
    assert main([*args, "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert "k_t = 1 Y" in result["contact_model"] and result["settings"] == {"tangential_stiffness_ratio": 1.0}


def test_a_label_lists_every_setting_not_the_default_and_values_that_differ_between_rows():
    entry = engines.get("pymunk")
    rows = [json.dumps(entry.default_config().replace(dt=1e-3).to_dict()),
            json.dumps(entry.default_config().replace(dt=2.5e-4, iterations=20).to_dict())]
    assert run_label("pymunk", rows[:1]) == f"{entry.label} [not the defaults: dt = 0.001 s]"
    assert run_settings("pymunk", rows) == {"dt": (0.001, 0.00025), "iterations": (10, 20)}
    assert run_label("pymunk", [json.dumps(entry.default_config().to_dict())]) == entry.label


def test_the_ablation_figures_name_pymunks_settings_as_run(tmp_path, monkeypatch):
    """The committed ablation ran pymunk at dt = 1e-3 s (its default is 5e-4 s): both figures say so."""
    import shutil
    from pathlib import Path

    from studies import ablation

    folder = tmp_path / "ablation"
    shutil.copytree(Path(__file__).parents[2] / "studies" / "results" / "ablation", folder)
    figures = keep_figures_unrendered(monkeypatch)
    ablation.plot_ablation(folder, out=tmp_path / "figs")
    f_fig, nc_fig = figures
    assert "dt = 0.001 s" in f_fig._suptitle.get_text()
    legend = [t.get_text() for t in nc_fig.axes[0].get_legend().get_texts()]
    assert any(t.startswith(engines.get("pymunk").label) and "dt = 0.001 s" in t for t in legend)

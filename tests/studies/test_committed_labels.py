"""Every committed table's labels tell the physics its rows ran with: the ``contact_model`` words of each row of
every runs.csv below studies/results are today's label function applied to that row's own recorded config.

The committed stiffness study said "(default k_t = 2/7 Y)" on its rows at k_t/Y = 1/7, 1/2 and 1, and it and the
dense study did not say that their spring rows ran the Coulomb rule ``spring_only`` (written before the field
existed; today's default is ``total``). ``studies.tools.relabel`` rewrote those cells from the rows' configs."""

import csv
import io
import json
import shutil
from pathlib import Path

import pytest

from reference_dem import Scene
from studies import engines
from studies.sweep_task import contact_words, contact_words_need_scene
from studies.tools import relabel

RESULTS = Path(__file__).resolve().parents[2] / "studies" / "results"
ALL_TABLES = sorted(RESULTS.rglob("runs.csv"))
#: The tables with a ``contact_model`` column (the others predate it: their labels are made from ``config``).
TABLES = [p for p in ALL_TABLES if "contact_model" in p.read_text().partition("\n")[0].split(",")]
#: The old words of the spring law, which every committed dem-spring row said whatever its settings.
OLD_SPRING_WORDS = "soft spring-dashpot, Cundall-Strack tangential spring with history (default k_t = 2/7 Y)"


def _rows(path: Path) -> list[dict[str, str]]:
    csv.field_size_limit(1 << 30)
    return list(csv.DictReader(io.StringIO(path.read_text(), newline="")))


@pytest.mark.parametrize("path", TABLES, ids=[str(p.parent.relative_to(RESULTS)) for p in TABLES])
def test_each_committed_rows_contact_model_is_the_label_of_its_own_config(path):
    rows = _rows(path)
    wrong = {}
    for line, row in enumerate(rows, start=2):
        assert row["engine"] in engines.ENGINES and row["config"].strip(), f"{path}:{line}: nothing says what ran"
        config = json.loads(row["config"])
        if contact_words_need_scene(row["engine"], config):
            # Its words were written with its Scene (MuJoCo's condim None), which the row does not keep: they must
            # be the words of one of the condims it can have run.
            want = sorted({contact_words(row["engine"], config, Scene(mu_disk=a, mu_wall=b))
                           for a in (0.0, 0.5) for b in (0.0, 0.5)})
            if row["contact_model"] not in want:
                wrong.setdefault((row["contact_model"], " or ".join(want)), []).append(line)
            continue
        want = contact_words(row["engine"], config)
        if row["contact_model"] != want:
            wrong.setdefault((row["contact_model"], want), []).append(line)
    assert not wrong, "\n".join(f"{path} lines {v[:3]}... ({len(v)} rows) say {old!r}, their config ran {new!r}"
                                for (old, new), v in wrong.items())


@pytest.mark.parametrize("path", ALL_TABLES, ids=[str(p.parent.relative_to(RESULTS)) for p in ALL_TABLES])
def test_each_committed_row_records_a_config_its_engine_reads(path):
    # What the labels of show, report and the figures are made from (studies.labels), in every table.
    rows = _rows(path)
    assert rows
    for line, row in enumerate(rows, start=2):
        entry = engines.get(row["engine"])
        assert isinstance(entry.config_from_dict(json.loads(row["config"])), entry.config_class), line


def test_the_stiffness_rows_name_their_own_spring_and_coulomb_rule():
    for row in _rows(RESULTS / "stiffness" / "runs.csv"):
        words, ratio = row["contact_model"], float(row["kt_ratio"])
        assert json.loads(row["config"])["tangential_stiffness_ratio"] == ratio
        assert ("default k_t = 2/7 Y" in words) == (ratio == 2 / 7), words
        assert "tangential_coulomb = spring_only" in words  # the rows predate the rule's field: they ran this one


@pytest.fixture
def stale_folder(tmp_path):
    """A copy of the committed stiffness folder whose rows carry the old words again."""
    out = tmp_path / "stiffness"
    out.mkdir()
    for name in ("runs.csv", "settings.json", "provenance.json"):
        shutil.copy(RESULTS / "stiffness" / name, out / name)
    rows = list(csv.reader(io.StringIO((out / "runs.csv").read_text(), newline="")))
    at = rows[0].index("contact_model")
    for row in rows[1:]:
        row[at] = OLD_SPRING_WORDS
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(rows)
    (out / "runs.csv").write_text(buf.getvalue())
    return out


def test_relabel_rewrites_only_the_contact_model_cells_and_records_it(stale_folder):
    before = _rows(stale_folder / "runs.csv")
    entries = json.loads((stale_folder / "provenance.json").read_text())
    assert relabel.main([str(stale_folder), "--check"]) == 1
    assert _rows(stale_folder / "runs.csv") == before  # --check writes nothing
    assert relabel.main([str(stale_folder)]) == 0
    after = _rows(stale_folder / "runs.csv")
    assert len(after) == len(before)
    for old, new in zip(before, after, strict=True):
        assert {k: v for k, v in old.items() if k != "contact_model"} == \
               {k: v for k, v in new.items() if k != "contact_model"}
    assert after == _rows(RESULTS / "stiffness" / "runs.csv")
    now = json.loads((stale_folder / "provenance.json").read_text())
    assert now[:-1] == entries and now[-1]["runs"] == 0
    assert sum(c["rows"] for c in now[-1]["relabelled"]["contact_model"]) == len(after)
    # Nothing left to do: the folder is left as it is, no second entry.
    text = (stale_folder / "runs.csv").read_bytes()
    assert relabel.main([str(stale_folder)]) == 0
    assert (stale_folder / "runs.csv").read_bytes() == text
    assert json.loads((stale_folder / "provenance.json").read_text()) == now


def test_the_stiffness_figure_names_the_rule_its_rows_and_its_reference_ran(tmp_path, monkeypatch):
    # The committed rows ran the earlier Coulomb rule (spring_only); the reversal study's dem-spring point drawn
    # beside k_t/Y = 2/7 ran today's (total): the title and that point's label say so (they said neither).
    from studies.stiffness import plot_stiffness
    from tests.helpers import keep_figures_unrendered

    figures = keep_figures_unrendered(monkeypatch)
    plot_stiffness(RESULTS / "stiffness", out=tmp_path)
    (fig,) = figures
    assert "tangential_coulomb = spring_only" in fig._suptitle.get_text()
    legends = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    (star,) = [t for t in legends if "reversal study (N =" in t]
    assert "tangential_coulomb = total" in star


def _same(cell: str, value) -> bool:  # noqa: ANN001
    if isinstance(value, bool) or not isinstance(value, int | float):
        return cell == str(value)
    try:
        return float(cell) == float(value)
    except ValueError:
        return False


@pytest.mark.parametrize("path", ALL_TABLES, ids=[str(p.parent.relative_to(RESULTS)) for p in ALL_TABLES])
def test_each_committed_rows_setting_columns_are_its_configs(path):
    # A column named as a config field (dt, mu_floor, ...) is a label of the row: it says what its config ran.
    wrong = []
    for line, row in enumerate(_rows(path), start=2):
        entry = engines.get(row["engine"])
        config = entry.config_from_dict(json.loads(row["config"])).to_dict()
        for name in set(row) & set(config):
            if config[name] is not None and row[name] != "" and not _same(row[name], config[name]):
                wrong.append(f"line {line}: {name} = {row[name]}, config {config[name]!r}")
    assert not wrong, f"{path}: " + "; ".join(wrong[:5])


def test_relabel_names_a_folder_without_a_table_in_one_line(tmp_path, capsys):
    assert relabel.main([str(tmp_path / "nothing_here")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nothing_here: no runs.csv" in err

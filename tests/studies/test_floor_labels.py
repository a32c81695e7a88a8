"""Issue 31: a floor row's labels name the floor contact that ran. The floor rows said "soft constraints, regularised
friction cone ... (MuJoCo)" whether MuJoCo's floor ran condim 1, 3 or 6 (with rolling and torsional friction), and
the soft engine's and Bullet's rows named their rolling resistance only where it was on: a result that could be read
as another floor's. The words are label-only code (``studies.physics.LABEL_ONLY``): relabelling moves no row's
physics fingerprint."""

from __future__ import annotations

import ast
import csv
import io
import json
import shutil
from pathlib import Path

import pytest

from studies import engines
from studies.floor import floor_cells
from studies.labels import contact_of, run_label
from studies.sweep_task import contact_words
from studies.tools import relabel
from tests.helpers import capture_figures

RESULTS = Path(__file__).resolve().parents[2] / "studies" / "results"
#: Every committed table with rows on a floor (the floor study's folders, MuJoCo's first floor study, ...).
FLOOR_TABLES = sorted(p for p in RESULTS.rglob("runs.csv") if '""floor"": true' in p.read_text()
                      and "contact_model" in p.read_text().partition("\n")[0])


def _rows(path: Path) -> list[dict[str, str]]:
    csv.field_size_limit(1 << 30)
    return list(csv.DictReader(io.StringIO(path.read_text(), newline="")))


def _what_ran(engine: str, config) -> list[str]:  # noqa: ANN001
    """The words a label of a floor run of ``config`` must hold: the floor's condim, friction, rolling model."""
    if engine == "mujoco":
        want = [f"MuJoCo condim {config.floor_condim()}"]
        if config.floor_rolling_friction:
            want.append(f"rolling friction μ_r = {config.floor_rolling_friction:g} cm")
        return want + (["frictionless"] if config.mu_floor == 0 else [f"μ_floor = {config.mu_floor:g}"])
    if engine == "bullet":
        r = config.floor_rolling_friction
        return [f"μ_floor = {config.mu_floor:g}" if config.mu_floor else "frictionless",
                f"μ_r = μ_roll R = {r:.4g} cm" if r else "no rolling friction"]
    return [f"μ_floor = {config.mu_floor:g}" if config.mu_floor else "frictionless",
            f"μ_roll = {config.mu_roll:g} (sds" if config.floor_rolling == "sds" else "no rolling resistance"]


def test_the_committed_floor_tables_are_found():
    names = {str(p.parent.relative_to(RESULTS)) for p in FLOOR_TABLES}
    assert {"floor", "floor_bullet", "floor_mujoco_floordamping4000", "mujoco_floor/mu0.5"} <= names


@pytest.mark.parametrize("path", FLOOR_TABLES, ids=[str(p.parent.relative_to(RESULTS)) for p in FLOOR_TABLES])
def test_every_committed_floor_rows_contact_model_names_the_floor_that_ran(path):
    for line, row in enumerate(_rows(path), start=2):
        entry = engines.get(row["engine"])
        config = entry.config_from_dict(json.loads(row["config"]))
        if not config.floor:
            continue
        words = row["contact_model"]
        assert "; floor: " in words, (path, line, words)
        for want in _what_ran(row["engine"], config):
            assert want in words, (path, line, want, words)


def test_each_floor_cells_words_name_its_floor_and_other_floors_other_words():
    """The words of every cell of the study on every floor engine, and MuJoCo's condim 6 (rolling and torsional
    friction) and a more damped floor: each names what it runs, and no two floors share words."""
    configs = []
    for cell in floor_cells():
        for name, fields in cell.config.items():
            entry = engines.get(name)
            configs.append((name, entry.config_from_dict({**entry.default_config().to_dict(), **fields})))
    mujoco = engines.get("mujoco")
    base = mujoco.make_config(floor=True, mu_floor=0.2)
    configs += [("mujoco", base.replace(floor_rolling_friction=0.006)),
                ("mujoco", base.replace(floor_rolling_friction=0.006, floor_torsional_friction=0.01)),
                ("mujoco", base.replace(floor_torsional_friction=0.01)), ("mujoco", base.replace(floor_damping=4e3))]
    seen: dict[str, tuple] = {}
    for name, config in configs:
        words = contact_words(name, config.to_dict())
        for want in _what_ran(name, config):
            assert want in words, (name, want, words)
        key = (name, json.dumps(config.to_dict(), sort_keys=True))
        assert seen.setdefault(words, key) == key, f"{words!r}: two floors, one label"
    assert "condim 6" in contact_words("mujoco", base.replace(floor_rolling_friction=0.006).to_dict())
    assert "condim 3" in contact_words("mujoco", base.to_dict())
    assert "b_f = 4000 1/s" in contact_words("mujoco", base.replace(floor_damping=4e3).to_dict())
    # off the floor the words are the planar ones, as before
    for name in engines.with_floor():
        entry = engines.get(name)
        assert contact_words(name, entry.default_config().to_dict()) == entry.describe_contact(entry.default_config())


def test_show_report_and_legends_name_the_floor_contact(tmp_path, monkeypatch):
    from studies.floor import plot_floor
    from studies.show import show_text, write_report

    folder = tmp_path / "floor_mujoco_floordamping4000"
    shutil.copytree(RESULTS / folder.name, folder)
    configs = [r["config"] for r in _rows(folder / "runs.csv")]
    label = run_label("mujoco", configs)
    assert "MuJoCo condim 3" in label and "b_f = 4000 1/s" in label, label
    assert "MuJoCo condim 3" in contact_of("mujoco", configs)
    assert "MuJoCo condim 3" in show_text(folder)
    assert "MuJoCo condim 3" in write_report(folder, tmp_path / "report.md").read_text()
    figs = capture_figures(monkeypatch)
    plot_floor(folder, tmp_path / "figures")
    legends = [t.get_text() for ax in figs["fig_floor.png"].axes if ax.get_legend()
               for t in ax.get_legend().get_texts()]
    floor = [t for t in legends if "μ_floor = 0.2" in t]
    assert floor and all("MuJoCo condim 3" in t and "b_f = 4000 1/s" in t for t in floor), legends


def test_a_label_only_method_moves_no_fingerprint():
    """The words live in the adapters (what an engine knows), in methods named in ``LABEL_ONLY``: their code is no
    part of the physics fingerprint, any other method's is."""
    from studies.physics import LABEL_ONLY, _code

    src = "class E:\n    def run(self):\n        return 1\n    def {name}(self, config):\n        return {words!r}\n"
    for name in LABEL_ONLY:
        one, other = (_code(ast.parse(src.format(name=name, words=w))) for w in ("condim 3", "condim 6"))
        assert one == other
    one, other = (_code(ast.parse(src.format(name="simulate_more", words=w))) for w in ("condim 3", "condim 6"))
    assert one != other


def test_relabelling_a_stale_floor_folder_changes_its_words_only(tmp_path):
    folder = tmp_path / "floor_mujoco_floordamping4000"
    shutil.copytree(RESULTS / folder.name, folder)
    rows = list(csv.reader(io.StringIO((folder / "runs.csv").read_text(), newline="")))
    at = rows[0].index("contact_model")
    for row in rows[1:]:  # the words these rows were written with, before the floor was named
        row[at] = engines.get("mujoco").contact_model
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(rows)
    (folder / "runs.csv").write_text(buf.getvalue())
    before = _rows(folder / "runs.csv")
    assert relabel.main([str(folder)]) == 0
    after = _rows(folder / "runs.csv")
    assert after == _rows(RESULTS / folder.name / "runs.csv")
    for old, new in zip(before, after, strict=True):
        assert {k: v for k, v in old.items() if k != "contact_model"} == \
               {k: v for k, v in new.items() if k != "contact_model"}  # the physics column among them
        assert "MuJoCo condim 3" in new["contact_model"] and "b_f = 4000 1/s" in new["contact_model"]

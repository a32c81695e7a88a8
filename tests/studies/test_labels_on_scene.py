"""A default that is a rule over the Scene is compared on the Scene each row ran (``Engine.changed_settings_in``,
``studies.labels.row_scenes``): MuJoCo's condim None is condim 1 where a friction coefficient is 0, else 3. The
committed full study's MuJoCo rows were stored before the field (read back as the condim 3 they ran) at the
paper's friction, i.e. the default model, and its figures said "[not the defaults: condim = 3]"."""

import json
import shutil
from pathlib import Path

import pandas as pd

from reference_dem import Scene
from studies import engines
from studies.labels import contact_of, row_scenes, run_label, run_settings
from swirl_mujoco import MujocoConfig
from tests.helpers import keep_figures_unrendered

RESULTS = Path(__file__).resolve().parents[2] / "studies" / "results"
MUJOCO = engines.get("mujoco")
#: A planar config as the committed rows store it: written before MujocoConfig.condim existed.
LEGACY = json.dumps({k: v for k, v in MujocoConfig().to_dict().items() if k != "condim"}, sort_keys=True)


def _cell(config: MujocoConfig) -> str:
    return json.dumps(config.to_dict(), sort_keys=True)


def test_a_default_mujoco_row_with_the_resolved_condim_is_labelled_as_the_default():
    # The stored config reads back as condim 3; on the paper's Scene (mu_disk = mu_wall > 0) the default's rule
    # builds condim 3 for both contact kinds too: the same model.
    assert MujocoConfig.from_dict(json.loads(LEGACY)).condim == 3
    paper = Scene()
    assert paper.mu_disk > 0 and paper.mu_wall > 0
    for cell in (LEGACY, _cell(MujocoConfig(condim=3)), _cell(MujocoConfig())):
        assert run_settings("mujoco", [cell], paper) == {}
        assert run_label("mujoco", [cell], scenes=[paper]) == MUJOCO.label
    # At mu = 0 on both kinds the rule gives condim 1: an explicit condim 1 there is the default's too.
    frictionless = Scene(mu_disk=0.0, mu_wall=0.0)
    assert run_label("mujoco", [_cell(MujocoConfig(condim=1))], scenes=frictionless) == MUJOCO.label
    # With friction_damping the explicit pairs run condim 3 whatever condim says: only friction_damping is named.
    damped = _cell(MujocoConfig(condim=3, friction_damping=300.0))
    assert run_settings("mujoco", [damped], Scene(mu_wall=0.0)) == {"friction_damping": 300.0}


def test_a_condim_other_than_the_rules_is_still_not_the_defaults():
    # The same stored condim 3 where a coefficient is 0: the default would have run condim 1 on that kind.
    for scene in (Scene(mu_wall=0.0), Scene(mu_disk=0.0), Scene(mu_disk=0.0, mu_wall=0.0)):
        assert MujocoConfig().contact_condims(scene) != {"disk": 3, "wall": 3}
        assert run_label("mujoco", [LEGACY], scenes=[scene]) == f"{MUJOCO.label} [not the defaults: condim = 3]"
    # condim 1 with friction (the rule: 3) is named, and so is any condim where the Scene is not known.
    assert run_settings("mujoco", [_cell(MujocoConfig(condim=1))], Scene()) == {"condim": 1}
    assert run_settings("mujoco", [LEGACY]) == {"condim": 3}
    assert run_settings("mujoco", [LEGACY], [None]) == {"condim": 3}
    # Rows of one config on two Scenes: the default's at one, condim 3 at the other (None: the default's value).
    assert run_settings("mujoco", [LEGACY, LEGACY], [Scene(), Scene(mu_wall=0.0)]) == {"condim": (None, 3)}


def test_the_other_engines_defaults_are_values_not_rules():
    # Their labels do not depend on the Scene: a changed setting is named on every Scene, the defaults on none.
    for name, entry in engines.ENGINES.items():
        if name == "mujoco":
            continue
        default = entry.default_config()
        for scene in (None, Scene(), Scene(mu_disk=0.0, mu_wall=0.0)):
            assert entry.changed_settings_in(default, scene) == {}
            changed = default.replace(dt=default.dt / 2)
            assert entry.changed_settings_in(changed, scene) == entry.changed_settings(changed) == {
                "dt": default.dt / 2}


def test_row_scenes_are_the_folders_scene_and_each_rows_cell():
    full = pd.read_csv(RESULTS / "full" / "runs.csv")
    scenes = row_scenes(RESULTS / "full", full)
    assert [s.n for s in scenes] == list(full["n"]) and all(s.replace(n=Scene().n) == Scene() for s in scenes)
    # A folder with --scene (settings.json "scene"): every row on it.
    planar = RESULTS / "mujoco_floor" / "planar"
    stored = json.loads((planar / "settings.json").read_text())["scene"]
    assert stored and all(s == Scene(n=s.n, **stored) for s in row_scenes(planar, pd.read_csv(planar / "runs.csv")))
    # A grid: each row gets its own cell's scene, matched by the cell's tags.
    ablation = RESULTS / "ablation"
    rows = pd.read_csv(ablation / "runs.csv")
    cells = {c["tags"]["variant"]: c["scene"] for c in json.loads((ablation / "settings.json").read_text())["cells"]}
    got = row_scenes(ablation, rows)
    assert all(s is not None for s in got)
    for (_, row), scene in zip(rows.iterrows(), got, strict=True):
        assert scene == Scene(n=int(row["n"]), **cells[row["variant"]])
    assert {s.mu_wall for s, v in zip(got, rows["variant"], strict=True) if v == "no_wall_friction"} == {0.0}
    # Not recorded: no settings.json, a row in no cell.
    assert row_scenes(RESULTS / "mujoco_floor_sensitivity", rows[:2]) == [None, None]
    assert row_scenes(ablation, [{"variant": "not_a_cell", "param": "x", "value": 1.0, "n": 3}]) == [None]


def test_the_full_studys_figures_and_show_name_mujoco_as_the_default(tmp_path, monkeypatch):
    from reference_dem import Trajectory
    from studies import plots
    from studies.plot_labels import row_label
    from studies.show import show_text

    folder = RESULTS / "full"
    figures = keep_figures_unrendered(monkeypatch)
    plots.plot_reversal(folder, out=tmp_path)
    (fig,) = figures
    legends = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    mujoco = [t for t in legends if t.startswith(MUJOCO.label)]
    assert mujoco and not any("not the defaults" in t for t in legends), mujoco
    for file in sorted((folder / "traj").glob("mujoco_*.npz")):
        assert "not the defaults" not in row_label(folder, Trajectory.load(file))
    shown = show_text(folder, only=["mujoco"])
    assert f"mujoco ({MUJOCO.label})" in shown and "not the defaults" not in shown
    # The contact law as run: condim 3 on both kinds, the cone.
    assert contact_of("mujoco", pd.read_csv(folder / "runs.csv")["config"], Scene()) == MUJOCO.contact_model


def test_a_mujoco_study_without_friction_on_the_wall_names_the_legacy_condim(tmp_path, monkeypatch):
    # The committed full folder as if it had run with --scene mu_wall=0: the same stored rows ran condim 3 on the
    # wall, where today's default would run condim 1, so the legend names it.
    from studies import plots

    folder = tmp_path / "full"
    folder.mkdir()
    rows = pd.read_csv(RESULTS / "full" / "runs.csv")
    rows[rows["engine"] == "mujoco"].assign(mu_wall=0.0).to_csv(folder / "runs.csv", index=False)
    settings = json.loads((RESULTS / "full" / "settings.json").read_text())
    settings["scene"] = {"mu_wall": 0.0}
    (folder / "settings.json").write_text(json.dumps(settings))
    shutil.copy(RESULTS / "full" / "nc_mujoco.csv", folder / "nc_mujoco.csv")
    figures = keep_figures_unrendered(monkeypatch)
    plots.plot_reversal(folder, out=tmp_path / "figs")
    (fig,) = figures
    legends = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    mujoco = [t for t in legends if t.startswith(MUJOCO.label)]
    assert mujoco and all("[not the defaults: condim = 3]" in t for t in mujoco), mujoco

"""Each engine's ``scene_fields_unused`` (the source of the ``--<field> has no effect on engine ...`` warning) is
true to what the engine does: a Scene field it declares unused leaves the trajectory bit-identical, and every
other field, changed, changes it. An engine that ignores a field without declaring it (so the user's setting
would be dropped without a word) fails here; a new registry entry gets this test by registering."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from reference_dem import Scene
from reference_dem.scene import SCENE_FIELDS
from studies import engines

#: Twelve disks for a quarter drive period: they meet the wall and each other (every contact kind is exercised;
#: a field an engine reads but this run did not exercise would fail here, so the run is long enough).
SCENE = Scene(n=12)
PERIODS = 0.25
#: One change per field, each within its allowed range and large enough to move any engine that reads it.
CHANGED = {
    "dish_radius": 4.7, "amplitude": 1.5, "frequency": 2.8, "sense": -1, "disk_radius": 0.58, "density": 2.5,
    "inertia_factor": 0.3, "stiffness": 2.0e7, "gamma_n": 1600.0, "gamma_t": 300.0, "mu_disk": 0.2, "mu_wall": 0.2,
}  # fmt: skip


def test_every_scene_field_but_n_has_a_change():
    assert set(CHANGED) == set(SCENE_FIELDS) - {"n"}


def _positions(name: str, scene: Scene) -> np.ndarray:
    (tr,) = engines.get(name).simulate([scene], None, periods=PERIODS, seeds=[0])
    return tr.pos


@pytest.mark.parametrize("name", engines.names())
def test_declared_unused_fields_are_unused_and_the_rest_are_read(name):
    e = engines.get(name)
    unused = set(e.scene_fields_unused(e.make_config({})))
    base = _positions(name, SCENE)
    wrong = []
    for field, value in CHANGED.items():
        pos = _positions(name, dataclasses.replace(SCENE, **{field: value}))
        same = pos.shape == base.shape and np.array_equal(pos, base)
        if same != (field in unused):
            wrong.append(f"{field}: {'ignored but not declared unused' if same else 'declared unused but read'}")
    assert not wrong, f"{name}: " + "; ".join(wrong)

"""The compiled floor's kernels are cached on disk (reference_dem.dem.compiled.floor_build): a second process
loads them from numba's cache instead of compiling them (they were closures built per process, ~15-40 CPU s
before every first floor run). Read from numba's own records (the dispatchers' cache hits and misses, the
index files), not from a clock."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("numba")

ROOT = Path(__file__).resolve().parents[2]

#: One short frictionless floor run at N = 3 (its law set is the smallest to compile: no tangential law), then
#: numba's record of each kernel the run called: cache hits and misses (a miss is a compile), and its positions.
SCRIPT = r"""
import json
from reference_dem import Scene
from reference_dem.dem import DemConfig, simulate
from reference_dem.dem.compiled import floor_build
from reference_dem.dem.laws import NORMAL_LAW, NORMAL_LAWS, TANGENTIAL_LAWS

scene = Scene(n=3, inertia_factor=0.4, mu_disk=0.0, mu_wall=0.0)
config = DemConfig(floor=True, mu_floor=0.0, backend="numba")
key = floor_build.law_set(NORMAL_LAWS[NORMAL_LAW](config), TANGENTIAL_LAWS[config.tangential](config), config, False)
before = floor_build.floor_is_cached(*key)
tr = simulate(scene, config, periods=10 * config.dt * scene.frequency, sample_every=1, seed=1)
stats = {name: fn.stats for name, fn in zip(floor_build.KERNELS, floor_build.floor_kernels(*key))}
print(json.dumps({"before": before, "after": floor_build.floor_is_cached(*key), "backend": tr.info["backend"],
                  "hits": {n: sum(s.cache_hits.values()) for n, s in stats.items()},
                  "misses": {n: sum(s.cache_misses.values()) for n, s in stats.items()},
                  "pos": tr.pos.tolist(), "z": tr.z.tolist()}))
"""


def _process(cache: Path) -> dict:
    env = dict(os.environ, SWIRL_KERNEL_CACHE=str(cache),
               PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = subprocess.run([sys.executable, "-c", SCRIPT], cwd=ROOT, env=env, capture_output=True, text=True,
                         timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_a_second_process_loads_the_floor_kernels_from_the_disk_cache(tmp_path):
    """The first process (an empty kernel folder) compiles the four kernels a run calls and leaves numba's index
    files; the second finds them cached before it runs, loads every kernel from the cache (hits, no miss) and
    steps the same positions and heights to the bit."""
    first = _process(tmp_path)
    assert first["backend"] == "numba"
    assert first["before"] is False and first["after"] is True
    assert all(first["misses"][name] >= 1 for name in first["misses"]), first["misses"]  # compiled
    second = _process(tmp_path)
    assert second["before"] is True
    assert all(second["hits"][name] >= 1 for name in second["hits"]), second["hits"]
    assert all(second["misses"][name] == 0 for name in second["misses"]), second["misses"]  # compiled nothing
    assert second["pos"] == first["pos"] and second["z"] == first["z"]


def _fingerprint_moves(tmp_path, monkeypatch, module: str, old: str, new: str) -> None:
    """The soft engine's physics fingerprint (studies/physics.py, which follows import statements) changes when
    one line of the kernel template ``module`` (read as text by the kernel builder) changes from ``old`` to ``new``."""
    from reference_dem.dem.compiled import build
    from studies import physics

    real = physics._file
    physics._parsed.cache_clear()
    base = physics.source_fingerprint(["studies.engines.dem"])
    changed = tmp_path / f"{module.rpartition('.')[2]}.py"
    text = (build.HERE / changed.name).read_text()
    assert old in text
    changed.write_text(text.replace(old, new))
    monkeypatch.setattr(physics, "_file", lambda name: changed if name == module else real(name))
    physics._parsed.cache_clear()
    try:
        assert physics.source_fingerprint(["studies.engines.dem"]) != base
    finally:
        physics._parsed.cache_clear()


def test_the_physics_fingerprint_covers_the_floor_template(tmp_path, monkeypatch):
    """The floor's kernels are generated from compiled/floor.py read as text; the soft engine's physics fingerprint
    (studies/physics.py, which follows import statements) still covers its code: a changed kernel line changes
    the fingerprint, so rows made with it are not taken for the earlier code's."""
    _fingerprint_moves(tmp_path, monkeypatch, "reference_dem.dem.compiled.floor", "out[i, 2] -= GRAVITY",
                       "out[i, 2] -= 2.0 * GRAVITY")


def test_the_physics_fingerprint_covers_the_planar_row_loop(tmp_path, monkeypatch):
    """The planar kernels are generated from compiled/rowloop.py read as text (build.py); the soft engine's
    physics fingerprint must still cover that file: a changed line of the row loop changes the fingerprint (it
    did not: nothing imported rowloop, and studies/physics.py follows import statements)."""
    _fingerprint_moves(tmp_path, monkeypatch, "reference_dem.dem.compiled.rowloop", "STATEFUL = False",
                       "STATEFUL = True")

"""The engine-neutral core's numba disk caches can be trusted (issue 29): the kernels of reference_dem.cells,
.relax and .clear (the impulse engines' guard and every engine's placement) and the benchmarks' hand-written
kernel are compiled through reference_dem.kernel_cache.njit_cached, the same helper as the soft engine's: a torn
numba index (.nbi) or data (.nbc) file is removed and the kernel compiled again (UnpicklingError at this and every
later run before), and under a code-changing NUMBA_* setting, which numba's cache ignores, no disk cache is used
(before, numba loaded the default build under NUMBA_BOUNDSCHECK=1, unchecked, and the reverse).
Each test runs fresh processes with their own NUMBA_CACHE_DIR."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("numba")

ROOT = Path(__file__).resolve().parents[2]
TAG = f"py{sys.version_info.major}{sys.version_info.minor}"

#: One call of the impulse engines' compiled guard (it compiles or loads it), then its cache hits and misses. The
#: cheapest core kernel to compile (~0.3 s); the others go through the same helper (the second test shows it).
RUN = r"""
import json
import numpy as np
from reference_dem import clear
rows = np.zeros((3, 4)); rows[1, :2] = (1.0, 0.0); rows[2, :2] = (-1.0, 0.0)
check = clear.compiled()
print(json.dumps([bool(check(rows, 0, 9.0, 0.25, True)), bool(check(rows, 0, 0.5, 0.25, True)),
                  sum(check.stats.cache_hits.values()), sum(check.stats.cache_misses.values())]))
"""


def _env(numba_dir: Path, **extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env.update(NUMBA_CACHE_DIR=str(numba_dir), PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""),
               **extra)
    return env


def _run(code: str, env: dict[str, str], cwd: Path) -> str:
    out = subprocess.run([sys.executable, "-c", code], cwd=cwd, env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    return out.stdout.strip().splitlines()[-1]


@pytest.mark.parametrize("torn", ["index", "data"])
def test_a_torn_cache_file_of_the_core_kernels_is_rebuilt(torn, tmp_path):
    """Compile a core kernel, tear its numba index or data file (as a kill -9 during a copy or a full disk leaves
    it), run again: the same answers, the kernel compiled afresh (UnpicklingError at this and every later run
    before); a third run loads it whole again."""
    env = _env(tmp_path / "numba")
    assert json.loads(_run(RUN, env, tmp_path)) == [True, False, 0, 1]
    (file,) = (tmp_path / "numba").glob(f"*/clear.clear_loop-*.{TAG}.{'nbi' if torn == 'index' else '*.nbc'}")
    file.write_bytes(file.read_bytes()[: file.stat().st_size // 2])
    assert json.loads(_run(RUN, env, tmp_path)) == [True, False, 0, 1]  # compiled again
    assert json.loads(_run(RUN, env, tmp_path)) == [True, False, 1, 0]  # and cached whole again


PROBE = r"""
import json
from reference_dem import cells, clear, relax
from studies.bench import kernel_minimal
relax._fire_compiled()
kinds = {"cells": cells._close_pairs_compiled(), "clear": clear.compiled(), "relax.fire": relax._fire_compiled(),
         "relax.block": relax._block, "bench": kernel_minimal.build}
print(json.dumps({k: type(d._cache).__name__ for k, d in kinds.items()}))
"""


@pytest.mark.parametrize("setting", [{}, {"NUMBA_BOUNDSCHECK": "1"}, {"NUMBA_OPT": "0"}],
                         ids=["default", "boundscheck", "opt0"])
def test_the_core_kernels_skip_the_disk_cache_under_a_code_changing_numba_setting(setting, tmp_path):
    """numba caches these kernels by their file, blind to NUMBA_BOUNDSCHECK, NUMBA_OPT, ...: under such a setting
    they compile in the process, neither loaded from nor written to the disk cache (numba's NullCache); without one
    they are cached (FunctionCache). Before, they were cached under every setting (a bounds-checked run loaded the
    unchecked build). Nothing compiles here: the dispatchers are made, not called."""
    kinds = json.loads(_run(PROBE, _env(tmp_path / "numba", **setting), tmp_path))
    expected = "NullCache" if setting else "FunctionCache"
    assert kinds == dict.fromkeys(("cells", "clear", "relax.fire", "relax.block", "bench"), expected)

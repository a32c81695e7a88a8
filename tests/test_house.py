"""The layout's promises: the core stands apart from the soft-disk engine; engines are reached through one door."""

from __future__ import annotations

import subprocess
import sys


def _loaded_after(statement: str) -> set[str]:
    code = f"import sys; {statement}; print(' '.join(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    return set(out.split())


def test_pymunk_engine_imports_only_the_core():
    mods = _loaded_after("import swirl_pymunk")
    assert "reference_dem.scene" in mods
    assert not any(m == "reference_dem.dem" or m.startswith("reference_dem.dem.") for m in mods)


def test_core_does_not_load_pymunk_or_the_soft_engine():
    mods = _loaded_after("import reference_dem, reference_dem.observables, reference_dem.cells")
    assert "pymunk" not in mods
    assert "reference_dem.dem" not in mods

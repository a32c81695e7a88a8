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


def _study_sources():
    from pathlib import Path

    root = Path(__file__).resolve().parents[2] / "studies"
    return [p for p in root.rglob("*.py") if "results" not in p.parts]


def test_no_engine_name_branches_in_studies():
    """Engines are reached through studies.engines' registry; a branch on a name is a place a new engine
    would have to be added by hand."""
    import re

    pattern = re.compile(r"""(engine|name)\s*[!=]=\s*['"](dem|pymunk|dem-spring)['"]""")
    hits = [f"{p}:{k}" for p in _study_sources() for k, line in enumerate(p.read_text().splitlines(), 1)
            if pattern.search(line)]
    assert not hits, "engine-name branches: " + ", ".join(hits)


def test_no_private_names_across_packages():
    """Studies use the engines' public API only (no `from swirl_pymunk.engine import _COL`)."""
    import re

    pattern = re.compile(r"from (reference_dem|swirl_pymunk)[\w.]* import .*\b_[A-Za-z]\w*")
    hits = [f"{p}:{k}" for p in _study_sources() for k, line in enumerate(p.read_text().splitlines(), 1)
            if pattern.search(line)]
    assert not hits, "private names imported across packages: " + ", ".join(hits)

"""Every script in examples/ runs to the end (each is a short run; the docs' gallery shows them)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

#: Slow (make test-fast skips it): it builds or runs the whole of its subject.
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))


def test_there_are_examples():
    assert {p.stem for p in EXAMPLES} >= {"run_each_engine", "sweep_scene_field", "read_study", "gsd_to_viewer"}


@pytest.mark.parametrize("script", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs(script: Path, tmp_path: Path):
    args = [str(tmp_path)] if script.stem == "gsd_to_viewer" else []
    env = {**os.environ, "MPLBACKEND": "Agg"}
    done = subprocess.run([sys.executable, str(script), *args], cwd=tmp_path, env=env, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip(), "an example prints what it computed"
    if script.stem == "gsd_to_viewer":
        assert (tmp_path / "swirl_N37.gsd").stat().st_size > 0
        assert (tmp_path / "swirl_N37_last_frame.png").stat().st_size > 0


def test_the_readme_python_example_runs(capsys):
    text = (ROOT / "README.md").read_text()
    blocks = text.split("```python\n")[1:]
    assert blocks, "the README shows one Python example"
    exec(compile(blocks[0].split("```")[0], "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert out.startswith("f = ") and "rad/s, D = " in out

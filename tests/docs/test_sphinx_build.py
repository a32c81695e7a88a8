"""The documentation site builds without a warning (``sphinx-build -W``): every page, every cross-reference and
every docstring of the API reference. Needs the docs extra (sphinx, myst-parser), which ``make`` installs."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

#: Slow (make test-fast skips it): it builds or runs the whole of its subject.
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]


def test_docs_build_without_warnings(tmp_path: Path):
    done = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
                           str(ROOT / "docs"), str(tmp_path / "html")], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, (done.stderr or done.stdout)[-4000:]
    assert (tmp_path / "html" / "index.html").exists()
    assert (tmp_path / "html" / "api.html").exists()

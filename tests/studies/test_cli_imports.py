"""Building the ``swirl`` command line imports no compiler: numba (and LLVM, through llvmlite) load only when a
command runs compiled code (studies/first_note.py's early note counts on it; numba's import costs every command
about a second). A bench module that imported numba at its top (studies/bench/kernel_minimal.py, through
kernel_bench.py, which the parser imports) broke this."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_building_the_command_line_imports_neither_numba_nor_llvmlite():
    code = ("import sys\nfrom studies import cli\ncli.build_parser()\n"
            "print(sorted(m for m in ('numba', 'llvmlite') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]", out.stdout

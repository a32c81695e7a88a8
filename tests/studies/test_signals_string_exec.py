"""A Ctrl-C whose KeyboardInterrupt leaves a string ``exec`` ends ``python -m swirl`` with 130, not -2.

CPython (3.8-3.12) marks an exact KeyboardInterrupt leaving ``exec(str)``/``eval(str)`` as unhandled even when
the caller catches it; under ``python -m`` the interpreter then kills itself with SIGINT after a clean exit.
dataclasses, namedtuple and numba exec strings at import and compile time, so about 1 Ctrl-C in 100 sent in a
study's first seconds gave rc -2 after the one line (seen in the looped suite:
test_a_signal_at_any_delay_from_0_05_to_1_5_s[SIGINT]; an strace showed the interpreter's own
``kill(getpid(), SIGINT)`` after finalisation). studies.signals raises a subclass, which CPython does not mark.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

SCRATCH = """
import sys
sys.path.insert(0, {root!r})
from studies import signals

def main():
    with signals.handled():
        signals.arm()
        try:
            # The signal arrives, and the handler raises, inside code run from a string (as numba's is).
            exec("import os, signal, time\\nos.kill(os.getpid(), signal.SIGINT)\\ntime.sleep(5)")
        except KeyboardInterrupt as exc:
            signals.stopping()
            return signals.exit_status(exc)
    return 0

sys.exit(main())
"""


def test_a_ctrl_c_raised_inside_a_string_exec_exits_130_under_python_m(tmp_path):
    (tmp_path / "scratch_ctrl_c.py").write_text(SCRATCH.format(root=str(ROOT)))
    from tests.helpers import terminal_signals

    # -m, as the tests and `python -m swirl` run it (a script file takes another exit path, unaffected).
    proc = subprocess.run([sys.executable, "-m", "scratch_ctrl_c"], cwd=tmp_path, capture_output=True, text=True,
                          timeout=60, preexec_fn=terminal_signals)
    assert proc.returncode == 130, (proc.returncode, proc.stderr[-2000:])
    assert "Traceback" not in proc.stderr, proc.stderr

"""SIGTERM ends ``swirl bench impulse-plain`` between two timed runs, also when its exception is swallowed in a
library callback: pymunk frees its bodies in cffi ``ffi.gc`` callbacks, where cffi prints a raised exception
("Exception ignored from callback for ffi.gc", a traceback) and drops it; the bench then ran on to its end (at
the committed sizes tens of seconds after the signal, and a helper had to SIGKILL it). The shared interleaved timer
(studies.bench.common.interleaved) now raises the recorded signal before and after every run, so the command
ends with its one line and 143, and the tables of the engines already measured are kept; the swallowed
exception's traceback is not printed (studies.signals.handled's unraisable hook)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

from tests.helpers import terminal_signals

ROOT = Path(__file__).resolve().parents[2]

# The child: the bench on tiny runs (20 steps, a short settling), every timed run counted on stderr; the second
# timed run of the second engine drops a cffi object whose ffi.gc destructor says "in-gc" and waits there (up to
# 30 s) for the parent's SIGTERM, so the signal's exception is raised inside the callback, as it was inside
# pymunk's freebody.
CHILD = r"""
import sys, time
import cffi
from studies import entry
from studies.bench import impulse_plain as ip

ip.STEPS = {n: 20 for n in ip.STEPS}
ip.SETTLE = {n: 0.02 for n in ip.SETTLE}
ffi, started, timers = cffi.FFI(), [], ip.timers

def wait_in_gc(_):
    try:  # the signal may land while "in-gc" is still being written: inside the try too
        print("in-gc", file=sys.stderr, flush=True)
        for _ in range(3000):
            time.sleep(0.01)
    except BaseException as exc:  # raised here, then dropped by cffi
        print("raised-in-gc", type(exc).__name__, file=sys.stderr, flush=True)
        raise

def counted(engine, n, st):
    def run(name, f):
        def go():
            started.append(engine)
            print("run", engine, name, file=sys.stderr, flush=True)
            if started.count(engine) == 2 and engine == "box2d":
                p = ffi.gc(ffi.new("char[]", 1), wait_in_gc)
                del p
            return f()
        return go
    return {name: run(name, f) for name, f in timers(engine, n, st).items()}

ip.timers = counted
sys.exit(entry.main(sys.argv[1:]))
"""


def test_sigterm_swallowed_in_a_cffi_callback_still_ends_the_bench_between_two_runs(tmp_path):
    argv = ["bench", "impulse-plain", "--engines", "pymunk,box2d", "--ns", "37", "--repeats", "3",
            "--out", str(tmp_path)]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-c", CHILD, *argv], cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, preexec_fn=terminal_signals)
    lines = []
    try:
        for line in proc.stderr:  # up to the destructor's "in-gc" (or the child's end)
            lines.append(line.rstrip("\n"))
            if line.startswith("in-gc"):
                os.kill(proc.pid, signal.SIGTERM)
                break
        _, rest = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    lines += rest.splitlines()
    where = f"rc {proc.returncode}\n" + "\n".join(lines[-40:])
    assert "in-gc" in lines, where
    assert "raised-in-gc Terminated" in lines, where  # the signal's exception was raised in the callback ...
    assert "Traceback" not in rest and "Exception ignored" not in rest, where  # ... dropped without a traceback
    runs = [line.split()[1:] for line in lines if line.startswith("run ")]
    # ... and the bench stopped after the run it was in: not the remaining 10 of box2d's 4 variants x 3 rounds.
    assert [e for e, _ in runs].count("box2d") == 2, where
    assert proc.returncode == 143, where
    assert lines[-1].startswith("swirl: terminated (SIGTERM)"), where
    assert (tmp_path / "bench_pymunk_plain.csv").exists(), where  # the finished engine's table is kept
    assert not (tmp_path / "bench_box2d_plain.csv").exists(), where  # the one being measured is not written

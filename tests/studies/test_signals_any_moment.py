"""Ctrl-C, SIGTERM and SIGHUP at any moment of a ``swirl`` command, the first second of imports included (issue 29,
item 13): one line, the conventional exit status (130, 143, 129), no traceback, the folder lock released, no
worker left, and a Ctrl-C that a library swallowed still ends the command (studies/entry.py)."""

from __future__ import annotations

import argparse
import io
import os
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pandas as pd
import pytest

from tests.helpers import assert_group_gone, terminal_signals

ROOT = Path(__file__).resolve().parents[2]
EXIT = {signal.SIGINT: 130, signal.SIGTERM: 143, signal.SIGHUP: 129}
WORDS = {signal.SIGINT: "swirl: interrupted", signal.SIGTERM: "swirl: terminated (SIGTERM)",
         signal.SIGHUP: "swirl: hung up (SIGHUP)"}


def _handlers_in_place(pid: int) -> bool:
    """Has the child installed swirl's handlers? SIGTERM and SIGHUP are caught (SigCgt) only once studies.entry
    runs; before, the interpreter's own start-up (tens of ms, no project code) has their default action. All
    three are checked: they are installed one after the other, and a loaded machine can pause in between."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    caught = int(next(line.split()[1] for line in status.splitlines() if line.startswith("SigCgt:")), 16)
    return all(caught >> (sig - 1) & 1 for sig in EXIT)


def _signal_at(sig: int, delay: float, out: Path) -> tuple[int, str, float]:
    """Start ``python -m swirl study reversal --quick --out OUT``, send ``sig`` to its process group (as a
    terminal does) ``delay`` s after the start, or as soon as the handlers are in place if that is later; return
    the exit status, stderr and the moment [s] the signal was sent."""
    # SIG_DFL: a runner started in the background hands its children SIGINT ignored (and Python keeps ignoring
    # it, as it should); this test wants the terminal's case, as tests/dem/test_compiled_signals.py does.
    start = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "swirl", "study", "reversal", "--quick", "--out", str(out)],
                            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=terminal_signals)
    try:
        time.sleep(max(0.0, start + delay - time.perf_counter()))
        while not _handlers_in_place(proc.pid) and time.perf_counter() - start < 30:
            time.sleep(0.005)
        sent = time.perf_counter() - start
        os.killpg(proc.pid, sig)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    assert_group_gone(proc.pid, f"the signalled study ({sig!r} at {sent:.2f} s)")  # the workers are gone too
    return proc.returncode, err, sent


def _check(sig: int, delay: float, out: Path) -> None:
    rc, err, sent = _signal_at(sig, delay, out)
    where = f"{signal.Signals(sig).name} at {sent:.2f} s: rc {rc}\n{err[-3000:]}"
    lines = err.splitlines()
    assert rc == EXIT[sig], where
    assert "Traceback" not in err and "Error" not in err and "Exception" not in err, where
    said = [line for line in lines if line.startswith("swirl: ")]
    assert len(said) == 1 and said[0].startswith(WORDS[sig]) and lines[-1] == said[0], where
    # Anything else is the study's own announcement, progress and notes (a kernel compiling), printed before it.
    assert all(line.startswith(("reversal", "note: ")) for line in lines[:-1]), where
    assert not (out / ".swirl.lock").exists(), where
    if (out / "runs.csv").exists():  # nothing half-written: the table reads, every row whole
        rows = pd.read_csv(out / "runs.csv")
        assert (rows["status"] == "ok").all(), where


def test_each_signal_early_and_late_gives_one_line_and_its_exit_status(tmp_path):
    """The fast variant (~6 s): each signal once, in the imports (0.05 s), the parsing (0.6 s), the study (1.2 s)."""
    tries = [(signal.SIGINT, 0.05), (signal.SIGTERM, 0.6), (signal.SIGHUP, 1.2)]
    with ThreadPoolExecutor(len(tries)) as pool:
        for got in [pool.submit(_check, sig, d, tmp_path / f"{sig}-{d}") for sig, d in tries]:
            got.result()


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP], ids=lambda s: signal.Signals(s).name)
def test_a_signal_at_any_delay_from_0_05_to_1_5_s(tmp_path, sig):
    """Every delay from the interpreter's start to the study's first runs (~17 s per signal, 3 at a time)."""
    delays = [0.05, 0.15, 0.3, 0.45, 0.6, 0.8, 1.0, 1.2, 1.5]
    with ThreadPoolExecutor(3) as pool:
        for got in [pool.submit(_check, sig, d, tmp_path / f"d{d}") for d in delays]:
            got.result()


@pytest.fixture
def sigint_default():
    """SIGINT at Python's default handler for the test: a suite started as a background job ('cmd &' in a
    script) inherits SIGINT ignored, and the command's handling rightly keeps an ignored signal ignored (as it
    does for nohup), so a Ctrl-C sent to the process itself would never arrive (seen in a looped suite run)."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)


def test_a_ctrl_c_a_library_swallowed_is_raised_at_the_next_progress_update(sigint_default):
    """llvmlite's ctypes callbacks print and drop a KeyboardInterrupt raised in them: the handler's record is
    raised again at the next progress update, so the study stops instead of running to its end with rc 0."""
    from studies import signals as entry
    from studies.progress import Progress

    bar = Progress(1.0, stream=io.StringIO())
    before = signal.getsignal(signal.SIGTERM)
    with entry.handled():
        entry.arm()
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1.0)  # the handler raises here
        except KeyboardInterrupt:  # what the library does with it
            pass
        else:
            raise AssertionError("SIGINT's handler did not raise")
        with pytest.raises(KeyboardInterrupt):
            bar.update(0.5)
    assert signal.getsignal(signal.SIGTERM) == before  # the handlers are put back after the command


def test_a_signal_inside_llvmlite_is_recorded_not_raised_into_its_ctypes_callback(sigint_default):
    """A signal while numba compiles lands in llvmlite's ctypes callbacks, where a raised exception is printed
    with a traceback and dropped (a fresh clone's CI run: 'Exception ignored on calling ctypes callback
    function' in the study's stderr): there the handler only records it, and the next checkpoint raises it."""
    from studies import signals as entry

    namespace: dict = {}
    # A frame whose code is llvmlite's, as the handler sees it inside the callback.
    exec(compile("import sys\ndef callback():\n    return sys._getframe()\n",
                 "/venv/site-packages/llvmlite/binding/executionengine.py", "exec"), namespace)
    with entry.handled():
        entry.arm()
        entry._handler(signal.SIGTERM, namespace["callback"]())  # does not raise
        with pytest.raises(entry.Terminated):
            entry.checkpoint()
    with entry.handled():  # outside llvmlite the handler raises at once, as before
        entry.arm()
        with pytest.raises(KeyboardInterrupt):
            entry._handler(signal.SIGINT, sys._getframe())


def test_a_swallowed_ctrl_c_ends_the_command_with_rc_130_and_one_line(monkeypatch, capsys, sigint_default):
    from studies import cli

    def swallows(args: argparse.Namespace) -> int:
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1.0)
        except KeyboardInterrupt:
            pass
        return 0

    parser = argparse.ArgumentParser()
    parser.set_defaults(func=swallows, command="study")
    monkeypatch.setattr(cli, "build_parser", lambda: parser)
    assert cli.main([]) == 130
    err = capsys.readouterr().err
    assert err == "swirl: interrupted; finished results are kept\n", err


def test_an_interrupted_bench_does_not_promise_finished_results(monkeypatch, capsys, sigint_default):
    """A bench writes its tables when each is measured (most only at their end): its line must not say "finished
    results are kept" as a study's does (it did, and nothing had been written)."""
    from studies import cli

    def interrupted(args: argparse.Namespace) -> int:
        raise KeyboardInterrupt

    parser = argparse.ArgumentParser()
    parser.set_defaults(func=interrupted, command="bench")
    monkeypatch.setattr(cli, "build_parser", lambda: parser)
    assert cli.main([]) == 130
    err = capsys.readouterr().err
    assert err == "swirl: interrupted; tables already written are kept, the one being measured is not written\n", err


def test_a_signal_while_importing_is_held_until_the_command_is_parsed(monkeypatch, capsys):
    """While importing a signal is only recorded (an exception raised inside numba's or pandas' import could be
    swallowed or turned into another error); it ends the command once parsed, before any work."""
    from studies import cli

    ran = []
    parser = argparse.ArgumentParser()
    parser.set_defaults(func=lambda args: ran.append(1), command="study")

    def build() -> argparse.ArgumentParser:
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(0.2)  # a handler that raised would raise here, out of the import
        return parser

    monkeypatch.setattr(cli, "build_parser", build)
    assert cli.main([]) == 143 and not ran
    assert capsys.readouterr().err == "swirl: terminated (SIGTERM); finished results are kept\n"


def test_a_signal_inside_numbas_dispatcher_is_the_interruption_not_an_error(monkeypatch, capsys):
    """A signal's exception raised while numba's dispatcher calls a compiled function comes out as
    ``SystemError: CPUDispatcher(...) returned a result with an exception set`` caused by the KeyboardInterrupt
    (CI, SIGINT at 1.5 s in the FIRE placement: rc 1 and a traceback; ~1 in 1300 Ctrl-Cs of a loop of compiled
    calls): it ends the command as the interruption it is. A SystemError of its own stays an error."""
    from studies import cli, signals

    def dispatcher_lost_it(args: argparse.Namespace) -> int:
        try:
            raise signals.Terminated
        except KeyboardInterrupt as exc:
            raise SystemError("CPUDispatcher(<function _fire_loop>) returned a result with an exception set") \
                from exc

    parser = argparse.ArgumentParser()
    parser.set_defaults(func=dispatcher_lost_it, command="study")
    monkeypatch.setattr(cli, "build_parser", lambda: parser)
    assert cli.main([]) == 143
    assert capsys.readouterr().err == "swirl: terminated (SIGTERM); finished results are kept\n"
    assert signals.interruption(SystemError("of its own")) is None
    assert signals.interruption(ValueError("x")) is None


def test_an_interrupted_pool_has_closed_its_wake_up_pipe_before_the_interruption_propagates(tmp_path):
    """The interpreter's exit hook writes to each process pool's wake-up pipe; a pool whose manager thread is
    still closing that pipe then prints "Exception ignored ... Bad file descriptor" after the one line (1 of 30
    Ctrl-Cs of a study). So an interrupted pool waits (bounded) for its manager thread: every wake-up pipe is
    closed when the KeyboardInterrupt leaves run_tasks."""
    from concurrent.futures import process

    from studies import executor

    def interrupt(task: object, rows: list) -> None:
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        executor.run_tasks([0.3, 0.3, 5.0, 5.0], _sleeps, interrupt, jobs=2)
    assert all(w._closed for w in process._threads_wakeups.values())


def _sleeps(task: float, report: object) -> list[dict]:
    time.sleep(task)
    return [{"slept": task}]

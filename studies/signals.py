"""The ``swirl`` command's signal handling: Ctrl-C (SIGINT), SIGTERM and SIGHUP at any moment
end it with one line and the conventional exit status (130, 143, 129), finished results kept, the folder lock
released.

Why a module of its own, importing only the standard library: the command's imports (numpy, pandas, numba,
llvmlite, every study) take about a second, and a signal then used to give a traceback from inside an import, rc
1, or (Ctrl-C inside llvmlite, whose ctypes callbacks swallow a KeyboardInterrupt) no effect at all. So the
handlers are installed first (by the console script, :mod:`studies.entry`), before those imports, and they
only *record* a signal until the command is parsed
(:func:`arm`): then the recorded signal is raised as an exception the command's ``main`` turns into its one
line. Armed, a handler raises at once (the study's ``finally`` blocks release the lock, workers are stopped).
A signal that was raised but never reached ``main`` (swallowed by a library) is raised again at the next
:func:`checkpoint` (every progress update) or when the command ends.

Only the interpreter's own start-up (tens of ms, before this module runs) is not covered: there SIGTERM and
SIGHUP kill the process by their default action, before anything is written.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading

# Not typing (10 ms of a loaded machine's start-up, before the handlers are in place): names for annotations only.
TYPE_CHECKING = False
if TYPE_CHECKING:
    from collections.abc import Iterator
    from typing import Any

#: The signals handled, with the exit status of a command they end (128 + signal number, as a shell reports).
EXIT_STATUS = {signal.SIGINT: 130, signal.SIGTERM: 143}
if hasattr(signal, "SIGHUP"):  # not on Windows
    EXIT_STATUS[signal.SIGHUP] = 129


class Interrupted(KeyboardInterrupt):
    """Ctrl-C (SIGINT). A subclass rather than KeyboardInterrupt itself, so ``except KeyboardInterrupt`` still
    catches it: CPython (3.8 to 3.12, ``run_eval_code_obj``) marks an *exact* KeyboardInterrupt that leaves a
    string ``exec``/``eval`` as unhandled even when a caller catches it, and ``python -m`` then ends by killing
    itself with SIGINT (exit status -2) after the command's one line. String execs run at import and compile time
    (dataclasses, namedtuple, numba's generated code), so a Ctrl-C there (about 1 in 100 in a study's first
    seconds) gave -2 instead of 130 (tests/studies/test_signals_string_exec.py)."""

    signum = signal.SIGINT
    how = "interrupted"


class Terminated(KeyboardInterrupt):
    """SIGTERM, handled like Ctrl-C (finished rows are kept, running work is stopped, workers end)."""

    signum = signal.SIGTERM
    how = "terminated (SIGTERM)"


class HungUp(Terminated):
    """SIGHUP (the terminal closed, or ``kill -HUP``), handled like SIGTERM."""

    signum = getattr(signal, "SIGHUP", signal.SIGTERM)
    how = "hung up (SIGHUP)"


#: The exception each handled signal raises (each a KeyboardInterrupt: see :class:`Interrupted`).
EXCEPTIONS: dict[int, type[KeyboardInterrupt]] = {signal.SIGINT: Interrupted, signal.SIGTERM: Terminated}
if hasattr(signal, "SIGHUP"):
    EXCEPTIONS[signal.SIGHUP] = HungUp

# The state of this process's handling: the signals received (in order), whether a handler may raise now,
# whether one has raised (an exception on its way to main), and whether main is already stopping.
_received: list[int] = []
_state = {"armed": False, "raised": False, "stopping": False, "installed": False}


def _in_callback(frame: Any) -> bool:
    """Whether the signal interrupted llvmlite's code (numba compiling): its object-cache hooks are ctypes
    callbacks, where an exception cannot propagate: Python prints "Exception ignored on calling ctypes callback
    function" with a traceback and drops it (seen in a fresh clone, whose kernels compile during a study)."""
    while frame is not None:
        if "llvmlite" in frame.f_code.co_filename:
            return True
        frame = frame.f_back
    return False


def _handler(signum: int, frame: Any) -> None:
    _received.append(signum)
    if _in_callback(frame):  # recorded only: checkpoint() raises it at the next progress update or at the end
        return
    if _state["armed"] and not _state["raised"] and not _state["stopping"]:
        # Raised once: a second Ctrl-C must not break the clean-up the first one started (lock release,
        # stopping workers); it is recorded, and checkpoint() raises it if the first was swallowed.
        _state["raised"] = True
        raise EXCEPTIONS[signum]


def exit_status(exc: BaseException) -> int:
    """The exit status for an interruption ``exc`` (a KeyboardInterrupt or one of its subclasses here)."""
    return 143 if isinstance(exc, Terminated) and not isinstance(exc, HungUp) else \
        EXIT_STATUS.get(getattr(exc, "signum", signal.SIGINT), 130)


def interruption(exc: BaseException) -> KeyboardInterrupt | None:
    """The interruption ``exc`` is or carries, else None. A signal's exception raised while numba's dispatcher
    is calling a compiled function comes out as ``SystemError: CPUDispatcher(...) returned a result with an
    exception set``, caused by the KeyboardInterrupt (1 in ~1300 Ctrl-Cs of a loop of compiled calls): that is
    the interruption, not an error of the command."""
    seen: set[int] = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return exc
        if not isinstance(exc, SystemError):
            return None
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__  # type: ignore[assignment]
    return None


def describe(exc: BaseException) -> str:
    """The start of the one line: "interrupted", "terminated (SIGTERM)" or "hung up (SIGHUP)"."""
    return getattr(exc, "how", "interrupted")


def pending() -> KeyboardInterrupt | None:
    """The exception for the first signal received, if one was (the one the command ends with)."""
    return EXCEPTIONS[_received[0]]() if _received else None


@contextlib.contextmanager
def handled() -> Iterator[None]:
    """Install the recording handlers for the ``with`` block (main thread only; nested blocks keep the outer
    one's). A signal the process ignores (``nohup`` ignores SIGHUP, a background job SIGINT) stays ignored."""
    if _state["installed"] or threading.current_thread() is not threading.main_thread():
        yield
        return
    _received.clear()
    _state.update(armed=False, raised=False, stopping=False, installed=True)
    previous = {}
    for sig in EXIT_STATUS:
        if signal.getsignal(sig) != signal.SIG_IGN:
            previous[sig] = signal.signal(sig, _handler)
    hook = sys.unraisablehook
    sys.unraisablehook = _quiet_unraisable(hook)
    try:
        yield
    finally:
        _state["stopping"] = True  # from here a signal is only recorded: the exit status is being decided
        for sig, old in previous.items():
            signal.signal(sig, old)
        sys.unraisablehook = hook
        _state["installed"] = False


def _quiet_unraisable(hook: Any) -> Any:
    """``sys.unraisablehook`` without the traceback of a signal's own exception raised where it cannot propagate
    (a finalizer, pymunk's ffi.gc callbacks): the signal is recorded and :func:`checkpoint` raises it, so the
    command still ends with its one line and no traceback; any other unraisable exception is reported by ``hook``."""
    def quiet(args: Any) -> None:
        if not (isinstance(args.exc_type, type) and issubclass(args.exc_type, tuple(EXCEPTIONS.values()))):
            hook(args)
    return quiet


def arm() -> None:
    """From now on a signal raises at once; one received before (while importing, parsing) is raised now."""
    if not _state["installed"]:
        return
    _state["armed"] = True
    checkpoint()


def stopping() -> None:
    """The command is ending on an interruption: further signals are recorded only (the one line is printed,
    the exit status is fixed)."""
    _state["stopping"] = True


def checkpoint() -> None:
    """Raise the interruption of a signal that was received but whose exception never reached the command's
    main (a library swallowed it). Called where work goes on: every progress update, the end of a command."""
    if _received and _state["armed"] and not _state["stopping"]:
        _state["raised"] = True
        raise EXCEPTIONS[_received[0]]


def say(line: str) -> None:
    """Print ``line`` on stderr, ignoring a closed one (after SIGHUP the terminal may be gone)."""
    with contextlib.suppress(OSError, ValueError):
        print(line, file=sys.stderr, flush=True)


#: The signals :func:`signals_deferred` holds.
DEFERRED = (signal.SIGINT, signal.SIGTERM, *((signal.SIGHUP,) if hasattr(signal, "SIGHUP") else ()))


@contextlib.contextmanager
def signals_deferred() -> Iterator[None]:
    """Hold Ctrl-C, SIGTERM and SIGHUP for the ``with`` block (a result row and its bookkeeping are recorded
    whole), then act on them as their previous handlers would. Outside the main thread, a no-op."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[tuple[int, Any]] = []
    previous = {sig: signal.signal(sig, lambda signum, frame: caught.append((signum, frame)))
                for sig in DEFERRED}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        for signum, frame in caught[:1]:
            handler = previous[signum]
            if callable(handler):
                handler(signum, frame)
            elif handler == signal.SIG_DFL:
                os.kill(os.getpid(), signum)

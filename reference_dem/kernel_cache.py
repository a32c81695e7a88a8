"""What a numba kernel's disk cache depends on, where numba keeps it, and its torn files. No numba import.

numba caches a function by its file's content, its bytecode and the CPU (its "magic tuple"), and by nothing
else: not by the ``njit`` options, not by the ``NUMBA_*`` environment (``NUMBA_BOUNDSCHECK``,
``NUMBA_OPT``, ...) nor by the llvmlite or NumPy it compiled against, not by the module globals it froze as
constants. A kernel compiled under one of those and loaded under another is a silent wrong (or unsafe) run, so
the soft engine's generated modules' file names (``reference_dem.dem.compiled.build``, ``.floor_build``) carry a
hash of all of it: :func:`toolchain` (versions, CPU, environment) and :func:`code_text` (a law's source with the
globals, closure cells and defaults it reads). numba also crashes on a torn index or data file, for good (the next
runs load it again): :func:`drop_torn` removes such files so that numba compiles afresh.

The engine-neutral core's kernels (:mod:`.cells`, :mod:`.relax`, :mod:`.clear`) and the benchmarks' are functions
of ordinary module files: :func:`njit_cached` compiles them with both rules (torn files removed, no disk cache
under a code-changing ``NUMBA_*`` setting). Here, in the core, because the impulse engines use those kernels and
never import the soft engine.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import os
import pickle
import platform
import sys
import types
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

#: Distributions whose version changes the machine code numba writes (NumPy: numba's typing and array code
#: follow its version; the Intel runtimes: numba's SVML math).
DISTRIBUTIONS = ("numba", "llvmlite", "numpy", "icc_rt", "intel-cmplr-lib-rt")
#: ``NUMBA_*`` variables that do not change the compiled code (where the cache lies, threads of parallel code
#: that none of the kernels is, messages and colours). Any other one set is part of the key: an unknown one costs a
#: compile at worst, a missing one a kernel built under other options.
HARMLESS_ENV = frozenset({
    "NUMBA_CACHE_DIR", "NUMBA_NUM_THREADS", "NUMBA_THREADING_LAYER", "NUMBA_DISABLE_PERFORMANCE_WARNINGS",
    "NUMBA_WARNINGS", "NUMBA_COLOR_SCHEME", "NUMBA_HIGHLIGHT_DUMPS", "NUMBA_DEBUG_CACHE", "NUMBA_FULL_TRACEBACKS",
    "NUMBA_SHOW_HELP", "NUMBA_DISABLE_ERROR_MESSAGE_HIGHLIGHTING", "NUMBA_CAPTURED_ERRORS"})
#: numba's configuration file, read from the working folder (its keys are NUMBA_ variables without the prefix).
CONFIG_FILE = ".numba_config.yaml"


def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "-"


def codegen_env() -> dict[str, str]:
    """The ``NUMBA_*`` settings numba reads (environment over its configuration file) that may change compiled code."""
    env = {}
    try:
        env["file:" + CONFIG_FILE] = Path(CONFIG_FILE).read_text(errors="replace")
    except OSError:
        pass
    env.update((k, v) for k, v in os.environ.items()
               if k.startswith("NUMBA_") and k not in HARMLESS_ENV and not k.startswith("NUMBA_CUDA"))
    return env


def cpu() -> str:
    """The machine and, on Linux, the CPU's model and feature flags (numba compiles for the host CPU)."""
    fields = {}
    try:
        for line in Path("/proc/cpuinfo").read_text(errors="replace").splitlines():
            key, _, value = line.partition(":")
            key = key.strip()
            if key in ("model name", "flags", "Features", "CPU implementer", "CPU part") and key not in fields:
                fields[key] = value.strip()
    except OSError:
        fields["processor"] = platform.processor()
    return platform.machine() + "|" + "|".join(f"{k}={v}" for k, v in sorted(fields.items()))


def toolchain() -> str:
    """Everything outside the source that changes a kernel's machine code: the compiler's and NumPy's versions,
    Python's, the CPU and the ``NUMBA_*`` settings (:func:`codegen_env`)."""
    env = codegen_env()
    return "\n".join([*(f"{d}={_version(d)}" for d in DISTRIBUTIONS), sys.implementation.cache_tag, cpu(),
                      *(f"{k}={env[k]}" for k in sorted(env))])


def shared_cache() -> bool:
    """Whether the shared kernels (:mod:`.pairs`, :mod:`.kernels`, ordinary modules cached by numba by file) may use
    numba's disk cache: not under a ``NUMBA_*`` setting that changes code, which numba's cache would ignore."""
    return not codegen_env()


def _value_text(value: Any, seen: set[int]) -> str | None:
    """A stable text of a value a law's code reads (numba freezes globals as constants), or None if it has none."""
    if isinstance(value, types.ModuleType):
        return f"module {value.__name__}"  # its code is a library's, versioned (numpy) or the interpreter's
    py = getattr(value, "py_func", None)  # a numba dispatcher
    if isinstance(py, types.FunctionType) or isinstance(value, types.FunctionType):
        return code_text(py if py is not None else value, seen)
    if value is None or isinstance(value, (bool, int, float, complex, str, bytes)):
        return repr(value)
    if isinstance(value, tuple):
        items = [_value_text(v, seen) for v in value]
        return None if None in items else "(" + ",".join(items) + ")"
    if isinstance(value, type):
        return f"type {value.__module__}.{value.__qualname__}"
    if hasattr(value, "tobytes") and hasattr(value, "dtype"):  # a NumPy array or scalar
        return f"array {value.dtype} {getattr(value, 'shape', ())} {hashlib.sha256(value.tobytes()).hexdigest()}"
    text = repr(value)
    return None if " at 0x" in text else f"{type(value).__qualname__} {text}"


def _names(code: types.CodeType) -> set[str]:
    names = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names |= _names(const)
    return names


def code_text(fn: Any, seen: set[int] | None = None) -> str | None:
    """``fn``'s source with the values of the globals its code names, its closure cells and its defaults, the
    functions among them followed the same way: all numba compiles into it; None if some part has no source or
    no stable text (then the kernel is not cached on disk)."""
    import inspect

    seen = set() if seen is None else seen
    if id(fn) in seen:
        return f"<recursive {fn.__qualname__}>"
    seen.add(id(fn))
    try:
        parts = [inspect.getsource(fn)]
    except (OSError, TypeError):
        return None
    scope = getattr(fn, "__globals__", {})
    values = [(name, scope[name]) for name in sorted(_names(fn.__code__)) if name in scope]
    try:
        values += [(f"cell {name}", cell.cell_contents)
                   for name, cell in zip(fn.__code__.co_freevars, fn.__closure__ or (), strict=True)]
    except ValueError:  # an empty cell: nothing stable to say
        return None
    values += [("defaults", fn.__defaults__), ("kwdefaults", tuple(sorted((fn.__kwdefaults__ or {}).items())))]
    for name, value in values:
        text = _value_text(value, seen)
        if text is None:
            return None
        parts.append(f"{name} = {text}")
    return "\n".join(parts)


def index_folder(path: Path) -> Path:
    """Where numba keeps the cache of functions defined in the file ``path``: the ``__pycache__`` beside it, or
    under ``$NUMBA_CACHE_DIR`` when that is set (numba's UserProvidedCacheLocator: the folder's name and the
    SHA-1 of its path)."""
    custom = os.environ.get("NUMBA_CACHE_DIR")
    if not custom:
        return path.parent / "__pycache__"
    parent = os.path.dirname(os.path.abspath(path))
    return Path(custom) / f"{os.path.split(parent)[-1]}_{hashlib.sha1(parent.encode()).hexdigest()}"


def indexed(path: Path, names: Iterable[str]) -> bool:
    """Whether numba's index files of every function ``names`` of the module file ``path`` exist where numba will
    look for them (one index per function; a run's helpers are compiled into the functions it calls)."""
    folder, tag = index_folder(path), f"py{sys.version_info.major}{sys.version_info.minor}"
    return all(any(folder.glob(f"{path.stem}.{name}-*.{tag}.nbi")) for name in names)


def _whole(data: bytes) -> bool:
    """Whether ``data`` is one complete pickle and nothing else: its opcodes are parsed, never run (unpickling
    numba's records would import the modules they name, which a check before the module exists must not do)."""
    import pickletools

    try:
        end = max((pos for _, _, pos in pickletools.genops(data)), default=-1)
    except Exception:  # noqa: BLE001 - a truncated or garbled stream: whatever the parser raises
        return False
    return end == len(data) - 1  # the STOP opcode is the last byte


def drop_torn(path: Path, folder: Path | None = None) -> list[Path]:
    """Remove numba's cache files of the module file ``path`` that numba could not read -- a torn (cut short) or
    garbled index or data file: numba raises on it at every later run, it never recompiles -- and return them.
    numba writes them by renaming a whole temporary file, so this is a copy cut short, a disk fault, an older
    tool's file; a whole one is kept (its pickles are parsed, not loaded: nothing is imported). ``folder``: where
    numba keeps them, if known (a dispatcher's own cache folder); else :func:`index_folder`."""
    folder, removed = (index_folder(path) if folder is None else folder), []
    try:
        names = [n for n in os.listdir(folder) if n.startswith(f"{path.stem}.")]  # one listing: a big folder
    except OSError:
        return removed
    for index in sorted(folder / n for n in names if n.endswith(".nbi")):
        prefix = index.name[:-len("nbi")]
        data_files = sorted(folder / n for n in names if n.startswith(prefix) and n.endswith(".nbc"))
        try:
            with open(index, "rb") as f:
                pickle.load(f)  # numba's version, a str: numba skips (and replaces) another version's index
                rest = f.read()
            whole = _whole(rest) and all(_whole(d.read_bytes()) for d in data_files)
        except FileNotFoundError:
            continue  # replaced meanwhile by another process: its files are whole (numba writes by renaming)
        except Exception:  # noqa: BLE001 - the version pickle itself is torn
            whole = False
        if not whole:
            for file in (index, *data_files):
                try:
                    file.unlink()
                    removed.append(file)
                except FileNotFoundError:
                    pass
    return removed


#: The (module file, cache folder) pairs :func:`njit_cached` has checked in this process.
_CHECKED: set[tuple[str, str | None]] = set()


def njit_cached(numba: types.ModuleType, **options: Any) -> Callable[[Callable[..., Any]], Any]:
    """The decorator ``numba.njit(cache=..., **options)`` for a function of an ordinary module file (which numba
    caches by that file, blind to the ``NUMBA_*`` settings): cached on disk unless a code-changing ``NUMBA_*``
    setting is set (:func:`shared_cache`: numba would load the default build under it, or leave its own build for
    later default runs), and numba's unreadable cache files of that file removed (:func:`drop_torn`) before the
    function's first call reads them -- where that dispatcher looks, whichever of numba's locators found the folder
    (beside the file, ``$NUMBA_CACHE_DIR``, the user-wide cache of a read-only install). ``numba`` is the module,
    passed in: this module never imports it."""
    cache = shared_cache()

    def compile_cached(fn: Callable[..., Any]) -> Any:
        import inspect

        dispatcher = numba.njit(cache=cache, **options)(fn)
        if cache:  # numba's FunctionCache found its folder when the dispatcher was made; it reads at the first call
            found = getattr(getattr(dispatcher, "_cache", None), "_cache_path", None)
            key = (inspect.getfile(fn), found)
            if key not in _CHECKED:  # once per file and process (~10 ms a file): numba writes whole files only
                _CHECKED.add(key)
                drop_torn(Path(key[0]), Path(found) if found else None)
        return dispatcher

    return compile_cached

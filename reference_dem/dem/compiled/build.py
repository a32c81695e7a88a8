"""The compiled row loop of one (normal law, tangential law) pair, built from the laws themselves. CGS.

HOOMD-blue's evaluator pattern on numba: :mod:`.rowloop` is the one loop over contact rows (pairs, then one
wall row per disk) and the Verlet driver around it, written once; what a law contributes is its
**pointwise function** (``law.pointwise``, plain float arithmetic, the same function the numpy path lifts
over arrays) and its declared coefficient names (``law.params``, the layout of the coefficient array). For a
pair of law instances :func:`kernels_for` writes a module made of the loop's text with two small evaluators
generated from the pointwise functions' *signatures*:

* each argument is looked up by name: a kernel input (normal law: ``xi`` overlap [cm], ``vn`` [cm/s];
  tangential law: also ``vt`` v_rel [cm/s], ``fn`` F_N [dyn], ``disp`` the contact point's tangential
  displacement since the last accepted step [cm], ``touch`` 1.0 if the row touched then), one of the law's
  ``state_names`` (its per-row state, committed at the last accepted step), or one of its ``params``
  (read from the coefficient array at the index the law's own ``params`` order gives, once per system and
  kind into a tuple: ``normal_coef`` / ``tangential_coef``) -- so there is no second parameter order to
  keep in sync, no law code and no fixed parameter count;
* a stateful law returns ``(F_T, *new_state)``, stored when the evaluation is the accepted step's.

A law registered in ``laws.NORMAL_LAWS`` / ``laws.TANGENTIAL_LAWS`` therefore runs compiled with no edit
here (tests/dem/test_compiled_laws.py registers a toy law). The module is compiled once per law pair and
process (kept in :data:`_BUILT`) and cached on disk by numba: its file name carries a hash of the loop's,
the shared kernels' and both pointwise functions' source, so a change to any of them compiles afresh
(numba itself only checks the file that defines a function). The files go to ``$SWIRL_KERNEL_CACHE``, else
``$XDG_CACHE_HOME/swirl/kernels`` (default ``~/.cache``), else a temporary folder.
"""

from __future__ import annotations

import hashlib
import importlib.util
import inspect
import os
import sys
import tempfile
from pathlib import Path
from types import ModuleType
from typing import Any

HERE = Path(__file__).resolve().parent
#: Kernel inputs a pointwise function may ask for by name, with the evaluator's expression for each.
NORMAL_INPUTS = {"xi": "xi", "vn": "vn"}
TANGENTIAL_INPUTS = {"vt": "vt", "disp": "disp", "fn": "fn", "xi": "xi", "vn": "vn"}
START, END = "# ---- laws (replaced per law pair by build.py) ----\n", "# ---- end laws ----\n"

_BUILT: dict[tuple, ModuleType] = {}


def law_layout(law: Any) -> dict[str, Any]:
    """What the kernel needs of a law instance: its pointwise function, ``params``, ``state_names``, and
    whether it wants ``disp``; raises TypeError naming the law if its pointwise signature does not fit."""
    fn = getattr(law, "pointwise", None)
    if fn is None:
        raise TypeError(f"law {law.name!r} has no pointwise function, so it cannot run compiled")
    params = tuple(law.params)
    state = tuple(getattr(law, "state_names", ())) if law.stateful else ()
    names = list(inspect.signature(fn).parameters)
    return {"fn": fn, "params": params, "state": state, "names": names, "disp": "disp" in names}


def _coef_tuple(array: str, params: tuple[str, ...]) -> str:
    """The expression of a row's coefficient tuple (the law's ``params`` order; loaded once per system)."""
    items = [f"{array}[k, {p}, i]" for p in range(len(params))]
    return f"({items[0]},)" if len(items) == 1 else f"({', '.join(items)})"


def _arguments(law: Any, layout: dict[str, Any], inputs: dict[str, str]) -> str:
    params, state = layout["params"], layout["state"]
    args = []
    for name in layout["names"]:
        if name in inputs:
            args.append(inputs[name])
        elif name in state:
            args.append(f"st[r, {state.index(name)}]")
        elif name == "touch" and law.stateful:
            args.append(f"st[r, {len(state)}]")
        elif name in params:
            args.append(f"c[{params.index(name)}]")
        else:
            raise TypeError(
                f"law {law.name!r}: its pointwise function {layout['fn'].__name__}() takes {name!r}, which is "
                f"neither a kernel input ({', '.join(inputs)}{', touch' if law.stateful else ''}), one of its "
                f"state_names {state} nor one of its params {params}")
    unused = [p for p in params if p not in layout["names"]]
    if unused:
        raise TypeError(f"law {law.name!r}: params {unused} are not arguments of {layout['fn'].__name__}()")
    return ", ".join(args)


def law_block(normal: Any, tangential: Any) -> str:
    """The evaluators of a law pair, as Python source replacing :mod:`.rowloop`'s stubs."""
    n, t = law_layout(normal), law_layout(tangential)
    state = t["state"]
    lines = [
        START.rstrip("\n"),
        f"NEEDS_DISP = {t['disp']}",
        f"STATEFUL = {bool(tangential.stateful)}",
        "jit = _JIT",
        "inline = _INLINE",
        "NORMAL = _LAW_JIT(_NORMAL_PY)",
        "TANGENTIAL = _LAW_JIT(_TANGENTIAL_PY)",
        "",
        "",
        "@_INLINE",
        "def normal_coef(cn, k, i):",
        f"    return {_coef_tuple('cn', n['params'])}",
        "",
        "",
        "@_INLINE",
        "def normal_row(xi, vn, c):",
        f"    return NORMAL({_arguments(normal, n, NORMAL_INPUTS)})",
        "",
        "",
        "@_INLINE",
        "def tangential_coef(ct, k, i):",
        f"    return {_coef_tuple('ct', t['params'])}",
        "",
        "",
        "@_INLINE",
        "def tangential_row(vt, disp, fn, xi, vn, st, r, c, write):",
    ]
    call = f"TANGENTIAL({_arguments(tangential, t, TANGENTIAL_INPUTS)})"
    if tangential.stateful:
        new = [f"s{j}" for j in range(len(state))]
        lines += [f"    ft, {', '.join(new)} = {call}" if new else f"    ft = {call}",
                  "    if write:"]
        lines += [f"        st[r, {j}] = s{j}" for j in range(len(state))]
        lines += [f"        st[r, {len(state)}] = 1.0", "    return ft"]
    else:
        lines += [f"    return {call}"]
    return "\n".join(lines) + "\n" + END


def _source(fn: Any) -> str | None:
    try:
        return inspect.getsource(fn)
    except (OSError, TypeError):
        return None


def cache_dir() -> Path:
    """Where the generated modules (and numba's cache of them) live; created if needed."""
    env = os.environ.get("SWIRL_KERNEL_CACHE")
    base = Path(env) if env else Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "swirl" / "kernels"
    for folder in (base, Path(tempfile.gettempdir()) / f"swirl-kernels-{os.getuid() if hasattr(os, 'getuid') else 0}"):
        try:
            folder.mkdir(parents=True, exist_ok=True)
            if os.access(folder, os.W_OK):
                return folder
        except OSError:
            continue
    raise OSError("no writable folder for the compiled kernels; set SWIRL_KERNEL_CACHE")


def load_generated(text: str, name: str, stem: str, namespace: dict[str, Any]) -> ModuleType:
    """Module ``name`` executed from ``text``, written as ``cache_dir()/<stem>.py`` (numba caches a function by
    its file: an unchanged text is not rewritten) with ``namespace`` (its jit decorators, its laws) set first."""
    path = cache_dir() / f"{stem}.py"
    if not path.exists() or path.read_text() != text:
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(text)
        os.replace(tmp, path)  # atomic: concurrent processes write the same text
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    mod.__dict__.update(namespace)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def kernels_for(normal: Any, tangential: Any) -> ModuleType:
    """The compiled row loop (``accel``, ``run_verlet``, ``repeat_accel``) of two law instances."""
    key = (normal.pointwise, tangential.pointwise, normal.name, tangential.name, tuple(normal.params),
           tuple(tangential.params), bool(tangential.stateful), tuple(getattr(tangential, "state_names", ())))
    mod = _BUILT.get(key)
    if mod is not None:
        return mod
    text, stem, cacheable = _module_text(normal, tangential)
    import numba  # here, not at import: is_cached() and cache_dir() do not need it (the first-use note)

    from . import rowloop  # noqa: F401 - the template, read as text: imported so that the physics fingerprint
    # (studies/physics.py follows import statements) covers the kernel's code; it did not, so a changed row loop
    # left the soft engine's fingerprint as it was

    # error_model="numpy": a division by zero gives inf/nan as in numpy (the laws' numpy path).
    mod = load_generated(text, f"swirl_kernel_{stem}", stem, {
        "_NORMAL_PY": normal.pointwise, "_TANGENTIAL_PY": tangential.pointwise,
        "_JIT": numba.njit(cache=cacheable, error_model="numpy"),
        "_LAW_JIT": numba.njit(error_model="numpy", inline="always"),
        "_INLINE": numba.njit(cache=cacheable, error_model="numpy", inline="always")})
    _BUILT[key] = mod
    return mod


def is_cached(normal: Any, tangential: Any) -> bool:
    """Whether numba's disk cache holds the compiled driver of this law pair (so its first run starts at once;
    else the first call compiles it, ~25 s on a 2-core machine). Compiles nothing."""
    if any(key[:2] == (normal.pointwise, tangential.pointwise) for key in _BUILT):
        return True
    _, stem, cacheable = _module_text(normal, tangential)
    # numba's index of a function cached from a file lies in the __pycache__ beside it (one per function).
    tag = f"py{sys.version_info.major}{sys.version_info.minor}"
    return cacheable and any((cache_dir() / "__pycache__").glob(f"{stem}.run_verlet-*.{tag}.nbi"))


def _numba_version() -> str:
    """numba's version, from its distribution's metadata without importing it (the same string as
    ``numba.__version__`` for an installed release)."""
    import importlib.metadata

    return importlib.metadata.version("numba")


def _module_text(normal: Any, tangential: Any) -> tuple[str, str, bool]:
    """The generated module of a law pair: its text, its file stem (the hash of every source it depends on)
    and whether numba may cache it on disk (both pointwise functions have a source)."""
    template = (HERE / "rowloop.py").read_text()
    a, b = template.index(START), template.index(END) + len(END)
    text = (f"# Generated by reference_dem/dem/compiled/build.py for the laws {normal.name!r} "
            f"({normal.pointwise.__name__}) and {tangential.name!r} ({tangential.pointwise.__name__}); do not edit.\n"
            + template[:a] + law_block(normal, tangential) + template[b:])
    sources = [_source(normal.pointwise), _source(tangential.pointwise)]
    cacheable = all(s is not None for s in sources)
    digest = hashlib.sha256("\0".join([text, *(s or "" for s in sources), _numba_version(),
                                       *((HERE / f).read_text() for f in ("kernels.py", "pairs.py"))]).encode())
    stem = f"rowloop_{normal.pointwise.__name__}_{tangential.pointwise.__name__}_{digest.hexdigest()[:16]}"
    return text, stem, cacheable

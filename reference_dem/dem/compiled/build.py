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
here (tests/dem/test_compiled_laws.py registers a toy law). The module is compiled once per law pair, friction
(``FRIC``: whether the run integrates spins, a compile-time constant of the row loop) and process (kept in
:data:`_BUILT`) and cached on disk by numba: its file name carries a hash of the loop's,
the shared kernels' and both pointwise functions' source (with the globals they read), the ``njit`` options
(:data:`JIT`) and the toolchain (:func:`.kernel_cache.toolchain`: versions, CPU, ``NUMBA_*`` settings), so a
change to any of them compiles afresh (numba itself only checks the file that defines a function, its bytecode
and the CPU). The files go to ``$SWIRL_KERNEL_CACHE``, else ``$XDG_CACHE_HOME/swirl/kernels`` (default
``~/.cache``), else a temporary folder.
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

from ... import kernel_cache

HERE = Path(__file__).resolve().parent
#: Kernel inputs a pointwise function may ask for by name, with the evaluator's expression for each.
NORMAL_INPUTS = {"xi": "xi", "vn": "vn"}
TANGENTIAL_INPUTS = {"vt": "vt", "disp": "disp", "fn": "fn", "xi": "xi", "vn": "vn"}
START, END = "# ---- laws (replaced per law pair by build.py) ----\n", "# ---- end laws ----\n"

_BUILT: dict[tuple, ModuleType] = {}
#: The ``numba.njit`` options of the generated module's functions (``kernel``: the drivers; ``inline``: the
#: helpers inlined into them; ``law``: the laws' pointwise functions, compiled into their callers). Part of the
#: file name's hash: numba's cache does not key on them. error_model="numpy": a division by zero gives inf/nan
#: as in numpy (the laws' numpy path).
JIT = {"kernel": {"error_model": "numpy"}, "inline": {"error_model": "numpy", "inline": "always"},
       "law": {"error_model": "numpy", "inline": "always"}}
#: The generated functions a planar run calls (:mod:`.engine`: a trial ``accel``, then ``run_verlet``).
KERNELS = ("accel", "run_verlet")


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


def law_block(normal: Any, tangential: Any, friction: bool = True) -> str:
    """The evaluators of a law pair, as Python source replacing :mod:`.rowloop`'s stubs; ``friction``: the run
    integrates spins (its state is (M, 3))."""
    n, t = law_layout(normal), law_layout(tangential)
    state = t["state"]
    lines = [
        START.rstrip("\n"),
        f"NEEDS_DISP = {t['disp']}",
        f"STATEFUL = {bool(tangential.stateful)}",
        f"FRIC = {bool(friction)}",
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
    its file) with ``namespace`` (its jit decorators, its laws) set first. The file is replaced whole (a temporary
    file renamed) unless it holds ``text`` already, whatever else it holds (a torn or garbled file is rewritten),
    and numba's unreadable cache files of it and of the shared kernels are removed (:func:`.kernel_cache.drop_torn`)
    so that they compile afresh. OSError naming the file if it cannot be written (nothing is left half-written)."""
    path = cache_dir() / f"{stem}.py"
    data = text.encode()
    try:
        same = path.read_bytes() == data  # bytes: a garbled file is not text (it raised UnicodeDecodeError)
    except OSError:
        same = False
    if not same:
        tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
        try:
            tmp.write_bytes(data)
            os.replace(tmp, path)  # atomic: concurrent processes write the same text
        except OSError as exc:
            tmp.unlink(missing_ok=True)
            raise OSError(exc.errno, f"cannot write the compiled kernel module {path}: {exc.strerror}") from exc
    kernel_cache.drop_torn(path)
    if kernel_cache.shared_cache():  # the shared kernels' caches, which the same run reads (beside them, or under
        for shared in ("kernels.py", "pairs.py"):  # $NUMBA_CACHE_DIR; numba's other locators are not looked in)
            kernel_cache.drop_torn(HERE / shared)
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    mod.__dict__.update(namespace)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def kernels_for(normal: Any, tangential: Any, friction: bool = True) -> ModuleType:
    """The compiled row loop (``accel``, ``run_verlet``, ``repeat_accel``) of two law instances, for a run that
    integrates spins (``friction``: state (M, 3)) or one that does not ((M, 2)); one module each."""
    key = (normal.pointwise, tangential.pointwise, normal.name, tangential.name, tuple(normal.params),
           tuple(tangential.params), bool(tangential.stateful), tuple(getattr(tangential, "state_names", ())),
           bool(friction))
    mod = _BUILT.get(key)
    if mod is not None:
        return mod
    text, stem, cacheable = _module_text(normal, tangential, friction)
    import numba  # here, not at import: is_cached() and cache_dir() do not need it (the first-use note)

    from . import rowloop  # noqa: F401 - the template, read as text: imported so that the physics fingerprint
    # (studies/physics.py follows import statements) covers the kernel's code; it did not, so a changed row loop
    # left the soft engine's fingerprint as it was

    mod = load_generated(text, f"swirl_kernel_{stem}", stem, {
        "_NORMAL_PY": normal.pointwise, "_TANGENTIAL_PY": tangential.pointwise,
        "_JIT": numba.njit(cache=cacheable, **JIT["kernel"]), "_LAW_JIT": numba.njit(**JIT["law"]),
        "_INLINE": numba.njit(cache=cacheable, **JIT["inline"])})
    _BUILT[key] = mod
    return mod


def is_cached(normal: Any, tangential: Any, friction: bool = True) -> bool:
    """Whether numba's disk cache holds the compiled kernels a run of this law pair (with or without friction)
    calls (so its first run starts at once; else the first call compiles them, ~25 s on a 2-core machine), where
    numba looks for them (beside the module, or under ``$NUMBA_CACHE_DIR``). Compiles nothing, imports no numba."""
    if any(key[:2] == (normal.pointwise, tangential.pointwise) and key[-1] == bool(friction) for key in _BUILT):
        return True
    _, stem, cacheable = _module_text(normal, tangential, friction)
    return cacheable and kernel_cache.indexed(cache_dir() / f"{stem}.py", KERNELS)


def key_text(sources: list[str | None], options: dict[str, Any]) -> str:
    """The part of a generated module's hash besides its own text: the laws' code (:func:`.kernel_cache.code_text`),
    the ``njit`` options, the toolchain and the shared kernels' source (compiled into every kernel; numba itself
    only checks the file that defines a function)."""
    import json

    return "\0".join([*(s or "" for s in sources), json.dumps(options, sort_keys=True), kernel_cache.toolchain(),
                      *((HERE / f).read_text() for f in ("kernels.py", "pairs.py"))])


def _module_text(normal: Any, tangential: Any, friction: bool = True) -> tuple[str, str, bool]:
    """The generated module of a law pair (with or without friction): its text, its file stem (the hash of
    everything its machine code depends on) and whether numba may cache it on disk (both pointwise functions have
    a stable source)."""
    template = (HERE / "rowloop.py").read_text()
    a, b = template.index(START), template.index(END) + len(END)
    text = (f"# Generated by reference_dem/dem/compiled/build.py for the laws {normal.name!r} "
            f"({normal.pointwise.__name__}) and {tangential.name!r} ({tangential.pointwise.__name__}); do not edit.\n"
            + template[:a] + law_block(normal, tangential, friction) + template[b:])
    sources = [kernel_cache.code_text(normal.pointwise), kernel_cache.code_text(tangential.pointwise)]
    cacheable = all(s is not None for s in sources)
    digest = hashlib.sha256((text + "\0" + key_text(sources, JIT)).encode())
    stem = f"rowloop_{normal.pointwise.__name__}_{tangential.pointwise.__name__}_{digest.hexdigest()[:16]}"
    return text, stem, cacheable

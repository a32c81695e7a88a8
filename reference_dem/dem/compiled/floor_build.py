"""The compiled floor's kernels per law set, as generated modules that numba caches on disk. CGS units.

:mod:`.floor` is written once as a template; a law set is the normal law's and the tangential law's pointwise
functions and three flags (SPRING: the Cundall-Strack spring with history, else the viscous law; ROLLING: the sds
rolling spring; FRICTION: some row has friction). For each :func:`floor_kernels` writes the template's text with
its law-set block replaced into a module file under :func:`.build.cache_dir` (the planar kernels' folder) and
compiles its functions with ``numba.njit(cache=True)``, so a process that finds numba's cache of them loads the
machine code (~1 s) instead of compiling it (~15-40 s of CPU): as :mod:`.build` does for the planar row loop.
They were closures built at run time before, which numba cannot cache: every process compiled them.

The file name carries a hash of everything the compiled code depends on: the generated text (the template and
the flags), the laws' pointwise functions' and the Coulomb rule's code (with the globals they read), the shared
kernels (:mod:`.kernels`, :mod:`.pairs`: linked into the floor's code, so a change there must compile afresh;
numba itself only checks the file that defines a function), the ``njit`` options (:data:`JIT`) and the
toolchain (:func:`.kernel_cache.toolchain`: versions, CPU, ``NUMBA_*`` settings). The laws are jitted as before
(``numba.njit(fn)``, not cached themselves: their machine code is part of each cached caller), so the numbers
are the closures' to the bit. :func:`floor_is_cached` reads numba's index files without importing numba (the
first-use note).
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

from ... import kernel_cache
from ...kernel_cache import index_folder  # noqa: F401 - its home was here (tests read it)
from .build import cache_dir, key_text, load_generated

HERE = Path(__file__).resolve().parent
START, END = "# ---- law set (replaced per law set by floor_build.py) ----\n", "# ---- end law set ----\n"
#: The kernels a floor run calls (:func:`floor_kernels`' tuple), in that order.
KERNELS = ("accel", "guard", "run", "update_list")
#: The ``numba.njit`` options (``kernel``, ``inline`` as :data:`.build.JIT`; ``law``: numba's defaults for the laws,
#: as the closures had: error_model "python", the same machine code). Part of the file name's hash.
JIT = {"kernel": {"error_model": "numpy"}, "inline": {"error_model": "numpy", "inline": "always"}, "law": {}}

_BUILT: dict[tuple, tuple] = {}


def law_set(normal: Any, tangential: Any, config: Any, friction: bool) -> tuple:
    """The law set a floor run of ``config`` compiles, from its law instances (``normal``, ``tangential``) and
    whether some row has friction: (normal pointwise function, tangential one, SPRING, ROLLING, FRICTION), the
    arguments of :func:`floor_kernels`. On the spring path the tangential function is the viscous law's (unused:
    the spring's scalar rule is the registered total-force Coulomb rule, as the numpy floor's history_step)."""
    from ..laws import viscous_coulomb

    spring = bool(getattr(tangential, "needs_displacement", False))
    return (normal.pointwise, viscous_coulomb if spring else tangential.pointwise, spring,
            config.floor_rolling == "sds", bool(friction))


def floor_kernels(normal_fn: Any, tangential_fn: Any, spring: bool, rolling: bool, friction: bool) -> tuple:
    """(accel, guard, run, update_list) of one law set: loaded from numba's disk cache, else compiled (once per
    process; the functions compile at their first call)."""
    key = (normal_fn, tangential_fn, bool(spring), bool(rolling), bool(friction))
    if key in _BUILT:
        return _BUILT[key]
    text, stem, cacheable = _module_text(*key)
    import numba  # here, not at import: floor_is_cached() does not need it (the first-use note)

    from ..laws import COULOMB_RULES
    from . import floor  # noqa: F401 - the template, read as text: imported so that the physics fingerprint
    # (studies/physics.py follows import statements) covers its code, as it did when the kernels were its closures

    mod = load_generated(text, f"swirl_floor_kernel_{stem}", stem, {
        "_NORMAL": numba.njit(normal_fn, **JIT["law"]), "_TANGENTIAL": numba.njit(tangential_fn, **JIT["law"]),
        "_RULE": numba.njit(COULOMB_RULES["total"], **JIT["law"]),
        "_JIT": numba.njit(cache=cacheable, **JIT["kernel"]), "_INLINE": numba.njit(cache=cacheable, **JIT["inline"])})
    _BUILT[key] = tuple(getattr(mod, name) for name in KERNELS)
    return _BUILT[key]


def floor_is_cached(normal_fn: Any, tangential_fn: Any, spring: bool, rolling: bool, friction: bool) -> bool:
    """Whether this process has the law set's kernels or numba's disk cache holds them where numba looks (beside
    the module, or under ``$NUMBA_CACHE_DIR``; then a first floor run starts at once; else it compiles them).
    Compiles nothing, imports no numba."""
    key = (normal_fn, tangential_fn, bool(spring), bool(rolling), bool(friction))
    if key in _BUILT:
        return True
    _, stem, cacheable = _module_text(*key)
    return cacheable and kernel_cache.indexed(cache_dir() / f"{stem}.py", KERNELS)


def _module_text(normal_fn: Any, tangential_fn: Any, spring: bool, rolling: bool,
                 friction: bool) -> tuple[str, str, bool]:
    """The generated module of a law set: its text, its file stem (the law names, the flags and the hash of every
    source it depends on) and whether numba may cache it (every law function has a source)."""
    from ..floor_config import GRAVITY
    from ..laws import COULOMB_RULES

    template = (HERE / "floor.py").read_text()
    a, b = template.index(START), template.index(END) + len(END)
    flags = "".join(name for name, on in (("s", spring), ("r", rolling), ("f", friction)) if on) or "0"
    block = "\n".join([
        START.rstrip("\n"),
        f"SPRING, ROLLING, FRICTION = {bool(spring)}, {bool(rolling)}, {bool(friction)}",
        f"GRAVITY = {GRAVITY!r}",
        "jit, inline = _JIT, _INLINE",
        "normal, tangential, rule = _NORMAL, _TANGENTIAL, _RULE",
    ]) + "\n" + END
    text = (f"# Generated by reference_dem/dem/compiled/floor_build.py for the laws {normal_fn.__name__} and "
            f"{tangential_fn.__name__}, flags {flags}; do not edit.\n" + template[:a] + block + template[b:])
    sources = [kernel_cache.code_text(fn) for fn in (normal_fn, tangential_fn, COULOMB_RULES["total"])]
    cacheable = all(s is not None for s in sources)
    digest = hashlib.sha256((text + "\0" + key_text(sources, JIT)).encode())
    stem = f"floor_{normal_fn.__name__}_{tangential_fn.__name__}_{flags}_{digest.hexdigest()[:16]}"
    return text, stem, cacheable

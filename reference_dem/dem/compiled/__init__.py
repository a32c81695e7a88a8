"""The compiled (numba) backend of the soft-disk engine: the same laws, run by a numba kernel. CGS units.

``DemConfig.backend`` selects it: ``"numba"`` (this package; an error naming the extra if numba is missing),
``"numpy"`` (the reference path, :mod:`..contact`) or ``"auto"`` (numba when it is importable and compiles
the configuration, else numpy; a missing numba is said once per process). What is compiled:
:data:`COMPILED_INTEGRATORS` x every registered law with a pointwise function (:func:`compiled_laws`; the
row loop is built per law pair by :mod:`.build`); Gear-5 stays on numpy (``"auto"`` picks numpy for it,
``"numba"`` refuses it). Importing this package does not import numba; :mod:`.kernels` does.
"""

from __future__ import annotations

import importlib.util
import warnings

#: Integrators the kernel runs (Gear-5 stays on numpy: its start and predictor-corrector are not lifted).
COMPILED_INTEGRATORS = ("verlet",)
#: The extra that installs numba.
EXTRA = "pip install -e '.[fast]'"

_numba_ok: bool | None = None
_said = False


def numba_available() -> bool:
    """Whether numba imports (tried once per process)."""
    global _numba_ok
    if _numba_ok is None:
        try:
            import numba  # noqa: F401
        except ImportError:
            _numba_ok = False
        else:
            _numba_ok = True
    return _numba_ok


#: Seconds numba takes to compile the row loop of one law pair, measured on the project's 2-core machines
#: (23 s for the paper's law, ``swirl study reversal`` with an empty kernel cache); said before it happens.
COMPILE_S = 25
#: The same for one law set of the floor's kernels (:mod:`.floor_build`; the floor study compiles two per model,
#: with and without the sds rolling resistance), from an empty kernel folder with numba's cache of the shared
#: kernels kept: 14-17 CPU s measured (studies/results/bench/floor/bench_floor_compile.md, load ~14).
FLOOR_COMPILE_S = 15


def compile_note(config) -> str | None:
    """The line to print before the first run of ``config`` when its kernels are not compiled yet (numba
    backend, the law pair -- on the floor the law set -- not in the disk cache), else None. Does not import
    numba (~1.3 s of a loaded machine: the command line says this before its heavy imports,
    tests/studies/test_first_note.py): whether it is installed is asked of the import system, and a numba that is
    installed but fails to import is said by :func:`resolve` when the run starts."""
    if config.backend == "numpy" or (unsupported(config) is not None and resolve(config) != "numba"):
        return None
    if not (_numba_ok if _numba_ok is not None else importlib.util.find_spec("numba") is not None):
        return None
    from ...scene import Scene
    from ..laws import NORMAL_LAW, NORMAL_LAWS, TANGENTIAL_LAWS
    from .build import cache_dir

    normal, tangential = NORMAL_LAWS[NORMAL_LAW](config), TANGENTIAL_LAWS[config.tangential](config)
    if getattr(config, "floor", False):
        from .floor_build import floor_is_cached, law_set

        # Friction as a run decides it from its scenes (ContactForces.friction), here from the paper's Scene:
        # a frictionless scene on a frictionless floor (its own law set) may compile unannounced.
        rolling = config.floor_rolling == "sds"
        friction = config.mu_floor > 0 or rolling or type(tangential).active(Scene(), config)
        if floor_is_cached(*law_set(normal, tangential, config, friction)):
            return None
        roll = ", sds rolling resistance" if rolling else ""
        return (f"the soft engine's floor kernels ({config.tangential} tangential law{roll}) are not compiled on "
                f"this machine yet: the first floor run compiles them with numba, about {FLOOR_COMPILE_S} s on 2 "
                f"cores, once (cached in {cache_dir()})")
    from .build import is_cached

    # friction from the paper's Scene, as for the floor above (a frictionless scene has its own module)
    if is_cached(normal, tangential, type(tangential).active(Scene(), config)):
        return None
    return (f"the soft-disk kernels ({config.tangential} tangential law) are not compiled on this machine yet: "
            f"the first run compiles them with numba, about {COMPILE_S} s on 2 cores, once (cached in "
            f"{cache_dir()})")


def compiled_laws(config=None) -> list[str]:
    """Names of the registered tangential laws that run compiled (those with a pointwise function)."""
    from ..laws import TANGENTIAL_LAWS

    return [name for name, law in TANGENTIAL_LAWS.items() if _pointwise(law, config) is not None]


def _pointwise(law, config):
    try:
        return getattr(law(config), "pointwise", None)
    except Exception:  # a law that cannot be built for this config is not compiled for it
        return None


def unsupported(config) -> str | None:
    """Why ``config`` cannot run compiled (a phrase), or None."""
    from ..laws import NORMAL_LAW, NORMAL_LAWS, TANGENTIAL_LAWS

    if config.integrator not in COMPILED_INTEGRATORS:
        return f"integrator={config.integrator!r} (compiled: {', '.join(COMPILED_INTEGRATORS)})"
    law = TANGENTIAL_LAWS.get(config.tangential)
    if law is None or _pointwise(law, config) is None or _pointwise(NORMAL_LAWS[NORMAL_LAW], config) is None:
        return (f"tangential={config.tangential!r} (compiled: {', '.join(compiled_laws(config))}: a law "
                "runs compiled when it has a pointwise function)")
    return None


def resolve(config) -> str:
    """The backend a run of ``config`` uses: "numba" or "numpy" (raises ValueError for an impossible one)."""
    global _said
    choice = config.backend
    if choice == "numpy":
        return "numpy"
    why = unsupported(config)
    if choice == "numba":
        if why is not None:
            raise ValueError(f"DemConfig.backend='numba' does not run {why}; use backend='numpy' or 'auto'")
        if not numba_available():
            raise ValueError(f"DemConfig.backend='numba' needs numba, which is not installed: {EXTRA}")
        return "numba"
    if why is not None:
        return "numpy"
    if not numba_available():
        if not _said:
            _said = True
            warnings.warn(f"numba is not installed: the soft-disk engine runs on numpy ({EXTRA} for the "
                          "compiled backend)", RuntimeWarning, stacklevel=3)
        return "numpy"
    return "numba"

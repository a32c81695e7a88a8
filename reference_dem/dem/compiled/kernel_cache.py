"""Moved to the engine-neutral core, :mod:`reference_dem.kernel_cache` (the core's kernels heal their numba caches
through it too, and the impulse engines never import the soft engine); this name is kept for existing imports."""

from __future__ import annotations

from ...kernel_cache import (  # noqa: F401 - re-exported
    CONFIG_FILE,
    DISTRIBUTIONS,
    HARMLESS_ENV,
    code_text,
    codegen_env,
    cpu,
    drop_torn,
    index_folder,
    indexed,
    njit_cached,
    shared_cache,
    toolchain,
)

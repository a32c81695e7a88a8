"""``python -m swirl``: the ``swirl`` command (``studies.cli``) run as a module, for environments without the
console script on PATH. The code lives in ``reference_dem`` (core and soft-disk engine), ``swirl_pymunk`` and
``studies``."""

from reference_dem import __version__

__all__ = ["__version__"]

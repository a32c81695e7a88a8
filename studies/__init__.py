"""The ``swirl`` command and its studies, benchmarks, stress tests and plots (``studies.cli``), and the engine
registry every one of them runs through (``studies.engines``)."""

from reference_dem import __version__

__all__ = ["__version__"]

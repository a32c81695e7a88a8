"""The pymunk (Chipmunk2D) engine for the swirled dish: a kinematic ring wall and impulse contacts.

Usage: ``swirl_pymunk.simulate(scene, PymunkConfig(), periods=..., settle=..., seed=...)`` returns a
:class:`reference_dem.Trajectory` with ``engine == "pymunk"``. CGS units (cm, g, s).
"""

from reference_dem import __version__

from .config import STRAIGHTFORWARD, PymunkConfig
from .engine import PymunkSystem, build_space, materials, ring_geometry, simulate

__all__ = ["STRAIGHTFORWARD", "PymunkConfig", "PymunkSystem", "__version__", "build_space",
           "materials", "ring_geometry", "simulate"]

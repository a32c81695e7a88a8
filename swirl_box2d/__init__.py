"""The Box2D engine for the swirled dish: a kinematic ring wall and sequential-impulse contacts.

Usage: ``swirl_box2d.simulate(scene, Box2DConfig(), periods=..., settle=..., seed=...)`` returns a
:class:`reference_dem.Trajectory` with ``engine == "box2d"``. CGS units (cm, g, s). Importing this package
does not import Box2D (the optional ``box2d`` extra); running does, and says how to install it if missing.
"""

from reference_dem import __version__

from .config import Box2DConfig
from .engine import simulate
from .world import INSTALL_HINT, Box2DSystem, build_world, ring_geometry

__all__ = ["INSTALL_HINT", "Box2DConfig", "Box2DSystem", "__version__", "build_world", "ring_geometry", "simulate"]

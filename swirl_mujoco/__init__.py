"""The MuJoCo engine for the swirled dish: planar disks, a driven ring wall, soft-constraint contacts.

Usage: ``swirl_mujoco.simulate(scene, MujocoConfig(), periods=..., settle=..., seed=...)`` returns a
:class:`reference_dem.Trajectory` with ``engine == "mujoco"``. CGS units (cm, g, s). Needs the optional
extra: ``pip install 'swirl[mujoco]'`` (``make install`` does it). Importing this package does not import
mujoco; building a model does.
"""

from .config import MujocoConfig
from .engine import MujocoSystem, simulate

__all__ = ["MujocoConfig", "MujocoSystem", "simulate"]

"""The MuJoCo engine for the swirled dish: planar disks, a driven ring wall, soft-constraint contacts.

Usage: ``swirl_mujoco.simulate(scene, MujocoConfig(), periods=..., settle=..., seed=...)`` returns a
:class:`reference_dem.Trajectory` with ``engine == "mujoco"``. CGS units (cm, g, s). Needs the optional
extra: ``pip install 'swirl[mujoco]'`` (``make install`` does it). Importing this package does not import
mujoco; building a model does (:func:`require` says in one line what to install when it is missing).
"""

from reference_dem import __version__

from .config import MujocoConfig
from .engine import MujocoSystem, simulate

#: The one line shown when the optional package is missing.
INSTALL_HINT = ("engine 'mujoco' needs the optional package mujoco (3.x): pip install 'swirl[mujoco]' "
                "(make install does it)")


def require() -> None:
    """Raise ValueError(INSTALL_HINT) when mujoco cannot be imported."""
    try:
        import mujoco  # noqa: F401
    except ImportError:
        raise ValueError(INSTALL_HINT) from None


__all__ = ["INSTALL_HINT", "MujocoConfig", "MujocoSystem", "__version__", "require", "simulate"]

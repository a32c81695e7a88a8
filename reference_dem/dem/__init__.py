"""The numpy soft-disk engine (the paper's law; Gear-5 or Verlet): everything that is not engine-neutral.

Imports the core (``reference_dem``'s scene, placement, schedule, trajectory, cells, errors) and numpy only.
CGS units (cm, g, s).
"""

from .config import DemConfig
from .engine import simulate

__all__ = ["DemConfig", "simulate"]

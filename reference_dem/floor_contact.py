"""How the spheres of a run on a floor touch it: hops and floor penetration over the measured frames. CGS units.

One definition for every engine with a floor (the soft engine's ``DemConfig(floor=True)``, MuJoCo's and Bullet's
floor modes): computed here from the sphere centres' heights z above the floor plane [cm] at the run's recorded
frames (the frames the observables read: the measured periods, the settling ones excluded), which the engines
hand over frame by frame (:class:`FloorContact`) or a stored Trajectory holds (``Trajectory.z``). Keys
(:data:`KEYS`), for spheres of radius r:

``airborne_fraction`` [-]
    the fraction of sphere-frames whose centre is above touching by more than :data:`AIRBORNE_TOLERANCE`
    (z - r > 0: no overlap with the floor plane, so no floor force in any of the engines' contact laws).
``max_hop`` [cm]
    the largest height above touching, max(z - r), over spheres and frames; 0 if no sphere left the floor.
``max_floor_penetration`` [cm]
    the deepest penetration, max(r - z); 0 if no sphere ever touched.
``mean_floor_penetration`` [cm]
    the mean of max(0, r - z) over sphere-frames (an airborne sample counts 0). On a linear floor spring of
    stiffness k_f it is the time-averaged floor force over k_f: vertical momentum balance makes that m g (the
    dashpot's force integrates to zero over each contact, from touching to touching), so it is the resting
    penetration m g / k_f whether the spheres rest or hop (to the sampling noise of the frames).

This is not the soft engine's and Bullet's ``info["floor"]`` record (every step of the run, settling included,
hops from the resting height there): those stay as they were.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

#: Height above touching [cm] beyond which a sphere counts as airborne: 0. Why no positive tolerance: above
#: touching the floor exerts no force in any engine here (the soft floor's spring-dashpot acts at overlap only,
#: MuJoCo's floor contact has margin 0 and acts at penetration, Bullet's contact impulse only stops an approach
#: that would overlap within the step), so a sphere held off the floor by less than a tolerance would be counted
#: touching while the floor does not hold it. No round-off margin is needed
#: either: a resting sphere sits m g / k_f = 2.0e-4 cm (soft floor), ~1e-5 cm (Bullet) below touching, ~1e11 times
#: the round-off of z (~1e-16 cm).
AIRBORNE_TOLERANCE = 0.0
#: The keys of :meth:`FloorContact.result`, in column order.
KEYS = ("airborne_fraction", "max_hop", "max_floor_penetration", "mean_floor_penetration")
#: Their units.
UNITS = {"airborne_fraction": "-", "max_hop": "cm", "max_floor_penetration": "cm", "mean_floor_penetration": "cm"}
#: Where a run records its own (``Trajectory.info``).
INFO_KEY = "floor_contact"


def no_floor() -> dict[str, float]:
    """The keys of a run without a floor (or without a recorded frame): NaN each."""
    return dict.fromkeys(KEYS, math.nan)


class FloorContact:
    """The floor-contact record of one system, fed frame by frame: :meth:`add` the heights, then :meth:`result`.

    Args:
        radius: the spheres' radius r [cm] (the Scene's ``disk_radius``).

    Memory is independent of the run's length (a count, a sum and two extremes).
    """

    def __init__(self, radius: float) -> None:
        self.radius = float(radius)
        self.samples = 0
        self.airborne = 0
        self.top = -math.inf  # the largest z - r so far [cm]
        self.deepest = -math.inf  # the largest r - z so far [cm]
        self.depth_sum = 0.0  # the sum of max(0, r - z) [cm]

    def add(self, z: np.ndarray) -> None:
        """The next frames' centre heights ``z`` (K, N) or one frame's (N,) [cm]."""
        h = np.asarray(z, dtype=float) - self.radius  # height above touching
        if h.size == 0:
            return
        self.samples += h.size
        self.airborne += int(np.count_nonzero(h > AIRBORNE_TOLERANCE))
        self.top = max(self.top, float(h.max()))
        self.deepest = max(self.deepest, float(-h.min()))
        self.depth_sum += float(np.maximum(-h, 0.0).sum())

    def result(self) -> dict[str, float]:
        """The :data:`KEYS` (module docstring) over the frames added; NaN each before any."""
        if self.samples == 0:
            return no_floor()
        return {"airborne_fraction": self.airborne / self.samples, "max_hop": max(0.0, self.top),
                "max_floor_penetration": max(0.0, self.deepest),
                "mean_floor_penetration": self.depth_sum / self.samples}


def contacts_of(radii: Sequence[float]) -> list[FloorContact]:
    """One :class:`FloorContact` per system of a batch, of sphere radius ``radii`` [cm] each."""
    return [FloorContact(r) for r in radii]


def add_batch(contacts: Sequence[FloorContact], offsets: Sequence[int], z: np.ndarray) -> None:
    """Frames of a batch: ``z`` (K, M) or (M,) [cm], system s its columns ``offsets[s]:offsets[s + 1]``."""
    z = np.asarray(z, dtype=float)
    for s, contact in enumerate(contacts):
        contact.add(z[..., int(offsets[s]):int(offsets[s + 1])])


def recorded(traj: Any) -> bool:
    """Whether ``traj`` is a run on a floor with heights to read: stored ``z``, or the run's own record."""
    return getattr(traj, "z", None) is not None or INFO_KEY in (getattr(traj, "info", None) or {})


def floor_contact(traj: Any) -> dict[str, float]:
    """The floor-contact keys of a run (a :class:`~reference_dem.Trajectory`): from its stored heights ``z``
    where it has them (the frames at hand: a slice gives its own), else the record the run made over its
    recorded frames (``info["floor_contact"]``: a run that kept only its last frames), else NaN (a planar run).
    """
    if getattr(traj, "z", None) is not None:
        contact = FloorContact(traj.scene.disk_radius)
        contact.add(traj.z)
        return contact.result()
    stored = (getattr(traj, "info", None) or {}).get(INFO_KEY)
    if stored is not None:
        return {key: float(stored[key]) for key in KEYS}
    return no_floor()

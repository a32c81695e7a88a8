"""The initial state of one system: what a start protocol makes and what every engine starts from. CGS units.

A :class:`State` is a frozen, validated snapshot at t = 0 in the lab frame: disk centres ``pos`` (N, 2) [cm],
velocities ``vel`` (N, 2) [cm/s], orientations ``angle`` (N,) [rad] and angular velocities ``spin`` (N,)
[rad/s], counterclockwise positive. Arrays are float64 copies made read-only, so a State can be shared between
runs (a batch, a rerun) and never changes under an engine. Values are not judged here: a non-finite start
is the engine's SimulationError for that system (so one bad system in a batch costs only itself).

Older call sites pass a plain dict with the same keys (``angle`` and ``spin`` optional); :func:`as_state`
turns one into a State with a one-line error naming the key and the shape it needs.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .scene import Scene

_KEYS = ("pos", "vel", "angle", "spin")
#: Keys a floor run's ``initial`` dict may hold beside a State's (every engine's floor mode): centre heights
#: z (N,) [cm], vertical velocities vz (N,) [cm/s] and angular velocity vectors spin_xyz (N, 3) [rad/s].
FLOOR_KEYS = ("z", "vz", "spin_xyz")
_FLOOR_SHAPES = {"z": (), "vz": (), "spin_xyz": (3,)}


def _array(name: str, value: Any, tail: tuple[int, ...], n: int | None, what: str) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)  # a copy: the State owns its arrays
    except (TypeError, ValueError):
        raise ValueError(f"{what}: {name} must be an array of numbers, got {type(value).__name__}") from None
    if arr.ndim != 1 + len(tail) or arr.shape[1:] != tail or (n is not None and arr.shape[0] != n):
        want = "(" + ", ".join(["N" if n is None else str(n), *map(str, tail)]) + ("," if not tail else "") + ")"
        raise ValueError(f"{what}: {name} must have shape {want}, got {arr.shape}")
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class State:
    """Lab-frame state of N disks at t = 0 (see the module docstring); ``angle``/``spin`` default to zeros."""

    pos: np.ndarray
    vel: np.ndarray
    angle: np.ndarray = field(default=None)  # type: ignore[assignment]
    spin: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        pos = _array("pos", self.pos, (2,), None, "State")
        n = pos.shape[0]
        object.__setattr__(self, "pos", pos)
        object.__setattr__(self, "vel", _array("vel", self.vel, (2,), n, "State"))
        for name in ("angle", "spin"):
            value = getattr(self, name)
            object.__setattr__(self, name, _array(name, np.zeros(n) if value is None else value, (), n, "State"))

    @property
    def n(self) -> int:
        """Number of disks."""
        return int(self.pos.shape[0])

    def check(self, scene: Scene, what: str = "initial") -> State:
        """``self`` if it holds ``scene.n`` disks; a one-line ValueError naming ``what`` otherwise."""
        if self.n != scene.n:
            raise ValueError(f"{what}: a state of {self.n} disks for a scene of N={scene.n}")
        return self

    def to_dict(self) -> dict[str, np.ndarray]:
        """The arrays by name (read-only views)."""
        return {k: getattr(self, k) for k in _KEYS}

    @classmethod
    def from_dict(cls, values: Mapping[str, Any], what: str = "initial") -> State:
        """A State from a mapping with ``pos``, ``vel`` and optionally ``angle``, ``spin``."""
        unknown = sorted(set(values) - set(_KEYS))
        if unknown:
            raise ValueError(f"{what}: unknown key(s) {', '.join(unknown)}; a state has {', '.join(_KEYS)}")
        missing = [k for k in ("pos", "vel") if k not in values]
        if missing:
            raise ValueError(f"{what}: missing {', '.join(missing)} (a state needs pos (N, 2) and vel (N, 2))")
        try:
            return cls(**{k: values.get(k) for k in _KEYS})
        except ValueError as exc:
            raise ValueError(str(exc).replace("State:", f"{what}:", 1)) from None

    def equals(self, other: State) -> bool:
        """Bit-for-bit equality of every array."""
        return all(np.array_equal(getattr(self, k), getattr(other, k)) for k in _KEYS)


def as_state(value: State | Mapping[str, Any] | None, scene: Scene, what: str = "initial") -> State | None:
    """``value`` as a State of ``scene.n`` disks (None stays None: the engine's own start); a dict is converted.
    One-line ValueErrors name ``what`` and the key at fault."""
    if value is None:
        return None
    if isinstance(value, State):
        return value.check(scene, what)
    if isinstance(value, Mapping):
        return State.from_dict(value, what).check(scene, what)
    raise ValueError(f"{what}: expected a State (or a dict of pos, vel, angle, spin), got {type(value).__name__}")


def initial_arrays(n: int, pos: Any, vel: Any, angle: Any = None, spin: Any = None,
                   t0: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The initial state of ``n`` disks as float arrays: pos [cm] and vel [cm/s] (n, 2), angle [rad] and spin
    [rad/s] (n,), zero where None; the engines that build a world from them share this one check.

    Raises:
        SimulationError: a NaN or infinite entry, naming the field, the first such disk and ``t0`` [s].
    """
    from .errors import SimulationError

    pos = np.asarray(pos, dtype=float).reshape(n, 2)
    vel = np.asarray(vel, dtype=float).reshape(n, 2)
    angle = np.zeros(n) if angle is None else np.asarray(angle, dtype=float).reshape(n)
    spin = np.zeros(n) if spin is None else np.asarray(spin, dtype=float).reshape(n)
    for name, arr in (("pos", pos), ("vel", vel), ("angle", angle), ("spin", spin)):
        ok = np.isfinite(arr).reshape(n, -1).all(1)
        if not ok.all():
            raise SimulationError(f"NaN or infinite initial {name}", disk=int(np.flatnonzero(~ok)[0]), time=t0)
    return pos, vel, angle, spin


def split_floor_initial(init: Any, n: int, what: str = "initial",
                        finite: bool = False) -> tuple[Any, dict[str, np.ndarray]]:
    """``init`` without the floor's keys (:data:`FLOOR_KEYS`; the rest is the planar start: a State or a dict)
    and those keys as float arrays checked against ``n`` spheres: a one-line ValueError naming ``what`` and the
    key. ``finite``: a NaN or infinite entry is refused too (Bullet's floor, which cannot stop one system of a
    batch; the soft engine's guard stops such a run as that system's SimulationError, as for a planar start)."""
    if not isinstance(init, Mapping) or not set(FLOOR_KEYS) & set(init):
        return init, {}
    extra = {}
    for key in FLOOR_KEYS:
        if key in init:
            arr = np.array(init[key], dtype=float)
            shape = (n, *_FLOOR_SHAPES[key])
            if arr.shape != shape or (finite and not np.isfinite(arr).all()):
                raise ValueError(f"{what}: {key} must {'be finite with' if finite else 'have'} shape {shape}, got "
                                 f"{arr.shape}")
            extra[key] = arr
    return {k: v for k, v in init.items() if k not in FLOOR_KEYS}, extra

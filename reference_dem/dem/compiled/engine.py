"""Drivers of the numba kernels: the batched Verlet run behind ``simulate`` and a force object for tests. CGS.

:class:`CompiledPath` is what :func:`reference_dem.dem.engine.simulate` runs for ``backend="numba"``: it lays
the batch out in flat arrays (:class:`Layout`) and offers the core driver's batched form (the kernel's Verlet
loop with its checks and frames, which the driver runs in chunks of about :data:`CHUNK_S` with the signals
held back, :func:`reference_dem.driver.signals_held`), raising :class:`SimulationError` with the numpy
path's messages. :class:`CompiledForces` has
:class:`..contact.ContactForces`' interface (``forces(t, q, v)``, ``commit()``, ``first_bad``) on the
compiled force kernel, so the two-body checks of :mod:`..impacts` run on it unchanged.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ...driver import CHUNK_S, signals_held  # noqa: F401 - re-exported (their home was here)
from ...errors import SimulationError
from ..config import DemConfig
from ..contact import guard_depth
from ..laws import NORMAL_LAW, NORMAL_LAWS, TANGENTIAL_LAWS
from . import kernels as K
from .build import kernels_for


class Layout:
    """A batch of Scenes as the kernels' flat arrays (see :mod:`.kernels` for names and shapes)."""

    def __init__(self, scenes, config: DemConfig):
        self.scenes, self.config = list(scenes), config
        ns = [sc.n for sc in self.scenes]
        s_count = len(self.scenes)
        self.offsets = np.concatenate([[0], np.cumsum(ns)]).astype(np.int64)
        self.m = m = int(self.offsets[-1])
        self.system = np.repeat(np.arange(s_count), ns).astype(np.int64)

        def per_disk(fn) -> np.ndarray:
            return np.repeat(np.array([float(fn(sc)) for sc in self.scenes]), ns)

        # The same expressions as ContactForces, so every coefficient is the same number.
        self.radius = per_disk(lambda s: s.disk_radius)
        self.uniform_r = bool(np.all(self.radius == self.radius[0]))
        self.inv_m = 1.0 / per_disk(lambda s: s.mass)
        self.inv_i = 1.0 / per_disk(lambda s: s.inertia)
        self.inner = per_disk(lambda s: s.dish_radius - s.disk_radius)
        self.escape2 = per_disk(lambda s: s.dish_radius) ** 2
        self.max_overlap_fraction = float(config.max_overlap_fraction)
        self.max_depth = per_disk(lambda s: guard_depth(s, self.max_overlap_fraction))
        self.drive = np.array([[sc.amplitude, sc.sense * sc.amplitude, -(sc.amplitude * sc.omega),
                                sc.sense * sc.amplitude * sc.omega] for sc in self.scenes])
        self.omega = np.array([float(sc.omega) for sc in self.scenes])
        # The laws as the numpy path builds them (their instances pick the pointwise variant by config), and
        # the row loop compiled for this pair from their pointwise functions (build.kernels_for).
        normal = NORMAL_LAWS[NORMAL_LAW](config)
        tangential = TANGENTIAL_LAWS[config.tangential](config)
        #: Spins are integrated only if some contact can exert a tangential force (the kernel is compiled for it).
        self.friction = any(type(tangential).active(sc, config) for sc in self.scenes)
        self.kernels = kernels_for(normal, tangential, self.friction)
        self.stateful = bool(tangential.stateful)
        #: Per kind (0 disk, 1 wall), each law's coefficients in its own ``params`` order, per disk.
        self.cn = np.zeros((2, max(len(normal.params), 1), m))
        self.ct = np.zeros((2, max(len(tangential.params), 1), m))
        for k, kind in enumerate(("disk", "wall")):
            for arr, law in ((self.cn, normal), (self.ct, tangential)):
                for p, name in enumerate(law.params):
                    arr[k, p] = per_disk(
                        lambda s, law=law, name=name, kind=kind: law.coefficients(s, config, kind)[name])
        n_state = len(getattr(tangential, "state_names", ())) + 1 if self.stateful else 1
        self.dim = 3 if self.friction else 2
        self.skin = float(config.skin)
        # Neighbour list and law state (arrays replaced by the kernel after rebuilds).
        self.ref = np.zeros((m, 2))
        self.nl = np.zeros(4, dtype=np.int64)  # listed pairs, builds, reference set, committed q set
        cap = max(16, min(sum(n * (n - 1) // 2 for n in ns), 8 * m))
        self.pi = np.zeros(cap, dtype=np.int64)
        self.pj = np.zeros(cap, dtype=np.int64)
        self.pstate = np.zeros((cap, n_state))
        self.wstate = np.zeros((m, n_state))
        self.fbuf = np.zeros((cap, 4))
        # Positions (M, 3) and dish centres (S, 2) of the last accepted evaluation (the spring's displacement).
        self.qc = np.zeros((m, 3))
        self.dc = np.zeros((s_count, 2))

    @property
    def builds(self) -> int:
        return int(self.nl[1])

    def accel(self, t: float, q: np.ndarray, v: np.ndarray, pstate: np.ndarray, wstate: np.ndarray,
              write_state: bool, qc: np.ndarray | None = None, dc: np.ndarray | None = None
              ) -> tuple[np.ndarray, np.ndarray]:
        """a(t, q, v) (M, dim) and the pair state (remapped if the list was rebuilt); updates the list."""
        out = np.empty_like(q)
        qc = self.qc if qc is None else qc
        dc = self.dc if dc is None else dc
        self.pi, self.pj, pstate, self.fbuf = self.kernels.accel(
            float(t), q, v, out, self.system, self.offsets, self.radius, self.uniform_r, self.inv_m, self.inv_i,
            self.inner, self.drive, self.omega, self.cn, self.ct, self.skin, self.ref, self.nl, self.pi, self.pj,
            pstate, wstate, self.fbuf, qc, dc, write_state)
        return out, pstate

    def bad(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[int, str] | None:
        """(disk, reason) of the first bad disk, with ContactForces.first_bad's messages, or None."""
        code, disk, partner, value = K.guard(float(t), q, v, self.system, self.drive, self.omega, self.escape2,
                                             self.inner, self.max_depth, self.radius, self.pi, self.pj,
                                             int(self.nl[0]))
        return None if code == 0 else (int(disk), self.message(code, int(disk), int(partner), float(value)))

    def message(self, code: int, disk: int, partner: int, depth: float) -> str:
        frac = self.max_overlap_fraction
        r, lim = float(self.radius[disk]), float(self.max_depth[disk])
        if code == K.NAN:
            return "non-finite state (NaN/inf)"
        if code == K.ESCAPE:
            return "disk left the dish by more than its radius"
        if code == K.WALL_DEEP:
            return (f"disk-wall overlap {depth:.4g} cm ({depth / r:.3g} r) deeper than "
                    f"max_overlap_fraction*radius = {lim:.4g} cm (max_overlap_fraction={frac:g})")
        other = partner - int(self.offsets[self.system[partner]])
        return (f"disk-disk overlap {depth:.4g} cm ({depth / r:.3g} r) with disk {other} deeper than "
                f"max_overlap_fraction*radius = {lim:.4g} cm (max_overlap_fraction={frac:g})")


class CompiledPath:
    """The compiled path of :class:`reference_dem.dem.engine.SoftDiskStepper`: the batched form of the core's
    driver (:meth:`advance`: the kernel's Verlet loop with its checks and frames), and the guard and the state
    at t = 0 (:meth:`check`, :meth:`read`). ``starts`` are the per-scene lab-frame States at t = 0;
    ``sample_every`` the steps between frames."""

    def __init__(self, scenes: Sequence, config: DemConfig, starts: Sequence, sample_every: int) -> None:
        self.lay = lay = Layout(scenes, config)
        self.config, self.dim, self.dt, self.every = config, lay.dim, config.dt, sample_every
        m, dim = lay.m, lay.dim
        self.ang0 = np.concatenate([s.angle for s in starts]).astype(float)
        self.spin0 = np.concatenate([s.spin for s in starts]).astype(float)
        self.q, self.v = np.zeros((m, dim)), np.zeros((m, dim))
        self.q[:, :2] = np.concatenate([s.pos for s in starts])
        self.v[:, :2] = np.concatenate([s.vel for s in starts])
        if dim == 3:
            self.q[:, 2], self.v[:, 2] = self.ang0, self.spin0
        with signals_held():
            self.a, lay.pstate = lay.accel(0.0, self.q, self.v, lay.pstate, lay.wstate, False)  # a trial

    @property
    def builds(self) -> int:
        return self.lay.builds

    def _fail(self, k: int, disk: int, why: str) -> None:
        s = int(self.lay.system[disk])
        raise SimulationError(why, system=s, disk=disk - int(self.lay.offsets[s]), time=k * self.dt)

    def check(self, k: int) -> None:
        bad = self.lay.bad(k * self.dt, self.q, self.v)
        if bad is not None:
            self._fail(k, *bad)

    def read(self, k: int) -> tuple:
        q, v = self.q, self.v
        if self.dim == 3:
            return q[:, :2], v[:, :2], q[:, 2], v[:, 2], None
        return q[:, :2], v[:, :2], self.ang0 + self.spin0 * (k * self.dt), self.spin0, None

    def step(self, k0: int, k1: int) -> None:  # pragma: no cover - the driver runs the batched form
        raise NotImplementedError

    def advance(self, k0: int, k1: int, rec, cursor: np.ndarray) -> None:
        """Steps k0 -> k1 in the kernel, frames into ``rec``'s buffers at row ``cursor[0]`` (absent fields are
        empty arrays for the kernel); SimulationError with the numpy path's messages."""
        lay, q, v, m = self.lay, self.q, self.v, self.lay.m
        rec_vel = rec.vel if rec.vel is not None else np.empty((0, m, 2))
        rec_ang = rec.angle if rec.angle is not None else np.empty((0, m))
        rec_spin = rec.spin if rec.spin is not None else np.empty((0, m))
        k_done, code, disk, partner, value, lay.pi, lay.pj, lay.pstate, lay.fbuf = lay.kernels.run_verlet(
            k0, k1, self.dt, q, v, self.a, lay.system, lay.offsets, lay.radius, lay.uniform_r, lay.inv_m, lay.inv_i,
            lay.inner, lay.escape2, lay.max_depth, lay.drive, lay.omega, lay.cn, lay.ct, lay.skin, lay.ref,
            lay.nl, lay.pi, lay.pj, lay.pstate, lay.wstate, lay.fbuf, lay.qc, lay.dc,
            self.config.check_every, self.every, cursor, rec.pos, rec_vel, rec_ang, rec_spin,
            self.ang0, self.spin0)
        if code:
            self._fail(int(k_done), int(disk), lay.message(int(code), int(disk), int(partner), float(value)))


class CompiledForces:
    """:class:`..contact.ContactForces`' interface on the compiled force kernel (tests, impact checks).

    Each call is a trial; :meth:`commit` stores the last one's law state (as the numpy path).
    """

    def __init__(self, scenes, config: DemConfig | None = None, *, clip_attraction: bool | None = None,
                 skin: float | None = None, max_overlap_fraction: float | None = None,
                 tangential: str | None = None):
        config = DemConfig() if config is None else config
        overrides = dict(clip_attraction=clip_attraction, skin=skin, max_overlap_fraction=max_overlap_fraction,
                         tangential=tangential)
        overrides = {k: v for k, v in overrides.items() if v is not None}
        self.config = config.replace(**overrides) if overrides else config
        self.layout = Layout(scenes, self.config)
        self.friction = self.layout.friction
        self.m = self.layout.m
        self.evaluations = 0
        self._trial: tuple[np.ndarray, ...] | None = None

    def __call__(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        self.evaluations += 1
        lay = self.layout
        q = np.ascontiguousarray(q, dtype=float)
        v = np.ascontiguousarray(v, dtype=float)
        old = (lay.pi, lay.pj, int(lay.nl[0]))
        builds = lay.builds
        trial_w, trial_qc, trial_dc = lay.wstate.copy(), lay.qc.copy(), lay.dc.copy()
        first = lay.nl[3] == 0
        out, trial_p = lay.accel(t, q, v, lay.pstate.copy(), trial_w, True, trial_qc, trial_dc)
        if lay.stateful and lay.builds != builds:
            lay.pstate = K.remap_state(*old, lay.pi, lay.pj, int(lay.nl[0]), lay.pstate, lay.m)
        if first and lay.nl[3]:  # the first evaluation's positions count as accepted (as ContactForces)
            lay.qc[:, :q.shape[1]], lay.dc[:] = q, self._dish(t)
        self._trial = (trial_p, trial_w, trial_qc, trial_dc)
        return out

    def _dish(self, t: float) -> np.ndarray:
        return np.array([K.dish_at(float(t), self.layout.drive, self.layout.omega, s)[:2]
                         for s in range(len(self.layout.omega))])

    def commit(self) -> None:
        if self._trial is not None:
            lay = self.layout
            lay.pstate, lay.wstate, lay.qc, lay.dc = self._trial

    def first_bad(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[int, str] | None:
        return self.layout.bad(t, np.ascontiguousarray(q, dtype=float), np.ascontiguousarray(v, dtype=float))

"""Drivers of the numba kernels: the batched Verlet run behind ``simulate`` and a force object for tests. CGS.

:func:`run` is what :func:`reference_dem.dem.engine.simulate` calls for ``backend="numba"``: it lays the
batch out in flat arrays (:class:`Layout`), runs the kernel's Verlet loop in chunks of about
:data:`CHUNK_S` of work (and at the progress points), with the signals that have Python handlers held back
while compiled code runs (:func:`signals_held`: a Ctrl-C is a KeyboardInterrupt between chunks), and
raises :class:`SimulationError` with the numpy path's messages. :class:`CompiledForces` has
:class:`..contact.ContactForces`' interface (``forces(t, q, v)``, ``commit()``, ``first_bad``) on the
compiled force kernel, so the two-body checks of :mod:`..impacts` run on it unchanged.
"""

from __future__ import annotations

import contextlib
import signal
import time
from collections.abc import Callable, Iterator, Sequence

import numpy as np

from ...errors import SimulationError
from ..config import DemConfig
from ..contact import guard_depth
from ..laws import NORMAL_LAW, NORMAL_LAWS, TANGENTIAL_LAWS
from . import kernels as K
from .build import kernels_for

#: Wall time [s] the Verlet loop runs compiled between returns to Python (the Ctrl-C latency).
CHUNK_S = 0.1


@contextlib.contextmanager
def signals_held() -> Iterator[None]:
    """Hold back the signals that have a Python handler (SIGINT's KeyboardInterrupt, a SIGTERM handler) while
    compiled code runs; they are delivered, and their handlers run, when the block ends.

    Why: a signal's Python handler runs at the next Python bytecode, and a numba kernel runs Python while it
    boxes its results (numba's ``_numba_unpickle``): a KeyboardInterrupt raised there crashed the process
    (rc -11 on Ctrl-C, or a SystemError). Held back, the signal is handled in this driver's Python
    code between two chunks of steps, and the KeyboardInterrupt reaches the caller. Where the platform has
    no ``pthread_sigmask`` nothing is held.
    """
    mask = getattr(signal, "pthread_sigmask", None)
    held = {s for s in signal.valid_signals() if callable(signal.getsignal(s))} if mask else set()
    if not held:
        yield
        return
    old = mask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        mask(signal.SIG_SETMASK, old)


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
        self.kernels = kernels_for(normal, tangential)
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
        #: Spins are integrated only if some contact can exert a tangential force.
        self.friction = any(type(tangential).active(sc, config) for sc in self.scenes)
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


def run(scenes: Sequence, config: DemConfig, sched, states: Sequence[tuple], rec,
        progress: Callable[[float], None] | None, progress_calls: int) -> dict:
    """Integrate a batch with the compiled Verlet loop, recording into ``rec`` (an accumulate.Recorder: all
    frames, or chunks handed on while the run goes); returns the run info.

    ``states`` are per-scene (pos (N,2), vel (N,2), angle (N,), spin (N,)) at t = 0.
    """
    lay = Layout(scenes, config)
    m, dim, dt = lay.m, lay.dim, config.dt
    ang0 = np.concatenate([s[2] for s in states]).astype(float)
    spin0 = np.concatenate([s[3] for s in states]).astype(float)
    q = np.zeros((m, dim))
    v = np.zeros((m, dim))
    q[:, :2] = np.concatenate([s[0] for s in states])
    v[:, :2] = np.concatenate([s[1] for s in states])
    if dim == 3:
        q[:, 2], v[:, 2] = ang0, spin0
    # The kernel writes frame rows pos_state[0] = 0, 1, ... of the buffers; absent fields are empty arrays.
    rec_pos = rec.pos
    rec_vel = rec.vel if rec.vel is not None else np.empty((0, m, 2))
    rec_ang = rec.angle if rec.angle is not None else np.empty((0, m))
    rec_spin = rec.spin if rec.spin is not None else np.empty((0, m))

    def fail(k: int, disk: int, why: str) -> None:
        s = int(lay.system[disk])
        raise SimulationError(why, system=s, disk=disk - int(lay.offsets[s]), time=k * dt)

    wall0 = time.perf_counter()
    with signals_held():
        a, lay.pstate = lay.accel(0.0, q, v, lay.pstate, lay.wstate, False)  # a trial: not committed
        bad = lay.bad(0.0, q, v)
    if bad is not None:
        fail(0, *bad)
    total, every = sched.total_steps, sched.sample_every
    frame, next_rec = 0, sched.settle_steps
    if next_rec == 0:
        rec_pos[0] = q[:, :2]
        if rec_vel.shape[0]:
            rec_vel[0] = v[:, :2]
        if rec_ang.shape[0]:
            rec_ang[0] = q[:, 2] if dim == 3 else ang0 + spin0 * 0.0
        if rec_spin.shape[0]:
            rec_spin[0] = v[:, 2] if dim == 3 else spin0
        frame, next_rec = 1, every
    pos_state = np.array([frame, next_rec], dtype=np.int64)
    prog_every = max(1, -(-total // progress_calls))
    # Chunks of about CHUNK_S of work (the first guessed from a disk-step cost of 0.1 us, then measured),
    # ending on the progress points: the state lives in the arrays, so chunking does not change a bit.
    chunk = max(1, int(CHUNK_S / 1e-7 / max(m, 1)))
    k = 0
    while k < total:
        k1 = min(total, k + chunk)
        if pos_state[0] == rec.size:  # the buffer is full: hand it on (streaming) and write from row 0
            rec.flush(rec.size)
            pos_state[0] = 0
        k1 = min(k1, int(pos_state[1]) + (rec.size - 1 - int(pos_state[0])) * every)  # at most a buffer's frames
        if progress is not None:
            k1 = min(k1, (k // prog_every + 1) * prog_every)
        t0 = time.perf_counter()
        with signals_held():
            k_done, code, disk, partner, value, lay.pi, lay.pj, lay.pstate, lay.fbuf = lay.kernels.run_verlet(
                k, k1, dt, q, v, a, lay.system, lay.offsets, lay.radius, lay.uniform_r, lay.inv_m, lay.inv_i,
                lay.inner, lay.escape2, lay.max_depth, lay.drive, lay.omega, lay.cn, lay.ct, lay.skin, lay.ref,
                lay.nl, lay.pi, lay.pj, lay.pstate, lay.wstate, lay.fbuf, lay.qc, lay.dc,
                config.check_every, every, pos_state, rec_pos, rec_vel, rec_ang, rec_spin, ang0, spin0)
        spent = time.perf_counter() - t0
        if k1 - k == chunk:  # a full chunk: aim the next at CHUNK_S (at most 4x longer)
            chunk = max(1, min(4 * chunk, int(chunk * CHUNK_S / max(spent, 1e-6))))
        if code:
            fail(int(k_done), int(disk), lay.message(int(code), int(disk), int(partner), float(value)))
        k = k1
        if progress is not None and k % prog_every == 0:
            progress(k / total)
    wall = time.perf_counter() - wall0
    rec.flush(int(pos_state[0]))
    if progress is not None and total % prog_every:
        progress(1.0)
    return {"wall_s": wall, "wall0": wall0, "neighbour_builds": lay.builds, "spins_integrated": dim == 3}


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

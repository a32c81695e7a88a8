"""Fixed-step integrators for second-order equations q'' = a(t, q, q'), selected by name.

An integrator never knows which force it integrates: it is handed a function ``accel(t, q, v) -> a``
(arrays of any common shape) and only calls it. Translation and rotation are integrated together by
stacking (x, y, angle) columns into ``q``. Every call is a *trial* evaluation (Gear-5's start evaluates at
t0 and t0 +- dt): a force with per-contact state (e.g. a tangential spring) must not change it there; the
engine loop calls the force's ``commit()`` after each accepted :meth:`Integrator.step`, whose one
evaluation (at the new time) is the one committed.

The whole state of an integrator is one array ``R`` of shape ``(k, *q.shape)``; the one-step map is linear
for a linear force, which :mod:`reference_dem.dem.stability` uses to compute the amplification matrix (and so
the stability limit) by calling :meth:`step` itself on the test problem q'' = -w0^2 q - c q'.

Every operation is elementwise numpy (no BLAS, no reductions), so each element of a batched run is
computed with exactly the same floating-point operations as the same element run alone.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

Accel = Callable[[float, np.ndarray, np.ndarray], np.ndarray]

#: Gear corrector coefficients for second-order equations, 6 values r0..r5 (Allen & Tildesley, 1987,
#: "Computer Simulation of Liquids", Table E.2). c0 = 3/16 is the value for position-only forces; with
#: velocity-dependent forces (our dashpots and tangential viscosity) Allen & Tildesley recommend 3/20,
#: which is what ``gear5`` uses. ``gear5_316`` keeps 3/16 for comparison.
GEAR5_C_VELOCITY = (3.0 / 20.0, 251.0 / 360.0, 1.0, 11.0 / 18.0, 1.0 / 6.0, 1.0 / 60.0)
GEAR5_C_POSITION = (3.0 / 16.0, 251.0 / 360.0, 1.0, 11.0 / 18.0, 1.0 / 6.0, 1.0 / 60.0)
#: Gear's predictor on the scaled derivatives r_0..r_5: P[k, m] = C(m, k) for m >= k (a Taylor step).
_PASCAL = np.array([[math.comb(m, k) for m in range(6)] for k in range(6)], dtype=float)


class Integrator:
    """Base class: state ``R`` (k, *shape), step counter ``k``, time ``t = t0 + k dt``."""

    name = "base"
    n_state = 0

    def __init__(self, accel: Accel, dt: float):
        self.accel = accel
        self.dt = float(dt)
        self.t0 = 0.0
        self.k = 0
        self.R: np.ndarray | None = None

    @property
    def t(self) -> float:
        return self.t0 + self.k * self.dt

    def start(self, t0: float, q: np.ndarray, v: np.ndarray) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def step(self) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    @property
    def q(self) -> np.ndarray:
        return self.R[0]

    @property
    def v(self) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError


class VelocityVerlet(Integrator):
    """Velocity Verlet, second order, state (q, v, a).

    With velocity-dependent forces the new acceleration is evaluated at the new position and at the
    *predicted* velocity ``v_n + dt a_n`` (an explicit Euler predictor, O(dt^2) accurate), then
    ``v_{n+1} = v_n + dt (a_n + a_{n+1}) / 2``. (Using the half-step velocity instead would make the
    dashpot forces first-order accurate only.) The stored ``a`` is therefore an independent state
    variable, and the one-step map is 3x3 per degree of freedom.
    """

    name = "verlet"
    n_state = 3

    def start(self, t0, q, v):
        self.t0, self.k = float(t0), 0
        q = np.array(q, dtype=float)
        v = np.array(v, dtype=float)
        a = np.asarray(self.accel(self.t0, q, v), dtype=float)
        self.R = np.stack([q, v, a])

    @property
    def v(self):
        return self.R[1]

    def step(self):
        dt = self.dt
        q, v, a = self.R[0], self.R[1], self.R[2]
        q += dt * v + (0.5 * dt * dt) * a
        vp = v + dt * a
        self.k += 1
        a_new = self.accel(self.t, q, vp)
        v += (0.5 * dt) * (a + a_new)
        a[...] = a_new


class Gear5(Integrator):
    """Gear predictor-corrector of 5th order for q'' = a (6 scaled derivatives r_k = dt^k q^(k) / k!).

    Predict with the Pascal matrix (Taylor series), evaluate ``a`` at the predicted position and the
    predicted velocity ``r1 / dt``, correct every r_k by ``c_k * (a dt^2/2 - r2_pred)``. Higher derivatives
    start at zero.
    """

    name = "gear5"
    n_state = 6
    coefficients = GEAR5_C_VELOCITY
    #: Estimate r3, r4 at the start from two extra force calls (True) or start them at zero (False).
    start_derivatives = True

    def start(self, t0, q, v):
        self.t0, self.k = float(t0), 0
        dt = self.dt
        q = np.array(q, dtype=float)
        v = np.array(v, dtype=float)
        a = np.asarray(self.accel(self.t0, q, v), dtype=float)
        self.R = np.zeros((6,) + q.shape)
        self.R[0] = q
        self.R[1] = dt * v
        self.R[2] = (0.5 * dt * dt) * a
        if self.start_derivatives:
            # q''' and q'''' from central differences of a along the Taylor-predicted path at t0 -+ dt.
            # Starting them at zero leaves an O(dt^2) global error whenever q'''(0) != 0 (e.g. a dashpot
            # already compressed), which hides the method's order on smooth problems.
            h = dt
            ap = np.asarray(self.accel(self.t0 + h, q + h * v + (0.5 * h * h) * a, v + h * a), dtype=float)
            am = np.asarray(self.accel(self.t0 - h, q - h * v + (0.5 * h * h) * a, v - h * a), dtype=float)
            self.R[3] = (dt**3 / 6.0) * (ap - am) / (2 * h)
            self.R[4] = (dt**4 / 24.0) * (ap - 2 * a + am) / (h * h)

    @property
    def v(self):
        return self.R[1] / self.dt

    @property
    def _c(self) -> np.ndarray:
        return np.asarray(self.coefficients, dtype=float)

    def step(self):
        R = self.R
        # Pascal-matrix predictor r_k <- sum_{m>=k} C(m, k) r_m, and the corrector r_k += c_k (a dt^2/2 - r_2),
        # each as one array operation over the 6 derivatives (the numpy path is bound by per-call overhead at
        # the small N it serves: 15 + 6 separate row updates cost more than the force evaluation's arithmetic).
        flat = R.reshape(6, -1)
        flat[...] = _PASCAL @ flat
        self.k += 1
        dt = self.dt
        a = self.accel(self.t, R[0], R[1] * (1.0 / dt))
        corr = (0.5 * dt * dt) * a - R[2]
        flat += np.multiply.outer(self._c, corr.reshape(-1))


class Gear5Position(Gear5):
    """Gear 5 with c0 = 3/16 (Allen & Tildesley's value for forces independent of velocity)."""

    name = "gear5_316"
    coefficients = GEAR5_C_POSITION


#: Integrators by name (the engine config's ``integrator`` field).
INTEGRATORS: dict[str, type[Integrator]] = {
    cls.name: cls for cls in (VelocityVerlet, Gear5, Gear5Position)
}


def make_integrator(name: str, accel: Accel, dt: float) -> Integrator:
    try:
        cls = INTEGRATORS[name]
    except KeyError:
        raise ValueError(f"unknown integrator {name!r}; known: {sorted(INTEGRATORS)}") from None
    return cls(accel, dt)

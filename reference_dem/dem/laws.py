"""Contact laws of the soft-disk engine as named, registered pieces (``NORMAL_LAWS``, ``TANGENTIAL_LAWS``). CGS.

Conventions (one contact row: a disk i and a partner j, another disk or the wall; see :mod:`.contact`):
``n`` is the unit normal from j to i, ``t = z x n = (-n_y, n_x)``, ``xi > 0`` the overlap [cm],
``vn = (v_i - v_j) . n`` [cm/s] and ``vt = (v_i - v_j) . t - R_i W_i - R_j W_j`` [cm/s] the relative
*surface* velocity at the contact point (the wall: v_j = v_d(t), W_j = 0, infinite mass). A law returns the
normal force ``fn`` [dyn] on i along n and the tangential force ``ft`` [dyn] on i along t (= F_T); i gets
``fn n + ft t`` and torque ``-R_i ft``, j the opposite force and torque ``-R_j ft``.

Each law is a **pointwise function** of plain floats (overlap, velocities, per-contact coefficients, state)
built from arithmetic, ``np.abs``, ``np.sqrt``, ``np.minimum``, ``np.maximum`` only: numpy lifts it over the
contact arrays (the engine's path) and ``numba.njit`` can compile the same function for a scalar kernel
(``law.pointwise``). Around it a small class declares

* ``params``: the names of its per-contact coefficients and :meth:`coefficients` their values for a
  contact of ``kind`` "disk" or "wall" of a Scene under a DemConfig;
* :meth:`force`: the numpy wrapper (``coef(name)`` gives a coefficient for the current contacts, a float
  when uniform or an array);
* :meth:`stability`: its linear test problems and dt limits for the engine's guard (:mod:`.stability`);
* per-contact state (stateful laws only): every force evaluation is a *trial* that leaves the state
  unchanged; :meth:`commit` (called by the engine after each accepted step) stores the last trial; rows
  are remapped through the neighbour list's old->new map on each rebuild (:meth:`remap`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np

from .stability import NORMAL_MARGIN, dt_limit

Coef = Callable[[str], Any]


# ---- pointwise laws (numpy arrays or scalars) -----------------------------------------------------------
def spring_dashpot(xi, vn, y, c_n):  # noqa: ANN001, ANN201 - floats or arrays
    """Paper's normal force Y xi - m_eff gamma_N vn [dyn] (``c_n = m_eff gamma_N`` [g/s]); may be < 0."""
    return y * xi - c_n * vn


def spring_dashpot_clipped(xi, vn, y, c_n):  # noqa: ANN001, ANN201
    """The same, clipped >= 0 (no attraction at the end of a contact)."""
    return np.maximum(y * xi - c_n * vn, 0.0)


def viscous_coulomb(vt, fn, c_t, mu):  # noqa: ANN001, ANN201
    """Paper's tangential force -sign(vt) min(c_t |vt|, mu |fn|) [dyn] (``c_t = m_eff gamma_T`` [g/s]).

    Written as a clamp of -c_t vt to [-cap, cap], which is the same number exactly.
    """
    cap = mu * np.abs(fn)
    return np.minimum(np.maximum(-c_t * vt, -cap), cap)


# ---- registered classes ------------------------------------------------------------------------------
class Law:
    """Base of the registered laws (see the module docstring). Stateless unless ``stateful``."""

    name: ClassVar[str] = ""
    params: ClassVar[tuple[str, ...]] = ()
    stateful: ClassVar[bool] = False

    def __init__(self, config: Any = None):
        self.config = config

    @classmethod
    def coefficients(cls, scene: Any, config: Any, kind: str) -> dict[str, float]:  # pragma: no cover
        raise NotImplementedError

    # per-contact state (no-ops for stateless laws)
    def start(self, rows: int) -> None:
        """Rows of the (new) contact candidate list, before the first evaluation."""

    def remap(self, old_row: np.ndarray) -> None:
        """After a neighbour rebuild: ``old_row[k]`` is the old row of new row k, or -1 if new."""

    def commit(self) -> None:
        """Store the last trial evaluation's state (called after each accepted step)."""


class SpringDashpot(Law):
    """The paper's normal law F_N = Y xi - m_eff gamma_N v_n (``clip_attraction``: max(F_N, 0))."""

    name = "spring_dashpot"
    params = ("y", "c_n")

    def __init__(self, config: Any = None):
        super().__init__(config)
        clip = bool(getattr(config, "clip_attraction", False))
        self.pointwise = spring_dashpot_clipped if clip else spring_dashpot

    @classmethod
    def coefficients(cls, scene, config, kind):
        return {"y": scene.stiffness, "c_n": scene.m_eff(kind) * scene.gamma_n}

    def force(self, xi: np.ndarray, vn: np.ndarray, coef: Coef) -> np.ndarray:
        return self.pointwise(xi, vn, coef("y"), coef("c_n"))

    @classmethod
    def stability(cls, scene, config, integrator: str, dt: float) -> tuple[dict, dict[str, float]]:
        """Per kind: m_eff, omega0 = sqrt(Y/m_eff), contact time, t_c/dt and the dt limit of the test
        problem q'' = -omega0^2 q - gamma_N q'; the guard keeps NORMAL_MARGIN on it (multi-contact)."""
        kinds = {}
        for kind in ("disk", "wall"):
            m_eff = scene.m_eff(kind)
            w0 = math.sqrt(scene.stiffness / m_eff)
            tc = scene.contact_time(kind)
            kinds[kind] = {"m_eff": m_eff, "omega0": w0, "contact_time": tc, "tc_over_dt": tc / dt,
                           "dt_limit": dt_limit(integrator, w0, scene.gamma_n)}
        # A disk squeezed by several neighbours sees a stiffer spring than one isolated contact: the N = 37
        # pack blew up at 0.71-0.89 of the isolated limit (studies/results/stress.md), hence the margin.
        return kinds, {f"normal_{k}": NORMAL_MARGIN * v["dt_limit"] for k, v in kinds.items()}


class ViscousCoulomb(Law):
    """The paper's tangential law (Haff & Werner): F_T = -sign(v_rel) min(m_eff gamma_T |v_rel|, mu |F_N|)."""

    name = "viscous"
    params = ("c_t", "mu")
    pointwise = staticmethod(viscous_coulomb)

    @classmethod
    def coefficients(cls, scene, config, kind):
        return {"c_t": scene.m_eff(kind) * scene.gamma_t, "mu": scene.mu_disk if kind == "disk" else scene.mu_wall}

    @classmethod
    def active(cls, scene, config) -> bool:
        """Whether a contact of ``scene`` can exert a tangential force (else spins are not integrated)."""
        return scene.gamma_t > 0 and (scene.mu_disk > 0 or scene.mu_wall > 0)

    def force(self, vt: np.ndarray, fn: np.ndarray, coef: Coef, rows: np.ndarray) -> np.ndarray:
        return viscous_coulomb(vt, fn, coef("c_t"), coef("mu"))

    @classmethod
    def stability(cls, scene, config, integrator: str, dt: float) -> tuple[dict, dict[str, float]]:
        """The slip velocity of a disk on the wall or of a disk pair decays at gamma_T (1 + 1/k), k = I/(m r^2)
        (test problem q'' = -gamma_T (1 + 1/k) q'); no margin: the Coulomb cap bounds it."""
        friction = cls.active(scene, config)
        rate_t = scene.gamma_t * (1.0 + 1.0 / scene.inertia_factor)
        section = {
            "law": cls.name,
            "active": friction,
            "slip_decay_rate": rate_t,
            "euler_limit": 2.0 / rate_t if rate_t > 0 else math.inf,
            "dt_limit": dt_limit(integrator, 0.0, rate_t) if friction else math.inf,
        }
        return section, {"tangential_viscous": section["dt_limit"]}


#: Normal laws by name.
NORMAL_LAWS: dict[str, type[Law]] = {cls.name: cls for cls in (SpringDashpot,)}
#: The normal law the engine uses (the only one so far; a DemConfig field once there is a second).
NORMAL_LAW = "spring_dashpot"
#: Tangential laws by name (``DemConfig.tangential``).
TANGENTIAL_LAWS: dict[str, type[Law]] = {cls.name: cls for cls in (ViscousCoulomb,)}


def tangential_law(name: str) -> type[Law]:
    try:
        return TANGENTIAL_LAWS[name]
    except KeyError:
        raise ValueError(f"unknown tangential law {name!r}; known: {sorted(TANGENTIAL_LAWS)}") from None

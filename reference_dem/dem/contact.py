"""The paper's soft-disk contact law (Scherer et al. 1996, eqs. force-meff) on flat batched arrays. CGS.

For a contact between disk i and j (or the wall), with n the unit normal pointing from j to i (from the
wall contact point to the disk centre, for the wall), t = z x n = (-n_y, n_x), and overlap xi > 0:

    F_N = Y xi - m_eff gamma_N v_n,          v_n = (v_i - v_j) . n
    v_rel = (v_i - v_j) . t - R_i W_i - R_j W_j     (relative *surface* velocity at the contact point)
    F_T = -sign(v_rel) min(m_eff gamma_T |v_rel|, mu |F_N|)
    force on i: F_N n + F_T t, on j the opposite; torque on i: -R_i F_T, on j: -R_j F_T (R x F).

The paper writes ``+ R_i W_i + R_j W_j`` and ``sign(v_rel)``: with counterclockwise spins W and the t
above, the surface velocity of i at the contact point is v_i - R_i W_i t, hence our signs. The power of
the tangential force is then F_T v_rel <= 0 (it opposes sliding; tests/test_dem_contact.py checks it).
The wall is the dish's inner circle (radius R_d) about the dish centre x_d(t), moving with v_d(t), of
infinite mass (m_eff = m), no spin, the Scene's ``mu_wall``; overlap xi = |r_i - x_d| + r - R_d.

``clip_attraction`` replaces F_N by max(F_N, 0) (the Coulomb bound then uses the clipped F_N).
"""

from __future__ import annotations

import math

import numpy as np

from .neighbours import NeighbourList

#: Largest plausible closing speed of a contact, in units of the drive speed A w [-]: a disk thrown back by
#: the wall at up to (1+e) A w, with margin (3), meeting another head-on (2).
PLAUSIBLE_CLOSING_FACTOR = 2 * 3.0


def impact_depth(scene) -> float:
    """Overlap [cm] an undamped contact of ``scene`` reaches at the plausible closing speed: v sqrt(m / Y).

    Soft disks legitimately overlap this deep (e.g. Y = 1e4 dyn/cm, m = 0.5 g, A w = 19 cm/s: a quarter of
    a radius in a single wall impact), so the deep-overlap guard never stops a run short of it.
    """
    speed = PLAUSIBLE_CLOSING_FACTOR * scene.amplitude * scene.omega
    return speed * math.sqrt(scene.mass / scene.stiffness)


def _uniform(values: np.ndarray):
    """A Python float if every entry is equal (cheaper scalar arithmetic), else the array."""
    values = np.asarray(values, dtype=float)
    if values.size and np.all(values == values[0]):
        return float(values[0])
    return values


def _take(p, idx):
    return p if isinstance(p, float) else p[idx]


class ContactForces:
    """Accelerations a(t, q, v) of a batch of systems; q, v have columns (x, y[, angle]).

    Built from a list of Scenes; disks of system s occupy rows offsets[s]:offsets[s+1].
    """

    def __init__(self, scenes, *, clip_attraction: bool = False, skin: float = 0.15,
                 max_overlap_fraction: float = 0.2):
        self.scenes = list(scenes)
        ns = np.array([sc.n for sc in self.scenes])
        self.n_systems = len(self.scenes)
        self.offsets = np.concatenate([[0], np.cumsum(ns)])
        self.m = int(self.offsets[-1])
        self.system = np.repeat(np.arange(self.n_systems), ns)

        def per_disk(fn):
            return np.repeat(np.array([float(fn(sc)) for sc in self.scenes]), ns)

        sysd = per_disk
        self.radius = _uniform(sysd(lambda s: s.disk_radius))
        self.mass = _uniform(sysd(lambda s: s.mass))
        self.inertia = _uniform(sysd(lambda s: s.inertia))
        self.inv_mass = _uniform(1.0 / sysd(lambda s: s.mass))
        self.inv_inertia = _uniform(1.0 / sysd(lambda s: s.inertia))
        self.Y = _uniform(sysd(lambda s: s.stiffness))
        self.meff_disk = _uniform(sysd(lambda s: s.m_eff_disk))
        self.meff_gn_disk = _uniform(sysd(lambda s: s.m_eff_disk * s.gamma_n))
        self.meff_gt_disk = _uniform(sysd(lambda s: s.m_eff_disk * s.gamma_t))
        self.m_gn_wall = _uniform(sysd(lambda s: s.m_eff_wall * s.gamma_n))
        self.m_gt_wall = _uniform(sysd(lambda s: s.m_eff_wall * s.gamma_t))
        self.mu_disk = _uniform(sysd(lambda s: s.mu_disk))
        self.mu_wall = _uniform(sysd(lambda s: s.mu_wall))
        self.rsum = _uniform(sysd(lambda s: 2 * s.disk_radius))
        self.dish_radius = _uniform(sysd(lambda s: s.dish_radius))
        inner = sysd(lambda s: s.dish_radius - s.disk_radius)
        self.inner = _uniform(inner)
        self.inner2 = _uniform(inner * inner)
        self.escape2 = _uniform(sysd(lambda s: s.dish_radius) ** 2)
        #: Deepest overlap first_bad accepts [cm]: max_overlap_fraction * disk radius, or, if larger, the
        #: overlap a plausible impact reaches in a soft scene (:func:`impact_depth`).
        self.max_overlap_fraction = float(max_overlap_fraction)
        self.max_depth = _uniform(
            np.maximum(self.max_overlap_fraction * sysd(lambda s: s.disk_radius), sysd(impact_depth))
        )
        #: Spins are integrated only if some contact can exert a tangential force.
        self.friction = any(sc.gamma_t > 0 and (sc.mu_disk > 0 or sc.mu_wall > 0) for sc in self.scenes)
        self.clip = bool(clip_attraction)
        # Drive: x_d = (A cos wt, sense A sin wt), v_d = A w (-sin wt, sense cos wt).
        omegas = sorted({sc.omega for sc in self.scenes})
        self.omegas = omegas
        self.omega_index = np.repeat(np.array([omegas.index(sc.omega) for sc in self.scenes]), ns)
        self.A = sysd(lambda s: s.amplitude)
        self.sA = sysd(lambda s: s.sense * s.amplitude)
        self.Aw = sysd(lambda s: s.amplitude * s.omega)
        self.sAw = sysd(lambda s: s.sense * s.amplitude * s.omega)
        half = max(sc.dish_radius for sc in self.scenes) + float(np.max(self.radius))
        self.neighbours = NeighbourList(self.system, self.n_systems, self.radius, half, skin)
        self.evaluations = 0

    # ---- drive ------------------------------------------------------------------------------------
    def dish(self, t: float):
        """Per-disk dish centre (xd, yd) and velocity (vxd, vyd) at time t (arrays (M,))."""
        if len(self.omegas) == 1:
            w = self.omegas[0]
            c, s = math.cos(w * t), math.sin(w * t)
        else:
            cs = np.array([math.cos(w * t) for w in self.omegas])[self.omega_index]
            sn = np.array([math.sin(w * t) for w in self.omegas])[self.omega_index]
            c, s = cs, sn
        return self.A * c, self.sA * s, -self.Aw * s, self.sAw * c

    # ---- forces -----------------------------------------------------------------------------------
    def __call__(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        self.evaluations += 1
        m = self.m
        qx, qy = q[:, 0], q[:, 1]
        vx, vy = v[:, 0], v[:, 1]
        fric = self.friction
        w = v[:, 2] if fric else None
        xd, yd, vxd, vyd = self.dish(t)
        rx, ry = qx - xd, qy - yd
        nl = self.neighbours
        if m > 1:
            nl.update(rx, ry)
        fx = np.zeros(m)
        fy = np.zeros(m)
        tq = np.zeros(m) if fric else None
        # ---- disk-disk ----
        pi, pj = nl.i, nl.j
        if pi.size:
            dq = q[pi] - q[pj]
            dx, dy = dq[:, 0], dq[:, 1]
            r2 = dx * dx + dy * dy
            rs = _take(self.rsum, pi)
            c = np.flatnonzero(r2 < rs * rs)
            if c.size:
                i, j = pi[c], pj[c]
                dist = np.sqrt(r2[c])
                nx, ny = dx[c] / dist, dy[c] / dist
                xi = (rs if isinstance(rs, float) else rs[c]) - dist
                vi, vj = v[i], v[j]
                dv = vi - vj
                dvx, dvy = dv[:, 0], dv[:, 1]
                fn = _take(self.Y, i) * xi - _take(self.meff_gn_disk, i) * (dvx * nx + dvy * ny)
                if self.clip:
                    fn = np.maximum(fn, 0.0)
                idx = np.concatenate((i, j))
                if fric:
                    ri = _take(self.radius, i)
                    if isinstance(ri, float):
                        vt = dvy * nx - dvx * ny - ri * (vi[:, 2] + vj[:, 2])
                    else:
                        vt = dvy * nx - dvx * ny - ri * vi[:, 2] - _take(self.radius, j) * vj[:, 2]
                    # -sign(vt) min(k |vt|, cap) == -clamp(k vt, -cap, cap), exactly.
                    cap = _take(self.mu_disk, i) * np.abs(fn)
                    ft = np.minimum(np.maximum(_take(self.meff_gt_disk, i) * vt, -cap), cap)
                    px = fn * nx + ft * ny
                    py = fn * ny - ft * nx
                    # torque -r F_T on both disks; here ft holds -F_T.
                    if isinstance(ri, float):
                        tq += np.bincount(idx, np.concatenate((ft, ft)), m) * ri
                    else:
                        tq += np.bincount(idx, np.concatenate((ri * ft, _take(self.radius, j) * ft)), m)
                else:
                    px = fn * nx
                    py = fn * ny
                fx += np.bincount(idx, np.concatenate((px, -px)), m)
                fy += np.bincount(idx, np.concatenate((py, -py)), m)
        # ---- disk-wall ----
        d2 = rx * rx + ry * ry
        c = np.flatnonzero(d2 > self.inner2)
        if c.size:
            dist = np.sqrt(d2[c])
            nx, ny = -rx[c] / dist, -ry[c] / dist
            xi = dist - _take(self.inner, c)
            dvx = vx[c] - _take(vxd, c)
            dvy = vy[c] - _take(vyd, c)
            fn = _take(self.Y, c) * xi - _take(self.m_gn_wall, c) * (dvx * nx + dvy * ny)
            if self.clip:
                fn = np.maximum(fn, 0.0)
            if fric:
                r = _take(self.radius, c)
                vt = dvy * nx - dvx * ny - r * w[c]
                cap = _take(self.mu_wall, c) * np.abs(fn)
                ft = np.minimum(np.maximum(_take(self.m_gt_wall, c) * vt, -cap), cap)  # = -F_T
                fx[c] += fn * nx + ft * ny
                fy[c] += fn * ny - ft * nx
                tq[c] += r * ft
            else:
                fx[c] += fn * nx
                fy[c] += fn * ny
        a = np.empty_like(q)
        a[:, 0] = fx * self.inv_mass
        a[:, 1] = fy * self.inv_mass
        if fric:
            a[:, 2] = tq * self.inv_inertia
        return a

    # ---- safety ------------------------------------------------------------------------------------
    def first_bad(self, t: float, q: np.ndarray, v: np.ndarray):
        """(disk index, reason) of the first non-finite, escaped or deeply overlapping disk, or None.

        Deep overlap: a disk-wall or disk-disk (neighbour-list pairs) overlap deeper than
        ``max_overlap_fraction`` of the disk radius.
        """
        bad = ~(np.isfinite(q).all(1) & np.isfinite(v).all(1))
        if bad.any():
            return int(np.flatnonzero(bad)[0]), "non-finite state (NaN/inf)"
        xd, yd, _, _ = self.dish(t)
        rx, ry = q[:, 0] - xd, q[:, 1] - yd
        out = rx * rx + ry * ry > self.escape2
        if out.any():
            return int(np.flatnonzero(out)[0]), "disk left the dish by more than its radius"
        frac = self.max_overlap_fraction
        deep = np.sqrt(rx * rx + ry * ry) - self.inner - self.max_depth
        if (deep > 0).any():
            k = int(np.flatnonzero(deep > 0)[0])
            depth = float(deep[k] + _take(self.max_depth, k))
            return k, (
                f"disk-wall overlap {depth:.4g} cm ({depth / _take(self.radius, k):.3g} r) deeper than "
                f"max_overlap_fraction*radius = {_take(self.max_depth, k):.4g} cm (max_overlap_fraction={frac:g})"
            )
        nl = self.neighbours
        if self.m > 1 and nl.ref is None:
            nl.update(rx, ry)
        pi, pj = nl.i, nl.j
        if pi.size:
            d = q[pi, :2] - q[pj, :2]
            depth = _take(self.rsum, pi) - np.sqrt((d * d).sum(1))
            over = np.flatnonzero(depth > _take(self.max_depth, pi))
            if over.size:
                c = int(over[0])
                i, j, dep = int(pi[c]), int(pj[c]), float(depth[c])
                lim = _take(self.max_depth, i)
                return i, (
                    f"disk-disk overlap {dep:.4g} cm ({dep / _take(self.radius, i):.3g} r) with disk "
                    f"{j - int(self.offsets[self.system[j]])} deeper than max_overlap_fraction*radius = "
                    f"{lim:.4g} cm (max_overlap_fraction={frac:g})"
                )
        return None

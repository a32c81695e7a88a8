"""Driver of the compiled floor (:mod:`.floor`): the batch's arrays from the numpy floor's own coefficients, the
Verlet loop in chunks with signals held (as :mod:`.engine`), and the numpy floor's records and messages. CGS."""

from __future__ import annotations

import time

import numpy as np

from ...errors import SimulationError
from ...floor_contact import add_batch
from ..contact import guard_depth
from ..floor import floor_records
from .engine import CHUNK_S, signals_held
from .floor_build import floor_kernels, law_set
from .kernels import dish_all


def layout(config, forces) -> dict:
    """The kernels' arrays (module docstring of :mod:`.floor`) for the batch of ``forces`` (a FloorForces)."""
    m, n_sys = forces.m, forces.n_systems
    co = np.zeros((3, 6, m))
    names = ("y", "c_n", "c_t", "mu", "k_t")
    for kind, source in enumerate((forces._kind_coef["disk"], forces._kind_coef["wall"], forces._floor_coef)):
        for p, name in enumerate(names):
            if name in source:
                co[kind, p] = source[name]
        co[kind, 5] = forces.radius_d
    roll = forces._roll
    ro = np.zeros((3, m))
    ro[0], ro[1], ro[2] = roll["k"], roll["c"], roll["mu"]
    # The neighbour list (compiled.floor's docstring): room for ~8 listed pairs a sphere (a dish holds ~3 touching
    # ones and the skin adds a few); build_pairs reallocates if more are listed.
    cap = max(16, 8 * m)
    states = tuple(np.zeros((m, 4)) for _ in range(6))
    return {"co": co, "ro": ro, "states": states, "offsets": forces.offsets.astype(np.int64),
            "pi": np.zeros(cap, dtype=np.int64), "pj": np.zeros(cap, dtype=np.int64), "pst": np.zeros((2, cap, 4)),
            "ref": np.zeros((m, 2)), "nl": np.zeros(3, dtype=np.int64), "skin": float(config.skin),
            "inv_m": forces._inv6[:, 0].copy(), "inv_i": forces._inv6[:, 3].copy(),
            "inner": np.broadcast_to(forces.inner, (m,)).astype(float).copy(),
            "escape2": np.broadcast_to(forces.escape2, (m,)).astype(float).copy(),
            "max_depth": np.array([guard_depth(sc, config.max_overlap_fraction) for sc in forces.scenes
                                   ])[forces.system].astype(float),
            "drive": np.ascontiguousarray(forces._drive), "omega": np.array([sc.omega for sc in forces.scenes]),
            "radius": forces.radius_d.astype(float).copy(), "n_systems": n_sys}


def run_compiled(scene_list, config, sched, forces, q0, v0, rec, progress, progress_calls: int, contacts) -> dict:
    """The compiled floor's run: the same return value as the numpy floor's (``floor_run.run``); the recorded
    frames' heights go to ``contacts`` (one :class:`reference_dem.floor_contact.FloorContact` per system)."""
    accel, guard, step, update_list = floor_kernels(*law_set(forces.normal, forces.tangential, config, forces.friction))
    lay = layout(config, forces)
    m, dt = forces.m, config.dt
    q, v = np.ascontiguousarray(q0), np.ascontiguousarray(v0)
    a, anew, vp = np.zeros((m, 6)), np.zeros((m, 6)), np.zeros((m, 6))
    qc = q.copy()
    dc = np.ascontiguousarray(forces._drive_rows(0.0)[:, :2])
    states, parity = lay["states"], np.zeros(1, dtype=np.int64)

    def fail(k: int, q: np.ndarray, v: np.ndarray) -> None:
        bad = forces.first_bad(k * dt, q, v)  # the numpy floor's message for the same state
        disk, why = bad if bad is not None else (0, "the compiled floor's guard stopped the run")
        s = int(forces.system[disk])
        raise SimulationError(why, system=s, disk=disk - int(forces.offsets[s]), time=k * dt)

    keep_3d = rec.acc is None
    # z and the spin vectors in the recorder's rows (a chunk when streaming, every frame otherwise): the heights
    # go to the floor-contact record at each flush, and are the Trajectory's z where every frame is kept.
    rec_z = np.empty((rec.size, m))
    rec_w = np.empty((rec.size, m, 3))

    def flush(rows: int) -> None:
        add_batch(contacts, forces.offsets, rec_z[:rows])
        rec.flush(rows)
    rec_pos = rec.pos
    rec_vel = rec.vel if rec.vel is not None else np.empty((0, m, 2))
    rec_ang = rec.angle if rec.angle is not None else np.empty((0, m))
    rec_spin = rec.spin if rec.spin is not None else np.empty((0, m))
    top, bottom = q[:, 2].copy(), q[:, 2].copy()
    airborne = np.zeros(m, dtype=np.int64)
    wall0 = time.perf_counter()
    nl, skin = lay["nl"], lay["skin"]
    with signals_held():  # a trial: written into the new half of the state, not committed
        dish = np.empty((len(lay["omega"]), 4))
        dish_all(0.0, lay["drive"], lay["omega"], dish)
        pi, pj, pst = update_list(q, lay["offsets"], lay["radius"], dish, skin, lay["ref"], nl, lay["pi"], lay["pj"],
                                  lay["pst"], parity)
        accel(q, v, a, lay["offsets"], lay["inv_m"], lay["inv_i"], lay["inner"], dish, pi, pj, nl, lay["co"],
              lay["ro"], dt, qc, dc, pst[0], pst[1], *states)
        code = guard(0.0, q, v, lay["offsets"], lay["drive"], lay["omega"], lay["escape2"], lay["inner"],
                     lay["max_depth"], lay["radius"], pi, pj, nl[0])[0]
    if code:
        fail(0, q, v)
    total, every = sched.total_steps, sched.sample_every
    pos_state = np.array([0, sched.settle_steps, 0], dtype=np.int64)
    if sched.settle_steps == 0:
        rec_pos[0] = q[:, :2]
        if rec_vel.shape[0]:
            rec_vel[0] = v[:, :2]
        if rec_ang.shape[0]:
            rec_ang[0] = q[:, 5]
        if rec_spin.shape[0]:
            rec_spin[0] = v[:, 5]
        rec_z[0], rec_w[0] = q[:, 2], v[:, 3:]
        pos_state[:] = (1, every, 1)
    prog_every = max(1, -(-total // progress_calls))
    chunk = max(1, int(CHUNK_S / 1e-6 / max(m, 1)))
    k = 0
    while k < total:
        if pos_state[0] == rec.size:  # the buffer is full: hand it on (streaming) and write from row 0
            flush(rec.size)
            pos_state[0] = pos_state[2] = 0  # [2]: the kernel's row of rec_z, rec_w (the same rows)
        k1 = min(total, k + chunk)
        if progress is not None:
            k1 = min(k1, (k // prog_every + 1) * prog_every)
        t0 = time.perf_counter()
        with signals_held():
            k_done, code, _, _, _, pi, pj, pst = step(
                k, k1, dt, q, v, a, anew, vp, lay["offsets"], lay["inv_m"], lay["inv_i"], lay["inner"], lay["escape2"],
                lay["max_depth"], lay["radius"], lay["drive"], lay["omega"], skin, lay["ref"], nl, pi, pj, pst,
                lay["co"], lay["ro"], qc, dc, states, parity, config.check_every, every, pos_state, rec_pos, rec_vel,
                rec_ang, rec_spin, rec_z, rec_w, top, bottom, airborne)
        if code:
            fail(int(k_done), q, v)
        if k_done - k == chunk:  # a full chunk: aim the next at CHUNK_S (at most 4x longer)
            chunk = max(1, min(4 * chunk, int(chunk * CHUNK_S / max(time.perf_counter() - t0, 1e-6))))
        k = int(k_done)
        if progress is not None and k % prog_every == 0:
            progress(k / total)
    wall = time.perf_counter() - wall0
    flush(int(pos_state[0]))
    if progress is not None and total % prog_every:
        progress(1.0)
    return {"wall_s": wall, "wall0": wall0, "neighbour_builds": int(nl[1]), "spins_integrated": True,
            "floor": floor_records(scene_list, config, forces, top, bottom, airborne, total),
            "z": rec_z if keep_3d else None, "spin_xyz": rec_w if keep_3d else None}

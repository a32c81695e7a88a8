"""The stepping loop of the soft engine on a floor (:mod:`.floor`), its 3-D start and its per-run floor record. CGS.

What :func:`reference_dem.dem.engine.simulate` calls for ``DemConfig(floor=True)``: the numpy path's loop with
six columns per sphere (:class:`.floor.FloorForces`). Every step it keeps each sphere's highest and lowest
centre, so a run reports its hops and its deepest floor penetration (``Trajectory.info["floor"]``), not only
at the recorded frames; at the recorded frames it hands the heights to the core's floor-contact record
(:mod:`reference_dem.floor_contact`, ``Trajectory.info["floor_contact"]``), as the other floor engines do.
"""

from __future__ import annotations

import time
import warnings

import numpy as np

from ..errors import SimulationError
from ..floor_contact import add_batch, contacts_of
from .floor import FloorForces, floor_records
from .integrators import make_integrator

#: I / (m R^2) of a solid sphere.
SPHERE = 0.4
#: Largest system the compiled floor runs (``backend="auto"`` runs larger ones on numpy). Set when its pairs were
#: all pairs of a system; they are now the planar engine's neighbour list (O(N), a cell list above 48 spheres),
#: but runs past 200 spheres are not tested against numpy yet.
COMPILED_MAX_N = 200


def run(scene_list, config, sched, states, extras, rec, progress, progress_calls: int, backend: str = "numpy") -> dict:
    """Step the batch on ``backend`` ("numpy" or "numba"); returns the loop's wall time, neighbour builds,
    per-system floor records (``floor``: every step), per-system floor-contact records (``floor_contact``: the
    recorded frames, :mod:`reference_dem.floor_contact`) and, unless the run streams (``rec.acc``), every frame's z
    (F, M) and spin vectors (F, M, 3)."""
    odd = sorted({sc.inertia_factor for sc in scene_list} - {SPHERE})
    if odd:  # a legitimate choice (a hollow or layered sphere), but Scene's default is the planar disk's 1/2
        warnings.warn(f"floor=True with Scene.inertia_factor={', '.join(f'{k:g}' for k in odd)}: a solid sphere has "
                      f"{SPHERE:g} (Scene(inertia_factor=0.4))", RuntimeWarning, stacklevel=3)
    forces = FloorForces(scene_list, config)
    q0, v0 = start_arrays(forces, states, extras)
    biggest = max(sc.n for sc in scene_list)
    if backend == "numba" and biggest > COMPILED_MAX_N:
        if config.backend == "numba":
            raise ValueError(f"DemConfig.backend='numba' runs the floor for N <= {COMPILED_MAX_N} (larger systems "
                             f"are untested), got N = {biggest}; use backend='numpy' or 'auto'")
        backend = "numpy"
    contacts = contacts_of([sc.disk_radius for sc in scene_list])
    if backend == "numba":
        from .compiled.floor_driver import run_compiled

        info = run_compiled(scene_list, config, sched, forces, q0, v0, rec, progress, progress_calls, contacts)
    else:
        info = _run_numpy(scene_list, config, sched, forces, q0, v0, rec, progress, progress_calls, contacts)
    # the one that ran (auto: numpy past COMPILED_MAX_N)
    return {**info, "backend": backend, "floor_contact": [c.result() for c in contacts]}


def start_arrays(forces, states, extras) -> tuple[np.ndarray, np.ndarray]:
    """q, v (M, 6) at t = 0 from the planar states and the floor's extra keys (module docstring)."""
    m = forces.m
    q0, v0 = np.zeros((m, 6)), np.zeros((m, 6))
    for s, ((pos, vel, ang, spin), extra) in enumerate(zip(states, extras, strict=True)):
        lo, hi = int(forces.offsets[s]), int(forces.offsets[s + 1])
        q0[lo:hi, :2], v0[lo:hi, :2] = pos, vel
        q0[lo:hi, 2] = extra.get("z", forces.z_rest[lo:hi])
        q0[lo:hi, 5] = ang
        v0[lo:hi, 2] = extra.get("vz", 0.0)
        v0[lo:hi, 5] = spin
        if "spin_xyz" in extra:
            v0[lo:hi, 3:] = extra["spin_xyz"]
    return q0, v0


def _run_numpy(scene_list, config, sched, forces, q0, v0, rec, progress, progress_calls: int, contacts) -> dict:
    dt, m = config.dt, forces.m
    integ = make_integrator(config.integrator, forces, dt)
    nf = sched.n_frames
    keep_3d = rec.acc is None
    rec_z = np.empty((nf, m)) if keep_3d else None
    rec_w = np.empty((nf, m, 3)) if keep_3d else None
    top, bottom = q0[:, 2].copy(), q0[:, 2].copy()
    airborne = np.zeros(m, dtype=np.int64)

    def check(k: int) -> None:
        bad = forces.first_bad(k * dt, integ.q, integ.v)
        if bad is not None:
            disk, why = bad
            s = int(forces.system[disk])
            raise SimulationError(why, system=s, disk=disk - int(forces.offsets[s]), time=k * dt)

    def record(frame: int) -> None:
        q, v = integ.q, integ.v
        row = rec.row(frame)
        rec.pos[row] = q[:, :2]
        if rec.vel is not None:
            rec.vel[row] = v[:, :2]
        if rec.angle is not None:
            rec.angle[row] = q[:, 5]
        if rec.spin is not None:
            rec.spin[row] = v[:, 5]
        if keep_3d:
            rec_z[frame], rec_w[frame] = q[:, 2], v[:, 3:]
        add_batch(contacts, forces.offsets, q[:, 2])

    wall0 = time.perf_counter()
    integ.start(0.0, q0, v0)
    check(0)
    total, every = sched.total_steps, sched.sample_every
    prog_every = max(1, -(-total // progress_calls))
    frame, next_rec = 0, sched.settle_steps
    if next_rec == 0:
        record(0)
        frame, next_rec = 1, every
    radius = forces.radius_d
    for k in range(1, total + 1):
        integ.step()
        forces.commit()
        z = integ.q[:, 2]
        np.maximum(top, z, out=top)
        np.minimum(bottom, z, out=bottom)
        airborne += z >= radius
        if k % config.check_every == 0:
            check(k)
        if k == next_rec:
            check(k)
            record(frame)
            frame += 1
            next_rec += every
        if progress is not None and k % prog_every == 0:
            progress(k / total)
    wall = time.perf_counter() - wall0
    rec.flush(frame - rec.base)
    if progress is not None and total % prog_every:
        progress(1.0)
    return {"wall_s": wall, "wall0": wall0, "neighbour_builds": forces.neighbours.builds, "spins_integrated": True,
            "floor": floor_records(scene_list, config, forces, top, bottom, airborne, total),
            "z": rec_z, "spin_xyz": rec_w}

"""The swirled dish in pymunk (Chipmunk2D): a kinematic ring of segments and dynamic disks. CGS units.

Design (issue 4):

* **Dish**: one kinematic body carrying M radius-ed segments, neighbours set so disks slide over the
  joints. The ring's inner surface is placed at ``Scene.dish_radius``: the vertex radius R_v satisfies
  R_v (1 + cos(pi/M)) / 2 - r_s = R, so the polygon's inner surface lies within +-R_v (1 - cos(pi/M)) / 2
  of the circle (reported as ``info["wall_radius_error"]``).
* **Drive without drift**: before the step t_k -> t_{k+1} the body gets the chord velocity
  u = (x_d(t_{k+2}) - x_d(t_{k+1})) / dt of the *next* interval and the position x_d(t_{k+1}) - u dt.
  Chipmunk first integrates positions (so the ring lands on x_d(t_{k+1}) up to one rounding), then
  solves the contacts with the wall moving at u: the velocity it will have while the disks move with
  the solved velocities. Positions are set every step, so no error accumulates.
* **Materials**: Chipmunk multiplies the shapes' friction and elasticity. Disk shapes get sqrt(mu_disk),
  sqrt(e_disk); wall shapes mu_wall / sqrt(mu_disk), e_wall / sqrt(e_disk), so both products are the
  Scene's. When a disk value is 0 while the wall value is not (no finite factor works), every disk gets
  a second circle on the same body that only meets the wall (shape filters), carrying the wall values;
  the first circle then only meets disks. No Python runs per contact or per step either way.
* No gravity, no damping, no sleeping; solver mode BASELINE (deterministic).
* State is read with ``pymunk.batch`` into numpy at checks and frames only.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pymunk
import pymunk.batch as pb

from reference_dem.cells import cell_pairs
from reference_dem.errors import SimulationError, StabilityError
from reference_dem.placement import initial_state
from reference_dem.scene import Scene
from reference_dem.schedule import make_schedule
from reference_dem.trajectory import OPTIONAL_FIELDS, Trajectory

from .config import PymunkConfig

ENGINE_NAME = "pymunk"
#: Above this many disks the overlap check uses a cell list instead of the N x N Gram matrix.
GRAM_MAX_N = 200

_CAT_DISK = 0b001
_CAT_DISK_WALL = 0b010
_CAT_WALL = 0b100

_FIELDS = (
    pb.BodyFields.POSITION | pb.BodyFields.ANGLE | pb.BodyFields.VELOCITY | pb.BodyFields.ANGULAR_VELOCITY
)
_LAYOUT = pb.get_body_layout(_FIELDS)


@dataclass(frozen=True)
class Materials:
    """Per-shape friction and elasticity whose products give the Scene's effective values."""

    disk_friction: float
    disk_elasticity: float
    wall_friction: float
    wall_elasticity: float
    #: friction/elasticity of the extra wall-contact circle, or None when one circle per disk suffices.
    contact_friction: float | None = None
    contact_elasticity: float | None = None

    @property
    def dual(self) -> bool:
        return self.contact_friction is not None


def materials(scene: Scene) -> Materials:
    """Shape values such that disk*disk = (mu_disk, e_disk) and disk*wall = (mu_wall, e_wall)."""
    e_dd, e_dw = scene.restitution_disk, scene.restitution_wall
    mu_dd, mu_dw = scene.mu_disk, scene.mu_wall
    if (mu_dd == 0.0 and mu_dw > 0.0) or (e_dd == 0.0 and e_dw > 0.0):
        # Corner case: no finite wall factor makes 0 * x > 0. A second, wall-only circle per disk.
        return Materials(
            disk_friction=math.sqrt(mu_dd),
            disk_elasticity=math.sqrt(e_dd),
            wall_friction=1.0,
            wall_elasticity=1.0,
            contact_friction=mu_dw,
            contact_elasticity=e_dw,
        )
    u_d, e_d = math.sqrt(mu_dd), math.sqrt(e_dd)
    return Materials(
        disk_friction=u_d,
        disk_elasticity=e_d,
        wall_friction=mu_dw / u_d if u_d > 0 else 0.0,
        wall_elasticity=e_dw / e_d if e_d > 0 else 0.0,
    )


def ring_geometry(scene: Scene, config: PymunkConfig) -> tuple[float, float, float]:
    """(vertex radius R_v, segment radius r_s, max |radius error| of the inner surface) [cm]."""
    m = config.wall_segments
    r_s = config.wall_thickness / 2.0
    c = math.cos(math.pi / m)
    r_v = (scene.dish_radius + r_s) * 2.0 / (1.0 + c)
    return r_v, r_s, r_v * (1.0 - c) / 2.0


def new_space(scene: Scene, config: PymunkConfig) -> pymunk.Space:
    """An empty space with the config's solver settings: no gravity, damping or sleeping."""
    space = pymunk.Space()
    space.gravity = (0.0, 0.0)
    space.damping = 1.0
    space.sleep_time_threshold = math.inf
    space.idle_speed_threshold = 0.0
    space.iterations = config.iterations
    space.collision_slop = config.collision_slop
    space.collision_bias = config.collision_bias
    space.solver_mode = pymunk.SolverMode.BASELINE
    if config.spatial_index == "hash":
        space.use_spatial_hash(2.0 * scene.disk_radius, 10 * (scene.n + config.wall_segments))
    return space


def add_wall(
    space: pymunk.Space,
    body: pymunk.Body,
    verts: Sequence[tuple[float, float]],
    radius: float,
    mat: Materials,
    closed: bool = True,
) -> list[pymunk.Segment]:
    """Segments of ``radius`` [cm] joining ``verts`` (body coordinates), neighbours set, wall material."""
    m = len(verts)
    count = m if closed else m - 1
    segments = [pymunk.Segment(body, verts[i], verts[(i + 1) % m], radius) for i in range(count)]
    wall_filter = pymunk.ShapeFilter(categories=_CAT_WALL, mask=_CAT_DISK_WALL if mat.dual else _CAT_DISK)
    for i, seg in enumerate(segments):
        if closed:
            seg.set_neighbors(verts[(i - 1) % m], verts[(i + 2) % m])
        else:
            seg.set_neighbors(verts[max(i - 1, 0)], verts[min(i + 2, m - 1)])
        seg.friction = mat.wall_friction
        seg.elasticity = mat.wall_elasticity
        seg.filter = wall_filter
    space.add(*segments)
    return segments


def add_disk(
    space: pymunk.Space,
    scene: Scene,
    mat: Materials,
    pos: Sequence[float],
    vel: Sequence[float] = (0.0, 0.0),
    angle: float = 0.0,
    spin: float = 0.0,
) -> pymunk.Body:
    """One dynamic disk (mass and moment from the Scene) with its shape(s); returns the body."""
    body = pymunk.Body(scene.mass, scene.inertia)
    body.position = (float(pos[0]), float(pos[1]))
    body.velocity = (float(vel[0]), float(vel[1]))
    body.angle = float(angle)
    body.angular_velocity = float(spin)
    shape = pymunk.Circle(body, scene.disk_radius)
    shape.friction = mat.disk_friction
    shape.elasticity = mat.disk_elasticity
    shapes = [shape]
    if mat.dual:
        shape.filter = pymunk.ShapeFilter(categories=_CAT_DISK, mask=_CAT_DISK)
        extra = pymunk.Circle(body, scene.disk_radius)
        extra.friction = mat.contact_friction
        extra.elasticity = mat.contact_elasticity
        extra.filter = pymunk.ShapeFilter(categories=_CAT_DISK_WALL, mask=_CAT_WALL)
        shapes.append(extra)
    else:
        shape.filter = pymunk.ShapeFilter(categories=_CAT_DISK, mask=_CAT_DISK | _CAT_WALL)
    space.add(body, *shapes)
    return body


@dataclass
class PymunkSystem:
    """A built space: the dish body (batch row 0) and the disk bodies (rows 1..N, in disk order)."""

    space: pymunk.Space
    dish: pymunk.Body
    disks: list[pymunk.Body]
    segments: list[pymunk.Segment]
    scene: Scene
    config: PymunkConfig
    materials: Materials
    wall_radius_error: float

    def __post_init__(self) -> None:
        self._buf = pb.Buffer()

    def read(self) -> np.ndarray:
        """All bodies' [angle, x, y, vx, vy, spin] rows (N+1, 6), row 0 the dish (a copy)."""
        self._buf.clear()
        pb.get_space_bodies(self.space, _FIELDS, self._buf)
        flat = np.frombuffer(self._buf.float_buf(), dtype=np.float64)
        return flat.reshape(-1, _LAYOUT.float_stride).copy()

    def set_dish(self, t: float) -> None:
        """Put the dish on x_d(t) with the chord velocity over [t, t + dt] (outside the step loop)."""
        dt = self.config.dt
        x0 = self.scene.dish_position(t)
        x1 = self.scene.dish_position(t + dt)
        self.dish.position = (float(x0[0]), float(x0[1]))
        self.dish.velocity = (float((x1[0] - x0[0]) / dt), float((x1[1] - x0[1]) / dt))


#: Column of each field in the rows of :meth:`PymunkSystem.read` ("pos"/"vel": the x column, y follows).
COLUMNS = {
    "angle": _LAYOUT[pb.BodyFields.ANGLE][0],
    "pos": _LAYOUT[pb.BodyFields.POSITION][0],
    "vel": _LAYOUT[pb.BodyFields.VELOCITY][0],
    "spin": _LAYOUT[pb.BodyFields.ANGULAR_VELOCITY][0],
}


def build_space(
    scene: Scene,
    config: PymunkConfig,
    pos: np.ndarray,
    vel: np.ndarray,
    angle: np.ndarray | None = None,
    spin: np.ndarray | None = None,
    t0: float = 0.0,
) -> PymunkSystem:
    """A pymunk space with the dish at x_d(t0) and disks at ``pos`` [cm] / ``vel`` [cm/s] (lab frame).

    Raises SimulationError (naming the field and disk) on a NaN or infinite initial state.
    """
    n = scene.n
    pos = np.asarray(pos, dtype=float).reshape(n, 2)
    vel = np.asarray(vel, dtype=float).reshape(n, 2)
    angle = np.zeros(n) if angle is None else np.asarray(angle, dtype=float).reshape(n)
    spin = np.zeros(n) if spin is None else np.asarray(spin, dtype=float).reshape(n)
    for name, arr in (("pos", pos), ("vel", vel), ("angle", angle), ("spin", spin)):
        ok = np.isfinite(arr).reshape(n, -1).all(1)
        if not ok.all():
            raise SimulationError(f"NaN or infinite initial {name}", disk=int(np.flatnonzero(~ok)[0]), time=t0)

    space = new_space(scene, config)
    mat = materials(scene)
    r_v, r_s, err = ring_geometry(scene, config)
    dish = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    m = config.wall_segments
    phi = 2.0 * math.pi * np.arange(m) / m
    verts = [(r_v * math.cos(p), r_v * math.sin(p)) for p in phi]
    space.add(dish)
    segments = add_wall(space, dish, verts, r_s, mat, closed=True)
    disks = [
        add_disk(space, scene, mat, pos[i], vel[i], float(angle[i]), float(spin[i])) for i in range(n)
    ]

    system = PymunkSystem(space, dish, disks, segments, scene, config, mat, err)
    system.set_dish(t0)
    # The batch rows must follow insertion order (dish, then disks): check once, cheaply.
    rows = system.read()
    expect = np.concatenate([[[0.0, 0.0]], pos])
    expect[0] = scene.dish_position(t0)
    if not np.array_equal(rows[:, COLUMNS["pos"] : COLUMNS["pos"] + 2], expect):
        raise RuntimeError("pymunk.batch body order differs from insertion order; cannot map disks")
    return system


def check_state(system: PymunkSystem, rows: np.ndarray, t: float, gram_max_n: int | None = None) -> None:
    """Raise SimulationError on NaN, a disk outside the dish or an overlap deeper than configured.

    ``rows``: :meth:`PymunkSystem.read` (N+1, 6); ``t`` [s] names the time in the error. The fast path
    (no problem) costs a few numpy calls: squared distances from the Gram matrix for up to ``gram_max_n``
    disks (default ``GRAM_MAX_N``), candidate pairs from a cell list above (``studies/bench/profile.py``
    times both paths by passing 0 or a huge value).
    """
    scene, cfg = system.scene, system.config
    r, big_r = scene.disk_radius, scene.dish_radius
    limit = cfg.max_overlap_fraction * r
    c = COLUMNS["pos"]
    if not np.isfinite(rows).all():
        bad = ~np.isfinite(rows[1:]).all(axis=1)
        raise SimulationError("NaN or infinite disk state", disk=int(np.argmax(bad)), time=t)
    p = rows[1:, c : c + 2] - rows[0, c : c + 2]
    sq = np.einsum("ij,ij->i", p, p)
    if sq.max() > (big_r - r + limit) ** 2:
        rad = np.sqrt(sq)
        i = int(np.argmax(rad))
        if rad[i] > big_r:
            raise SimulationError(
                f"disk outside the dish (centre {rad[i]:.4g} cm from the dish centre, wall at "
                f"{big_r} cm): tunnelled through the wall",
                disk=i,
                time=t,
            )
        raise SimulationError(
            f"disk-wall overlap {rad[i] + r - big_r:.4g} cm deeper than max_overlap_fraction*radius = "
            f"{limit:.4g} cm",
            disk=i,
            time=t,
        )
    n = len(p)
    if n > (GRAM_MAX_N if gram_max_n is None else gram_max_n):
        # Big dishes: candidate pairs from the reference engine's cell list, O(N) instead of the N x N Gram
        # matrix (which cost 20 ms a check at N = 1000, 50 Chipmunk steps; studies/results/bench_scaling.md).
        ci, cj = cell_pairs(p, np.zeros(n, dtype=np.int64), 1, big_r + r, 2 * r)
        d = p[ci] - p[cj]
        pair_d2 = np.einsum("ij,ij->i", d, d)
        if pair_d2.size and pair_d2.min() < (2 * r - limit) ** 2:
            k = int(np.argmin(pair_d2))
            i, j = int(ci[k]), int(cj[k])
            depth = 2 * r - math.sqrt(max(pair_d2[k], 0.0))
            raise SimulationError(
                f"disk-disk overlap {depth:.4g} cm between disks {i} and {j} deeper than "
                f"max_overlap_fraction*radius = {limit:.4g} cm",
                disk=i,
                time=t,
            )
    elif n > 1:
        gram = p @ p.T
        d2 = sq[:, None] + sq[None, :] - 2.0 * gram
        d2.flat[:: n + 1] = np.inf
        if d2.min() < (2 * r - limit) ** 2:
            i, j = np.unravel_index(int(np.argmin(d2)), d2.shape)
            depth = 2 * r - math.sqrt(max(d2[i, j], 0.0))
            raise SimulationError(
                f"disk-disk overlap {depth:.4g} cm between disks {i} and {j} deeper than "
                f"max_overlap_fraction*radius = {limit:.4g} cm",
                disk=int(i),
                time=t,
            )


def dish_schedule(scene: Scene, dt: float, k0: int, k1: int) -> tuple[list, list]:
    """Per-step dish (position [cm], velocity [cm/s]) to set before steps k0..k1-1 (module docstring:
    "Drive without drift"); two lists of k1 - k0 (x, y) tuples, at time step ``dt`` [s]."""
    k = np.arange(k0 + 1, k1 + 2, dtype=float)
    x = scene.dish_position(k * dt)  # x_d(t_{k+1}) ... x_d(t_{k1+1})
    u = (x[1:] - x[:-1]) / dt  # chord velocity over [t_{k+1}, t_{k+2}]
    p = x[:-1] - u * dt
    return list(map(tuple, p.tolist())), list(map(tuple, u.tolist()))


def run_steps(system: PymunkSystem, k0: int, k1: int) -> None:
    """Advance from step k0 (t = k0 dt) to step k1: the hot loop, no Python callbacks."""
    if k1 <= k0:
        return
    dt = system.config.dt
    ps, us = dish_schedule(system.scene, dt, k0, k1)
    dish = system.dish
    step = system.space.step
    for p, u in zip(ps, us, strict=True):
        dish.position = p
        dish.velocity = u
        step(dt)


def _check_initial_travel(scene: Scene, config: PymunkConfig, vel: np.ndarray) -> None:
    """validate() bounds the drive's travel per step; a given initial state can be faster than any drive."""
    rel = vel - scene.dish_velocity(0.0)[None, :]
    speed = np.sqrt((rel * rel).sum(1))
    if not np.isfinite(speed).all():
        return  # build_space names the non-finite field
    travel, limit = float(speed.max()) * config.dt, config.travel_limit(scene)
    if travel > limit:
        msg = (
            f"dt={config.dt:.4g} s: initial disk {int(speed.argmax())} moves {travel:.4g} cm a step relative to "
            f"the dish, more than the travel limit {limit:.4g} cm (a quarter of the wall or disk thickness)"
        )
        if not config.force:
            raise StabilityError(msg + f"; use dt <= {limit / speed.max():.4g} s or force=True")
        warnings.warn(msg + "; running anyway (force=True)", RuntimeWarning, stacklevel=3)


def simulate(
    scene: Scene,
    config: PymunkConfig | None = None,
    *,
    periods: float,
    settle: float = 0.0,
    sample_every: int | None = None,
    seed: int = 0,
    fields: Sequence[str] = OPTIONAL_FIELDS,
    initial: dict[str, Any] | None = None,
    progress: Callable[[float], None] | None = None,
) -> Trajectory:
    """Run the swirled dish in pymunk and return the sampled frames.

    Args:
        scene: the physical set-up.
        config: engine configuration (default :class:`PymunkConfig`()).
        periods: recorded drive periods; settle: unrecorded periods before (see make_schedule).
        sample_every: steps between frames (default about 50 frames a period).
        seed: seed of the initial placement (ignored for positions when ``initial`` is given).
        fields: optional Trajectory fields to record, any of "vel", "angle", "spin".
        initial: optional lab-frame state at t = 0: dict with "pos" (N, 2), "vel" (N, 2) and optional
            "angle" (N,), "spin" (N,).
        progress: optional callable(fraction_done), called at most about 200 times.

    Raises:
        SimulationError: NaN or infinite initial state; NaN, a disk outside the dish or a deep overlap
            (checked every ``config.check_every`` steps and at every frame).
        StabilityError: a dt refused by :meth:`PymunkConfig.validate`.
    """
    config = PymunkConfig() if config is None else config
    if not isinstance(config, PymunkConfig):
        raise TypeError(f"config must be a PymunkConfig, got {type(config).__name__}")
    fields = tuple(fields)
    unknown = set(fields) - set(OPTIONAL_FIELDS)
    if unknown:
        raise ValueError(f"unknown field(s) {sorted(unknown)}; choose from {OPTIONAL_FIELDS}")
    config.validate(scene)
    sched = make_schedule(scene.period, config.dt, periods, settle, sample_every)
    wall0 = time.perf_counter()
    if initial is None:
        pos, vel = initial_state(scene, seed)
        angle = spin = None
    else:
        pos, vel = np.asarray(initial["pos"], dtype=float), np.asarray(initial["vel"], dtype=float)
        angle, spin = initial.get("angle"), initial.get("spin")
        for name, arr, shape in (
            ("pos", pos, (scene.n, 2)),
            ("vel", vel, (scene.n, 2)),
            ("angle", angle, (scene.n,)),
            ("spin", spin, (scene.n,)),
        ):
            if arr is not None and np.shape(arr) != shape:
                raise ValueError(f"initial[{name!r}] must have shape {shape}, got {np.shape(arr)}")
        _check_initial_travel(scene, config, vel)
    system = build_space(scene, config, pos, vel, angle, spin, t0=0.0)

    frame_steps = sched.settle_steps + sched.sample_every * np.arange(sched.n_frames)
    total = int(frame_steps[-1])
    n_t, n, dt = sched.n_frames, scene.n, config.dt
    out_pos = np.empty((n_t, n, 2))
    out_vel = np.empty((n_t, n, 2)) if "vel" in fields else None
    out_angle = np.empty((n_t, n)) if "angle" in fields else None
    out_spin = np.empty((n_t, n)) if "spin" in fields else None
    dish_pos = np.empty((n_t, 2))
    dish_err = 0.0

    # Stops: every check, every frame. Progress at most ~200 times.
    stops = np.union1d(np.arange(0, total + 1, config.check_every), frame_steps)
    every = max(1, -(-len(stops) // 200))  # ceil: at most ~200 progress calls
    frame_of = {int(s): j for j, s in enumerate(frame_steps)}
    k = 0
    for i_stop, stop in enumerate(stops.tolist()):
        run_steps(system, k, stop)
        k = stop
        rows = system.read()
        t = k * dt
        check_state(system, rows, t)
        j = frame_of.get(k)
        if j is not None:
            dpos = rows[0, COLUMNS["pos"] : COLUMNS["pos"] + 2]
            dish_pos[j] = dpos
            dish_err = max(dish_err, float(np.hypot(*(dpos - scene.dish_position(t)))))
            out_pos[j] = rows[1:, COLUMNS["pos"] : COLUMNS["pos"] + 2]
            if out_vel is not None:
                out_vel[j] = rows[1:, COLUMNS["vel"] : COLUMNS["vel"] + 2]
            if out_angle is not None:
                out_angle[j] = rows[1:, COLUMNS["angle"]]
            if out_spin is not None:
                out_spin[j] = rows[1:, COLUMNS["spin"]]
        if progress is not None and (i_stop % every == 0 or i_stop == len(stops) - 1):
            progress(k / total if total else 1.0)

    t_frames = sched.frame_times()
    wall_s = time.perf_counter() - wall0
    return Trajectory(
        t=t_frames,
        pos=out_pos,
        vel=out_vel,
        angle=out_angle,
        spin=out_spin,
        dish_pos=dish_pos,
        dish_vel=scene.dish_velocity(t_frames),
        scene=scene,
        engine=ENGINE_NAME,
        config=config.to_dict(),
        seed=int(seed),
        info={
            "wall_s": wall_s,
            "steps": total,
            "dt": dt,
            "pymunk_version": pymunk.version,
            "chipmunk_version": pymunk.chipmunk_version,
            "wall_radius_error": system.wall_radius_error,
            "dish_position_error": dish_err,
            "dual_shapes": system.materials.dual,
            "initial": "given" if initial is not None else "placement",
        },
    )

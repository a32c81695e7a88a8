"""The pymunk space of a swirled dish: the kinematic ring of segments, the disks, their materials. CGS units.

* **Dish**: one kinematic body carrying M radius-ed segments, neighbours set so disks slide over the
  joints. The ring's inner surface is placed at ``Scene.dish_radius``: the vertex radius R_v satisfies
  R_v (1 + cos(pi/M)) / 2 - r_s = R, so the polygon's inner surface lies within +-R_v (1 - cos(pi/M)) / 2
  of the circle (reported as ``info["wall_radius_error"]``).
* **Materials**: Chipmunk multiplies the shapes' friction and elasticity. Disk shapes get sqrt(mu_disk),
  sqrt(e_disk); wall shapes mu_wall / sqrt(mu_disk), e_wall / sqrt(e_disk), so both products are the
  Scene's. When a disk value is 0 while the wall value is not (no finite factor works), every disk gets
  a second circle on the same body that only meets the wall (shape filters), carrying the wall values;
  the first circle then only meets disks. No Python runs per contact or per step either way.
* No gravity, no damping, no sleeping; solver mode BASELINE (deterministic). State is read with
  ``pymunk.batch`` into numpy (:meth:`PymunkSystem.read`, columns :data:`COLUMNS`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pymunk
import pymunk.batch as pb

from reference_dem.dish_frame import chord_velocity as wall_velocity  # noqa: F401 - the lab wall's chord, re-exported
from reference_dem.dish_frame import to_dish_frame, to_lab_frame  # noqa: F401 - the engine re-exports them
from reference_dem.scene import Scene
from reference_dem.state import initial_arrays

from .config import PymunkConfig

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


def _fast_reader(space: pymunk.Space, buf: pb.Buffer, each: str, callback: str, fields: pb.BodyFields
                 | pb.ArbiterFields, stride: int) -> Callable[[], np.ndarray] | None:
    """The call :mod:`pymunk.batch` makes (``get_space_bodies``: Chipmunk's ``each`` = ``cpSpaceEachBody`` with
    pymunk's ``callback`` = ``pmSpaceBodyGetIteratorFuncBatched``; ``get_space_arbiters`` likewise), with its
    per-call set-up done once: pymunk allocates a cffi struct, converts the field flags and looks the callback
    up on every call, ~5 us of the ~8 us a read of 38 bodies costs on its own and ~13 us of the ~22 us a read
    costs under load. Returns a callable giving the float64 rows (-1, ``stride``) (a view of ``buf``, valid
    until the next read), or None if this pymunk does not expose what ``pymunk.batch`` uses (its ``ffi`` and
    ``lib``): then the public call runs. The same C functions fill the same buffer, so the numbers are the
    same (tests/pymunk/test_pymunk_read.py)."""
    try:
        ffi, lib = pb.ffi, pb.lib
        data = ffi.new("pmBatchedData *")
        data.fields = fields.value
        data.floatArray, data.intArray = buf._float_arr, buf._int_arr
        func = ffi.addressof(lib, callback)
        run, ptr, floats, ints = getattr(lib, each), space._space, buf._float_arr, buf._int_arr
        size = ffi.sizeof("cpFloat")
    except Exception:  # noqa: BLE001 - any drift of pymunk's internals (names, struct): the public call instead
        return None

    view: list = [None, None, -1]  # (the buffer's address, its numpy view, its length): made again if either moves

    def read() -> np.ndarray:
        floats.num = ints.num = 0
        run(ptr, func, data)
        arr, num = floats.arr, floats.num
        if num != view[2] or arr != view[0]:  # the first read, or pymunk grew (moved) its buffer
            view[:] = arr, np.frombuffer(ffi.buffer(arr, size * num), dtype=np.float64).reshape(-1, stride), num
        return view[1]

    return read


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
        # Chipmunk lists static bodies after the others: the dish frame's static wall comes last in the batch.
        self._static = self.dish.body_type == pymunk.Body.STATIC
        self._fast = _fast_reader(self.space, self._buf, "cpSpaceEachBody", "pmSpaceBodyGetIteratorFuncBatched",
                                  _FIELDS, _LAYOUT.float_stride)

    @property
    def frame(self) -> str:
        """The frame the space is integrated in, "lab" (kinematic dish) or "dish" (static wall)."""
        return self.config.frame

    def read(self) -> np.ndarray:
        """All bodies' [angle, x, y, vx, vy, spin] rows (N+1, 6), row 0 the dish (a copy), in the space's
        frame (:attr:`frame`; in the dish frame row 0 is the static wall's, all zeros)."""
        return self.read_into(np.empty((len(self.disks) + 1, _LAYOUT.float_stride)))

    def read_into(self, out: np.ndarray) -> np.ndarray:
        """:meth:`read` written into ``out`` (N+1, 6) and returned: the engine's stops read into one array and
        keep views of it, no array made per read."""
        if self._fast is not None:
            flat = self._fast()
        else:
            self._buf.clear()
            pb.get_space_bodies(self.space, _FIELDS, self._buf)
            flat = np.frombuffer(self._buf.float_buf(), dtype=np.float64).reshape(-1, _LAYOUT.float_stride)
        if not self._static:
            np.copyto(out, flat)
        else:
            out[0], out[1:] = flat[-1], flat[:-1]
        return out

    def close(self) -> None:
        """Empty Chipmunk's contact cache so that freeing the space is O(N): pymunk frees a space by removing
        its shapes one by one, and each removal filters every cached arbiter (N = 10^4 in a packed dish: ~1 s
        on a busy core). Every disk shape is set to collide with nothing and the space stepped once with a
        collision persistence of one step, which drops every arbiter; the space is unusable afterwards."""
        none = pymunk.ShapeFilter(mask=0)
        set_filter = pymunk.Shape.filter.fset
        for shape in self.space.shapes:
            set_filter(shape, none)
        self.space.collision_persistence = 1
        self.space.step(self.config.dt)

    def set_dish(self, t: float) -> None:
        """Put the dish on x_d(t) with the chord velocity over [t, t + dt] (outside the step loop); the dish
        frame's wall stays where it is."""
        if self._static:
            return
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

    In the dish frame (``config.frame == "dish"``) the wall is a static body at the origin and the disks
    start at :func:`to_dish_frame` of the given state. Raises SimulationError (naming the field and disk) on
    a NaN or infinite initial state.
    """
    n = scene.n
    pos, vel, angle, spin = initial_arrays(n, pos, vel, angle, spin, t0)
    static = config.frame == "dish"
    if static:
        pos, vel = to_dish_frame(scene, config.dt, t0, pos, vel)

    space = new_space(scene, config)
    mat = materials(scene)
    r_v, r_s, err = ring_geometry(scene, config)
    dish = pymunk.Body(body_type=pymunk.Body.STATIC if static else pymunk.Body.KINEMATIC)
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
    if not static:
        expect[0] = scene.dish_position(t0)
    if not np.array_equal(rows[:, COLUMNS["pos"] : COLUMNS["pos"] + 2], expect):
        raise RuntimeError("pymunk.batch body order differs from insertion order; cannot map disks")
    return system

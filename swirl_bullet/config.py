"""The Bullet engine's frozen configuration. CGS units (cm, g, s): Bullet runs in cm here (its tolerances are
set explicitly below, not left at its metre-scale defaults)."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

from reference_dem.errors import StabilityError
from reference_dem.records import Record
from reference_dem.scene import Scene

from . import floor_config as floor

#: Largest plausible disk speed relative to the wall, in units of the drive speed A*omega [-] (as pymunk's).
PLAUSIBLE_SPEED_FACTOR = 3.0
#: A per-step travel must stay below this fraction of the thinner of wall and disk diameter [-].
TRAVEL_FRACTION = 0.25


@dataclass(frozen=True)
class BulletConfig(Record):
    """Numerical set-up of the Bullet engine (planar multibodies, sequential impulses, the dish's frame).

    Attributes:
        dt: time step [s]. Default 2e-4 s (2000 steps a drive period), the finest of ``swirl bench bullet``
            (studies/results/bench/bullet/bench_bullet_dt_stability.md; N = 37, 4 seeds x 20 periods): f at
            N = 37 falls steadily as dt shrinks, -0.55, -0.60, -0.71, -0.80 rad/s at 2e-3, 1e-3, 5e-4, 2e-4 s
            (5.5 sigma between 1e-3 and 2e-4; 2.6 sigma between 5e-4 and 2e-4), so it is not settled at 2e-4
            either: a straight line through them gives about -0.85 at dt -> 0 (pymunk's finest: -0.86). Largest
            stable dt: 2e-3 s (3e-3 and above trip the deep-overlap guard in both seeds within 3.2 s).
            :meth:`validate` refuses dt > :meth:`dt_limit` (1.02e-3 s at the paper's scene).
        iterations: sequential-impulse sweeps per step (``numSolverIterations``) [-]. Default 50 (pybullet's
            own default; 10 sweeps cost 0.72 ms a step at N = 37 against 1.15 ms with 50, dt = 1e-3). f at
            N = 37 shows no resolved dependence on it from 5 to 100 sweeps at dt = 2e-4 (every setting within
            1.1 sigma of 100 sweeps, resolution +-0.18 rad/s;
            studies/results/bench/bullet/bench_bullet_iterations.md); the overlaps of touching pairs settle
            from 25 sweeps on.
        erp: Bullet's error-reduction parameters for contacts and friction (``erp``, ``contactERP``,
            ``frictionERP``) [-]. Default 0 (Bullet's: erp = frictionERP = 0.2,
            contactERP = 0.8): a multibody has no split
            impulse, so a positional correction is a velocity added to the contact and its bounce (measured:
            e = 0.64 came out 0.66-0.71 with Bullet's defaults, depending on where in a step the disks touched;
            exactly 0.64 with 0). Overlaps are then never pushed out, only stopped growing (measured: the
            deepest overlap at N = 37 is 0.039 cm at dt = 1e-3, 0.078 cm at 2e-3).
        breaking_threshold: distance [cm] within which Bullet makes a contact (``contactBreakingThreshold``).
            Default 1e-4 cm. Bullet's default, 0.02 (meant in metres), is 0.02 cm here: contacts were then made
            before touching and the multibody solver stopped the approach there without a bounce (a disk sent
            at the wall at 20 or 50 cm/s stayed on it; with 1e-4 cm it left at e_wall = 0.558 exactly). A
            process-wide setting in Bullet: every run sets its own. A contact is therefore seen a step after
            touching, as Chipmunk's (the guard of :meth:`dt_limit`).
        wall_segments: number M of thin boxes in the ring [-]. Default 96 (pymunk's): the inner surface lies
            within +-1.2e-3 cm of R at the paper's dish; vertices at polar angles 2 pi k / M, face middles at
            (2k + 1) pi / M.
        wall_thickness: radial thickness of the boxes [cm]. Default 0.5 (four times the largest per-step travel
            :meth:`validate` allows).
        max_overlap_fraction: stop with SimulationError when a disk-disk or disk-wall overlap exceeds this
            fraction of the disk radius [-]. Default 0.2 (pymunk's, Box2D's). The disk-wall overlap is measured
            against the face of the disk's own sector, so the guard is right at any dish radius.
        check_every: steps between safety checks [-]. Default 50; frames are always checked too.
        force: turn the dt refusal of validate() into a RuntimeWarning [-]. Default False.
        floor: run the disks as solid spheres in 3-D on the dish's floor under gravity (981 cm/s^2 along -z)
            [-]. Default False (the planar mode). ``swirl_bullet.floor``'s docstring says what runs.
        mu_floor: Coulomb friction of the sphere-floor contact [-], >= 0. Default 0 (frictionless); floor only.
        floor_rolling_friction: Bullet's rolling friction mu_r of the sphere-floor contact [cm] (a length: the
            torque about each in-plane axis is capped at mu_r |F_N|; a rolling sphere decelerates at
            (5/7) mu_r g / R), >= 0, needs mu_floor > 0. Default 0 (none); floor only.
        floor_restitution: restitution of the sphere-floor contact [-], in [0, sqrt(e_disk)]. Default 0 (no
            bounce: a resting sphere under gravity would otherwise bounce by e g dt every step); floor only.

    Friction: Bullet's solver clamps the friction impulse along each tangent direction to mu times the normal
    impulse (its first direction along the slip, so for the in-plane slip of a planar disk it is Coulomb's law
    with one mu; the second, out of the plane, is held by the joints); no rolling or spinning friction (0).
    """

    dt: float = 2.0e-4
    iterations: int = 50
    erp: float = 0.0
    breaking_threshold: float = 1.0e-4
    wall_segments: int = 96
    wall_thickness: float = 0.5
    max_overlap_fraction: float = 0.2
    check_every: int = 50
    force: bool = False
    floor: bool = False
    mu_floor: float = 0.0
    floor_rolling_friction: float = 0.0
    floor_restitution: float = 0.0

    def __post_init__(self) -> None:
        for name in ("dt", "erp", "breaking_threshold", "wall_thickness", "max_overlap_fraction"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"BulletConfig.{name} must be a finite number, got {value!r}")
            object.__setattr__(self, name, float(value))
        if self.dt <= 0:
            raise ValueError(f"BulletConfig.dt must be > 0 s, got {self.dt!r}")
        if not 0.0 <= self.erp <= 1.0:
            raise ValueError(f"BulletConfig.erp must be in [0, 1], got {self.erp!r}")
        if self.breaking_threshold <= 0:
            raise ValueError(f"BulletConfig.breaking_threshold must be > 0 cm, got {self.breaking_threshold!r}")
        if self.wall_thickness <= 0:
            raise ValueError(f"BulletConfig.wall_thickness must be > 0 cm, got {self.wall_thickness!r}")
        if not 0.0 < self.max_overlap_fraction <= 1.0:
            raise ValueError(f"BulletConfig.max_overlap_fraction must be in (0, 1], got {self.max_overlap_fraction!r}")
        for name, low in (("iterations", 1), ("wall_segments", 8), ("check_every", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ValueError(f"BulletConfig.{name} must be an integer >= {low}, got {value!r}")
        if not isinstance(self.force, bool):
            raise ValueError(f"BulletConfig.force must be a bool, got {self.force!r}")
        floor.check_config(self)

    def travel_limit(self, scene: Scene) -> float:
        """Largest allowed per-step travel [cm]: a quarter of the thinner of wall and disk diameter."""
        return TRAVEL_FRACTION * min(self.wall_thickness, 2.0 * scene.disk_radius)

    def dt_limit(self, scene: Scene) -> float:
        """The largest dt [s] :meth:`validate` accepts: a plausible disk moves at most :meth:`travel_limit` a
        step, and two disks closing at twice the plausible speed overlap by less than the deep-overlap guard in
        one step (Bullet makes a contact only within ``breaking_threshold`` of touching, so a hit is seen a step
        late, as Chipmunk's; 1.02e-3 s at the paper's scene, as pymunk's)."""
        speed = PLAUSIBLE_SPEED_FACTOR * scene.amplitude * scene.omega
        if speed <= 0:
            return math.inf
        return min(self.travel_limit(scene), self.max_overlap_fraction * scene.disk_radius / 2.0) / speed

    def validate(self, scene: Scene) -> None:
        """Refuse (StabilityError; with ``force`` a RuntimeWarning) a dt past :meth:`dt_limit`, and a Scene whose
        materials Bullet's product rule cannot give (e_wall / sqrt(e_disk) > 1 or mu_wall / sqrt(mu_disk) > 10)."""
        e_d, e_w = scene.restitution_disk, scene.restitution_wall
        if e_d <= 0 or e_w / math.sqrt(e_d) > 1.0:
            raise ValueError(f"Scene restitutions e_disk={e_d:.4g}, e_wall={e_w:.4g}: Bullet multiplies the bodies' "
                             "restitutions, so it needs e_disk > 0 and e_wall <= sqrt(e_disk)")
        if scene.mu_disk <= 0 and scene.mu_wall > 0:
            raise ValueError("Scene.mu_disk = 0 with mu_wall > 0: Bullet multiplies the bodies' frictions")
        floor.check_scene(self, scene)
        limit = self.dt_limit(scene)
        if self.dt > limit:
            msg = (f"BulletConfig.dt = {self.dt:.4g} s: a disk at {PLAUSIBLE_SPEED_FACTOR:g} x the drive speed "
                   f"moves more than a quarter of the wall or disk, or two closing disks overlap past "
                   f"max_overlap_fraction*radius, in one step; use dt <= {limit:.4g} s")
            if not self.force:
                raise StabilityError(msg + " or force=True")
            warnings.warn(msg + "; running anyway (force=True)", RuntimeWarning, stacklevel=3)

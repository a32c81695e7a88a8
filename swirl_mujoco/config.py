"""The MuJoCo engine's frozen configuration. CGS units (cm, g, s).

Every field has a default chosen for the paper's scene (disk radius 0.6115 cm, dish radius 4.5 cm, A = 1.27 cm,
2.5 Hz), documented with the reason; the measurements behind the measured ones are made by
``swirl bench mujoco`` (``studies/bench/mujoco.py``) and stored in ``studies/results/bench/mujoco/bench_mujoco*.csv``.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

from reference_dem.errors import StabilityError
from reference_dem.records import Record
from reference_dem.scene import Scene

CONES = ("elliptic", "pyramidal")
SOLVERS = ("Newton", "CG", "PGS")
#: Largest plausible disk speed relative to the wall, in units of the drive speed A*omega [-] (as pymunk's).
PLAUSIBLE_SPEED_FACTOR = 3.0
#: The explicit (semi-implicit Euler) contact spring is stable for omega_c dt < 2; the guard refuses
#: omega_c dt above this fraction of 2, where the phase-averaged restitution is still fitted reliably
#: (see MujocoConfig.dt) [-].
STABILITY_FRACTION = 0.5
#: Largest friction_damping * dt accepted [-]: the friction rows' damping is explicit too; past ~0.6 the slip of a
#: stuck impact overshoots through zero within a step and the sliding rebound turns erratic
#: (studies/results/bench/mujoco/bench_mujoco_friction.csv: sliding e_n 0.76, 0.92, 0.79, 1.25 at 0.6, 1.0, 1.4, 1.8).
FRICTION_DAMPING_DT_MAX = 0.6
#: Most disks friction_damping accepts [-]: MuJoCo sets solreffriction only on explicit <pair> elements, which
#: skip its broad phase, so the option builds and tests every disk-disk and disk-wall pair each step
#: (n(n-1)/2 + n M: 1128 + 4608 at 48 disks). It stops where the soft-disk engine's brute-force kernels stop
#: (reference_dem.dem.compiled.pairs.BRUTE_MAX_N): no all-pairs work above the paper's N.
FRICTION_DAMPING_MAX_N = 48
#: The condim of a stored planar config without the field: what every run made before it existed ran (condim 3
#: with MuJoCo's least friction at mu = 0; :meth:`MujocoConfig.upgrade_dict`).
LEGACY_CONDIM = 3


@dataclass(frozen=True)
class MujocoConfig(Record):
    """Numerical set-up of the MuJoCo engine (``swirl_mujoco``).

    Attributes:
        dt: time step [s]. Default 2e-4 s (2000 steps a drive period, t_c/dt = 5.1 for the disk-disk
            contact): the contact spring is integrated explicitly (semi-implicit Euler), stable up to
            omega_c dt = 2 (dt = 6.4e-4 s for the disk-disk contact); :meth:`validate` refuses
            omega_c dt > STABILITY_FRACTION * 2. Work-precision: studies/results/bench/mujoco/bench_mujoco_dt.md.
        wall_segments: number M of capsules in the ring forming the dish wall [-]. Default 96 (as pymunk's
            ring): the inner surface is within +-1.3e-3 cm of the circle.
        wall_thickness: diameter of the wall capsules [cm]. Default 1.0 cm, thicker than any per-step travel.
        impedance: MuJoCo's constraint impedance d (solimp = (d, d, ...), constant) [-]. Default 0.99: a
            contact row reaches d of its reference acceleration and leaks 1 - d of the unconstrained one;
            with a constant d the normal reference dynamics are the linear spring-dashpot
            r'' = -k r - b r' (direct solref, k and b as given), so no depth-dependent stiffness enters.
        damping_disk: normal damping b of a disk-disk contact, MuJoCo's direct solref[1] = -b [1/s]. Default
            None: fitted at run time so that the head-on restitution averaged over the impact's phase
            within a step equals Scene.restitution_disk (``swirl_mujoco.contact.fitted_damping``); the fitted
            value is recorded in Trajectory.info.
        damping_wall: the same for a disk-wall contact [1/s]; default None (fitted to Scene.restitution_wall).
        cone: friction cone, "elliptic" (default; the friction rows are separate from the normal row, so
            a sliding impact keeps the head-on normal rebound) or "pyramidal" (MuJoCo's default; its edge
            rows mix normal and friction, and their damping acts on mu times the slip).
        friction_damping: damping of the friction rows [1/s]: how fast MuJoCo's regularised friction
            drives the slip to zero while inside the cone (a stuck contact's slip decays as
            exp(-friction_damping t)). Default None: MuJoCo's geom contacts, whose friction rows take the
            normal damping b; a number makes every disk-disk and disk-wall pair an explicit MuJoCo
            <pair> with solreffriction = (0, -friction_damping) (the only way MuJoCo sets it), cone
            elliptic only, at most FRICTION_DAMPING_MAX_N = 48 disks (explicit pairs are all pairs, tested every
            step); :meth:`validate` refuses friction_damping * dt > FRICTION_DAMPING_DT_MAX (0.6: 3000 1/s at
            the default dt). Measured effect (oblique wall impacts, v_n = 10 cm/s): the slip a stuck
            impact leaves falls from 0.69 (300 1/s) to 0.31 (default, b ~ 890) to 0.003 (3000) of the incoming
            slip, and a sliding impact's normal rebound rises from 0.62 to 0.65 to 0.76 (head-on 0.557): the
            soft cone turns tangential demand into normal push. The paper's viscous law has a slip rate of
            3 gamma_T = 9000 1/s, which the explicit friction rows cannot take at this dt.
        condim: MuJoCo's contact dimensionality of the disk-disk and disk-wall contacts of the planar model [-]:
            None (default): 1 (the normal row alone) for a contact kind whose Scene friction coefficient
            (mu_disk, mu_wall) is 0, else 3 (normal and two friction rows); 3: the friction rows even at mu = 0,
            where MuJoCo raises the coefficient to its least, mjMINMU = 1e-5 (the model before the default
            was 1 at mu = 0: its trajectory differs from condim 1's by the linear response to a friction of
            1e-5, tests/mujoco/test_mujoco_condim_elastic.py; condim 1 steps at 0.72x its cost at N = 26 and 37:
            studies/results/bench/mujoco/bench_mujoco_compile_condim.md); 1: frictionless contacts, refused by
            :meth:`validate` where mu_disk or mu_wall > 0. What ran is recorded in Trajectory.info (condim_disk,
            condim_wall). The floor model keeps condim 3 for these contacts and its own floor condim
            (:meth:`floor_condim`): condim must be None with floor=True. A stored planar config without the
            field (written before it existed) reads back as 3, what it ran (:meth:`upgrade_dict`).
        impratio: MuJoCo's ratio of friction to normal impedance [-]. Default 1 (MuJoCo's).
        solver: MuJoCo's constraint solver, "Newton" (default), "CG" or "PGS".
        iterations: solver iterations per step [-]. Default 100 (MuJoCo's); Newton converges in a few.
        tolerance: solver tolerance [-]. Default 1e-8 (MuJoCo's).
        floor: put the disks on the dish's floor as 3-D spheres under gravity (981 cm/s^2, along -z) [-]. Default
            False: the paper's 2-D model (disks on planar joints, no floor). With True each disk is a sphere on
            slide x, y, z and a ball joint (moment of inertia Scene.inertia about every axis: use
            Scene(inertia_factor=0.4) for solid spheres), the floor is a box on the dish body (so its
            contacts see the dish's velocity) and the wall capsules sit at the spheres' height.
        mu_floor: Coulomb friction between a sphere and the floor [-]. Default 0 (frictionless: the spheres
            slide, and the model is the 2-D one with sphere inertia); used with floor=True only.
        floor_stiffness: normal spring constant k_f of the sphere-floor contact [dyn/cm], > 0; floor=True only.
            Default None: the Scene's Y (Scene.stiffness, 8e6 dyn/cm), i.e. MuJoCo's direct solref stiffness
            K0 = Y / m of the disk-wall contact, as the floor always had. A sphere at rest sinks by
            (1 - impedance) m g / k_f (MuJoCo's contact row gets 1 - d of the unconstrained acceleration, here g:
            2.0e-6 cm = 3.3e-6 R at the defaults; ``swirl_mujoco.contact.resting_penetration``), not m g / k_f.
            The stability guard counts it (:meth:`dt_limit`): k_f above 2 Y (the disk-disk contact's K0 = 2 Y / m)
            lowers the largest dt. Softer floors (k_f ~ 0.1 Y) cost nothing and change f little
            (studies/results/mujoco_floor_sensitivity/).
        floor_damping: normal damping b_f of the sphere-floor contact, MuJoCo's direct solref[1] = -b_f [1/s],
            >= 0; floor=True only. Default None: the disk-wall contact's damping (damping_wall, or its value
            fitted to Scene.restitution_wall: 882 1/s at dt = 3e-4 s, 889 at 2e-4 s), as the floor always had,
            so a sphere dropped on the floor rebounds with the wall's restitution 0.558 (phase-averaged, the fit's
            probe; ``swirl_mujoco.contact.floor_restitution``). :meth:`validate` refuses b_f dt > 1 (the explicit
            dashpot would reverse the approach speed within a step). The spheres hop little either way: a
            drop needs a vertical kick, which only tilted sphere-sphere and sphere-wall contacts give.
        floor_torsional_friction: MuJoCo's torsional friction coefficient of the floor contact [cm] (a length,
            ~ the diameter of the contact patch): a torque up to mu_t N opposes spin about the floor's normal.
            Default 0 (none); > 0 makes the floor contact condim 4 (or 6 with floor_rolling_friction), needs
            mu_floor > 0. Within condim 6 a zero coefficient is MuJoCo's least, 1e-5 cm (mjMINMU).
        floor_rolling_friction: MuJoCo's rolling friction coefficient of the floor contact [cm] (a length, ~ the
            depth of the deformation that dissipates): a torque up to mu_r N opposes the sphere's rolling
            relative to the floor, so a sphere rolling on a level floor decelerates at (5/7) mu_r g / R (solid
            sphere). Default 0 (none: the floor's condim is 3, or 1 at mu_floor = 0); > 0 makes it condim 6,
            needs mu_floor > 0. All of the floor contact's friction shares one elliptic cone
            (f_t^2/mu^2 + tau_s^2/mu_t^2 + tau_r^2/mu_r^2 <= N^2).
        max_overlap_fraction: stop with SimulationError when a contact's penetration exceeds this fraction of
            the disk radius [-]. Default 0.2 (as pymunk's).
        check_every: steps between safety checks (NaN, a disk outside the dish, deep penetration) [-].
            Default 100; frames are always checked too.
        force: turn :meth:`validate`'s refusal into a RuntimeWarning [-]. Default False.
    """

    dt: float = 2.0e-4
    wall_segments: int = 96
    wall_thickness: float = 1.0
    impedance: float = 0.99
    damping_disk: float | None = None
    damping_wall: float | None = None
    cone: str = "elliptic"
    friction_damping: float | None = None
    floor: bool = False
    mu_floor: float = 0.0
    floor_stiffness: float | None = None
    floor_damping: float | None = None
    floor_torsional_friction: float = 0.0
    floor_rolling_friction: float = 0.0
    condim: int | None = None
    impratio: float = 1.0
    solver: str = "Newton"
    iterations: int = 100
    tolerance: float = 1.0e-8
    max_overlap_fraction: float = 0.2
    check_every: int = 100
    force: bool = False

    def __post_init__(self) -> None:
        for name in ("dt", "wall_thickness", "impedance", "impratio", "tolerance", "max_overlap_fraction", "mu_floor",
                     "floor_torsional_friction", "floor_rolling_friction"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"MujocoConfig.{name} must be a finite number, got {value!r}")
            object.__setattr__(self, name, float(value))
        for name in ("damping_disk", "damping_wall", "friction_damping", "floor_damping"):
            value = getattr(self, name)
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise ValueError(f"MujocoConfig.{name} must be None or a number >= 0 1/s, got {value!r}")
            object.__setattr__(self, name, float(value))
        for name in ("dt", "wall_thickness", "impratio", "tolerance"):
            if getattr(self, name) <= 0:
                raise ValueError(f"MujocoConfig.{name} must be > 0, got {getattr(self, name)!r}")
        if not 0.0001 <= self.impedance <= 0.9999:
            raise ValueError(f"MujocoConfig.impedance must be in [0.0001, 0.9999] (MuJoCo's range), got "
                             f"{self.impedance!r}")
        if not 0.0 < self.max_overlap_fraction <= 1.0:
            raise ValueError(f"MujocoConfig.max_overlap_fraction must be in (0, 1], got {self.max_overlap_fraction!r}")
        for name, low in (("wall_segments", 8), ("iterations", 1), ("check_every", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ValueError(f"MujocoConfig.{name} must be an integer >= {low}, got {value!r}")
        if self.cone not in CONES:
            raise ValueError(f"MujocoConfig.cone must be one of {CONES}, got {self.cone!r}")
        if self.solver not in SOLVERS:
            raise ValueError(f"MujocoConfig.solver must be one of {SOLVERS}, got {self.solver!r}")
        if self.friction_damping is not None and self.cone != "elliptic":
            raise ValueError("MujocoConfig.friction_damping needs cone='elliptic' (MuJoCo applies solreffriction "
                             f"to elliptic cones only), got cone={self.cone!r}")
        if self.mu_floor < 0:
            raise ValueError(f"MujocoConfig.mu_floor must be >= 0, got {self.mu_floor!r}")
        if not isinstance(self.floor, bool):
            raise ValueError(f"MujocoConfig.floor must be a bool, got {self.floor!r}")
        self._check_floor_contact()
        if self.floor and self.friction_damping is not None:
            raise ValueError("MujocoConfig.friction_damping is not available with floor=True (explicit pairs with the "
                             "floor are not built); leave friction_damping=None")
        if not isinstance(self.force, bool):
            raise ValueError(f"MujocoConfig.force must be a bool, got {self.force!r}")
        if self.condim is not None and (isinstance(self.condim, bool) or self.condim not in (1, 3)):
            raise ValueError(f"MujocoConfig.condim must be None, 1 or 3, got {self.condim!r}")
        if self.condim is not None and self.floor:
            raise ValueError("MujocoConfig.condim is used with floor=False only (the floor model keeps condim 3 for "
                             f"the disk-disk and disk-wall contacts), got condim={self.condim!r}; leave it None")
        if self.condim == 1 and self.friction_damping is not None:
            raise ValueError("MujocoConfig.condim=1 has no friction rows for friction_damping to damp; leave "
                             "friction_damping=None or condim at None or 3")

    def _check_floor_contact(self) -> None:
        value = self.floor_stiffness
        if value is not None:
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
                raise ValueError(f"MujocoConfig.floor_stiffness must be None or a number > 0 dyn/cm, got {value!r}")
            object.__setattr__(self, "floor_stiffness", float(value))
        for name in ("floor_torsional_friction", "floor_rolling_friction"):
            if getattr(self, name) < 0:
                raise ValueError(f"MujocoConfig.{name} must be >= 0 cm, got {getattr(self, name)!r}")
            if getattr(self, name) > 0 and self.mu_floor == 0:
                raise ValueError(f"MujocoConfig.{name} needs mu_floor > 0 (a frictionless floor contact has no "
                                 f"friction rows), got mu_floor=0")
        # A floor setting without the floor would be recorded but never run: refused rather than mislabelled.
        given = [name for name, default in (("floor_stiffness", None), ("floor_damping", None),
                                            ("floor_torsional_friction", 0.0), ("floor_rolling_friction", 0.0))
                 if getattr(self, name) != default]
        if given and self.floor is not True:
            raise ValueError(f"MujocoConfig.{given[0]} is used with floor=True only, got floor={self.floor!r}")

    @classmethod
    def upgrade_dict(cls, data: dict[str, Any]) -> dict[str, Any]:
        """A stored config dict in today's shape: a planar config written before ``condim`` existed (commit
        d5eaf95) ran condim 3 for every disk-disk and disk-wall contact, MuJoCo's least friction (mjMINMU = 1e-5)
        at mu = 0, so it reads back as condim 3, not as today's automatic choice (condim 1 at mu = 0). A floor
        config keeps None: the floor model has always run condim 3 for these contacts, and refuses the field."""
        data = dict(data)
        if "condim" not in data and data.get("floor") is not True:
            data["condim"] = LEGACY_CONDIM
        return data

    @classmethod
    def upgrade_request(cls, data: dict[str, Any], scenes: list[Scene]) -> dict[str, Any]:
        """A sweep's stored config (its settings.json, the request its rows were run with) in today's shape, given
        the Scenes of the sweep's cells: as :meth:`upgrade_dict`, except where every Scene has mu_disk and
        mu_wall > 0, where the old condim 3 and today's automatic choice build the same model, so a resume with
        today's default is no change (the key is left out, i.e. added with today's value, as any new field)."""
        if "condim" not in data and scenes and all(s.mu_disk > 0 and s.mu_wall > 0 for s in scenes):
            return dict(data)
        return cls.upgrade_dict(data)

    def fixed_condims(self) -> dict[str, int] | None:
        """:meth:`contact_condims` where the config alone decides them (the floor model, friction_damping, an
        explicit condim); None where the Scene's friction coefficients do (condim None, planar)."""
        if self.floor or self.friction_damping is not None:
            return {"disk": 3, "wall": 3}  # the floor model as it always ran; explicit pairs damp friction rows
        if self.condim is not None:
            return {"disk": self.condim, "wall": self.condim}
        return None

    def contact_condims(self, scene: Scene) -> dict[str, int]:
        """{"disk": condim of the disk-disk contacts, "wall": of the disk-wall ones} as built (see ``condim``)."""
        fixed = self.fixed_condims()
        if fixed is not None:
            return fixed
        return {"disk": 1 if scene.mu_disk == 0 else 3, "wall": 1 if scene.mu_wall == 0 else 3}

    def floor_condim(self) -> int:
        """MuJoCo's condim of the sphere-floor contact: 1 (frictionless), 3 (sliding friction), 4 (+ torsional)
        or 6 (+ rolling) [-]."""
        if self.floor_rolling_friction > 0:
            return 6
        if self.floor_torsional_friction > 0:
            return 4
        return 3 if self.mu_floor > 0 else 1

    def _omega_floor(self, scene: Scene) -> float:
        """sqrt(k_f / m) of the floor contact [rad/s], 0 without the floor."""
        if not self.floor:
            return 0.0
        k = scene.stiffness if self.floor_stiffness is None else self.floor_stiffness
        return math.sqrt(k / scene.mass)

    def dt_limit(self, scene: Scene) -> float:
        """Largest dt [s] :meth:`validate` accepts: omega_c dt <= 2 STABILITY_FRACTION for the stiffer
        (disk-disk) contact, omega_c = sqrt(Y / m_eff), or the floor's sqrt(k_f / m) if stiffer, and a plausible
        closing travel inside the guard."""
        omega_c = max(math.sqrt(scene.stiffness / scene.m_eff_disk), self._omega_floor(scene))
        closing = 2.0 * PLAUSIBLE_SPEED_FACTOR * scene.amplitude * scene.omega
        guard = self.max_overlap_fraction * scene.disk_radius
        travel = 0.25 * min(self.wall_thickness, 2.0 * scene.disk_radius)
        limits = [2.0 * STABILITY_FRACTION / omega_c]
        if closing > 0:
            limits += [guard / closing, travel / (PLAUSIBLE_SPEED_FACTOR * scene.amplitude * scene.omega)]
        return min(limits)

    def validate(self, scene: Scene) -> None:
        """Refuse a dt past :meth:`dt_limit` (StabilityError naming dt and the limit; with ``force``: warn) and a
        wall too thick for the dish, friction_damping above FRICTION_DAMPING_MAX_N disks and condim=1 with
        friction, and a near-elastic restitution no damping b >= 0 reaches (ValueError)."""
        from .headon import check_restitution

        check_restitution(scene, self.dt, self.impedance,
                          [k for k, b in (("disk", self.damping_disk), ("wall", self.damping_wall)) if b is None])
        if self.condim == 1 and (scene.mu_disk > 0 or scene.mu_wall > 0):
            raise ValueError(f"MujocoConfig.condim=1 drops the friction rows, so it needs Scene.mu_disk = "
                             f"Scene.mu_wall = 0, got mu_disk={scene.mu_disk:g}, mu_wall={scene.mu_wall:g}; leave "
                             f"condim=None (1 where a coefficient is 0, 3 elsewhere)")
        if self.friction_damping is not None and scene.n > FRICTION_DAMPING_MAX_N:
            raise ValueError(f"MujocoConfig.friction_damping needs N <= {FRICTION_DAMPING_MAX_N} disks, got "
                             f"Scene.n={scene.n}: it makes every disk-disk and disk-wall pair an explicit MuJoCo "
                             f"<pair> (all pairs, tested every step); leave friction_damping=None")
        if self.wall_thickness / 2.0 >= 0.5 * scene.dish_radius:
            raise ValueError(f"MujocoConfig.wall_thickness={self.wall_thickness} cm is too thick for a dish of "
                             f"radius {scene.dish_radius} cm (needs < {scene.dish_radius} cm)")
        if self.friction_damping is not None and self.friction_damping * self.dt > FRICTION_DAMPING_DT_MAX:
            msg = (f"MujocoConfig.friction_damping={self.friction_damping:g} 1/s with dt={self.dt:.4g} s: "
                   f"friction_damping*dt = {self.friction_damping * self.dt:.3g} > {FRICTION_DAMPING_DT_MAX} (the "
                   f"explicit friction rows overshoot); use friction_damping <= "
                   f"{FRICTION_DAMPING_DT_MAX / self.dt:.4g} 1/s, a smaller dt, or force=True")
            if not self.force:
                raise StabilityError(msg)
            warnings.warn(msg + "; running anyway (force=True)", RuntimeWarning, stacklevel=2)
        if self.floor_damping is not None and self.floor_damping * self.dt > 1.0:
            msg = (f"MujocoConfig.floor_damping={self.floor_damping:g} 1/s with dt={self.dt:.4g} s: floor_damping*dt "
                   f"= {self.floor_damping * self.dt:.3g} > 1 (the explicit dashpot reverses the approach within a "
                   f"step); use floor_damping <= {1.0 / self.dt:.4g} 1/s, a smaller dt, or force=True")
            if not self.force:
                raise StabilityError(msg)
            warnings.warn(msg + "; running anyway (force=True)", RuntimeWarning, stacklevel=2)
        limit = self.dt_limit(scene)
        if self.dt > limit * (1 + 1e-12):
            omega_disk = math.sqrt(scene.stiffness / scene.m_eff_disk)
            omega_c = max(omega_disk, self._omega_floor(scene))
            which = "" if omega_c == omega_disk else " of the floor contact (floor_stiffness)"
            msg = (f"MujocoConfig.dt={self.dt:.4g} s is past the stability guard{which}: dt <= {limit:.4g} s "
                   f"(omega_c dt = {omega_c * self.dt:.3g}, explicit contact spring stable below 2, guarded at "
                   f"{2 * STABILITY_FRACTION:g}; per-step travel inside the overlap guard)")
            if not self.force:
                raise StabilityError(msg + "; use a smaller dt or force=True")
            warnings.warn(msg + "; running anyway (force=True)", RuntimeWarning, stacklevel=2)

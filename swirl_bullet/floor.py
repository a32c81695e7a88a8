"""Bullet on the dish's floor (``BulletConfig(floor=True)``): solid spheres in 3-D under gravity. CGS units.

* **Bodies**: each disk is a free rigid body (``useMaximalCoordinates``: a ``btRigidBody``, six degrees of
  freedom) carrying the Scene's mass and I = k m R^2 (``Scene(inertia_factor=0.4)`` for solid spheres; another
  k runs with one warning). The floor is a static plane z = 0, the wall the planar mode's M static boxes, raised
  to span z = -R .. 3R. All contacts are rigid-rigid, so Bullet's ``btSequentialImpulseConstraintSolver`` solves
  them (the planar mode's multibodies go through ``btMultiBodyConstraintSolver``).
* **Dish frame**, as the planar mode: floor and wall are static in the dish's frame and every sphere feels the
  uniform fictitious gravity -a_d(t) at its centre of mass besides g = 981 cm/s^2 along -z (the frame
  translates without rotating, so no torque and the angular velocities are the lab's); Bullet's rigid bodies
  integrate velocities, solve, then move positions (lag 1, :mod:`reference_dem.dish_frame`).
* **Materials**: Bullet multiplies the two bodies' coefficients. A sphere carries sqrt(e_disk), sqrt(mu_disk)
  and rolling friction 0; the floor e_floor / sqrt(e_disk), mu_floor / sqrt(mu_disk) and
  ``floor_rolling_friction`` / sqrt(mu_disk). Bullet's combined rolling friction of a contact is
  rf_0 mu_1 + rf_1 mu_0 (``btManifoldResult::calculateCombinedRollingFriction``), so the floor contact gets
  exactly ``floor_rolling_friction`` and the sphere-sphere and sphere-wall contacts none.
* **Bullet's rolling friction** (bulletphysics/bullet3 at 6c888f4, VERSION 3.27 as pybullet 3.2.7,
  ``src/BulletDynamics/ConstraintSolver/btSequentialImpulseConstraintSolver.cpp``: ``convertContact`` and
  ``solveSingleIteration``): for a contact with combined
  rolling friction mu_r > 0 it adds three angular-only constraint rows (``setupTorsionalFrictionConstraint``:
  no linear part, no contact-point lever): one about the normal (the spinning friction, 0 here) and two about
  in-plane axes (``btPlaneSpace1`` of the normal), each driving the relative angular velocity about its axis to
  zero with its torque impulse clamped to +- min(mu_r P_n, mu_r), P_n the contact's normal impulse of the step.
  So mu_r is a length [cm]: the torque is capped at mu_r |F_N| per in-plane axis (a box, not a disk, in the
  plane), the classical coefficient of rolling resistance. The second clamp (a torque impulse compared with
  mu_r itself, dimensionally a unit of Bullet's) binds only when a step's normal impulse exceeds 1 g cm/s
  (|F_N| > 1/dt = 5000 dyn ~ 3 m g at dt = 2e-4 s: a landing, never a resting sphere). A sphere rolling on a
  level floor (its contact keeping v = R w through the sliding friction) then decelerates at
  mu_r g / (R (1 + k)) = (5/7) mu_r g / R and stops. ``swirl study floor``'s mu_roll (torque cap over R |F_N|)
  is ``floor_rolling_friction = mu_roll R`` (``studies/engines/bullet.py``).
* **Records**: the Trajectory keeps x, y, the in-plane velocity, the yaw of the body's x axis and the lab
  omega_z in its usual fields (every observable unchanged), z (T, N) and the angular velocity vector
  ``spin_xyz`` (T, N, 3) as the floor's fields (not with ``keep_frames``); ``info["floor"]`` (every step):
  ``resting_penetration`` (Bullet keeps a resting sphere 1.0e-5 cm into the plane: measured, whatever dt),
  ``max_hop`` (highest centre above z = R), ``max_floor_penetration`` (R - lowest centre), both also over R,
  and ``airborne_fraction`` (sphere-steps with the centre at or above z = R); ``info["floor_contact"]`` (the
  recorded frames, the core's one definition for every floor engine: :mod:`reference_dem.floor_contact`).
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np

from reference_dem import driver
from reference_dem.dish_frame import fictitious_gravity, to_dish_frame, to_lab_frame
from reference_dem.errors import SimulationError
from reference_dem.floor_contact import FloorContact
from reference_dem.scene import Scene
from reference_dem.state import State, initial_arrays, split_floor_initial

from . import engine as planar

#: Gravity [cm/s^2] along -z (as the other floors: reference_dem.dem.floor.GRAVITY, MuJoCo's).
GRAVITY = 981.0
#: I / (m R^2) of a solid sphere.
SPHERE = 0.4
#: Measured depth [cm] at which Bullet keeps a sphere resting on its plane (dt = 1e-4 .. 4e-4 s).
RESTING_PENETRATION = 1.0e-5


class FloorStepper(planar.BulletStepper):
    """The floor mode under the core's run driver: one Scene a run, the planar stepper's client and wall."""

    def take_initial(self, scenes: list[Scene], config: Any, inits: list) -> list:
        (scene,), (init,) = scenes, inits
        init, self.extra = split_floor_initial(init, scene.n, finite=True)
        return [init]

    def build(self, scenes: list[Scene], config: Any, starts: list[State]) -> None:
        pb = self.pb
        (scene,), (st,) = scenes, starts
        if scene.inertia_factor != SPHERE:  # legitimate (a hollow sphere), but the Scene default is a disk's
            warnings.warn(f"floor=True with Scene.inertia_factor={scene.inertia_factor:g}: a solid sphere has "
                          f"{SPHERE:g} (Scene(inertia_factor=0.4))", RuntimeWarning, stacklevel=4)
        self.scene, self.config, self.dt = scene, config, config.dt
        pos, vel, angle, spin = initial_arrays(scene.n, st.pos, st.vel, st.angle, st.spin)
        pos, vel = to_dish_frame(scene, config.dt, 0.0, pos, vel, planar.LAG)
        r = scene.disk_radius
        z = self.extra.get("z", np.full(scene.n, r))
        vz = self.extra.get("vz", np.zeros(scene.n))
        w = self.extra.get("spin_xyz", np.stack([np.zeros(scene.n), np.zeros(scene.n), spin], axis=1))
        self.client = c = pb.connect(pb.DIRECT)
        pb.setPhysicsEngineParameter(fixedTimeStep=config.dt, numSubSteps=0, numSolverIterations=config.iterations,
                                     erp=config.erp, contactERP=config.erp, frictionERP=config.erp,
                                     restitutionVelocityThreshold=0.0, deterministicOverlappingPairs=1,
                                     contactBreakingThreshold=config.breaking_threshold, physicsClientId=c)
        self.api = pb.getAPIVersion(physicsClientId=c)
        e_d, mu_d = math.sqrt(scene.restitution_disk), math.sqrt(scene.mu_disk)
        self.wall_radius_error = self._add_ring(e_d, mu_d)
        self._add_floor(e_d, mu_d)
        self.disks = [self._add_sphere(pos[i], z[i], vel[i], vz[i], angle[i], w[i], e_d, mu_d) for i in range(scene.n)]
        self._k0, self._g = 0, []
        n, nf = scene.n, self.schedule.n_frames
        self.top, self.bottom = z.astype(float).copy(), z.astype(float).copy()
        self.airborne = 0
        self.rec_z, self.rec_w = np.empty((nf, n)), np.empty((nf, n, 3))
        self.contact = FloorContact(r)  # the recorded frames' heights (reference_dem.floor_contact)

    def _add_ring(self, e_d: float, mu_d: float) -> float:
        pb, c, scene, cfg = self.pb, self.client, self.scene, self.config
        r_f, err = planar.ring_geometry(scene, cfg)
        m, w, r = cfg.wall_segments, cfg.wall_thickness, scene.disk_radius
        half = [r_f * math.tan(math.pi / m) * (1 + 1e-9), w / 2, 2 * r]
        box = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=c)
        e_wall = scene.restitution_wall / e_d
        mu_wall = scene.mu_wall / mu_d if mu_d > 0 else 0.0
        for k in range(m):
            t = planar.face_angle(k, m)
            wall = pb.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=box, useMaximalCoordinates=True,
                                      basePosition=[(r_f + w / 2) * math.cos(t), (r_f + w / 2) * math.sin(t), r],
                                      baseOrientation=pb.getQuaternionFromEuler([0.0, 0.0, t + math.pi / 2]),
                                      physicsClientId=c)
            pb.changeDynamics(wall, -1, restitution=e_wall, lateralFriction=mu_wall, rollingFriction=0.0,
                              spinningFriction=0.0, physicsClientId=c)
        return err

    def _add_floor(self, e_d: float, mu_d: float) -> None:
        pb, c, cfg = self.pb, self.client, self.config
        plane = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=c)
        self.floor_body = pb.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=plane, useMaximalCoordinates=True,
                                             physicsClientId=c)
        pb.changeDynamics(self.floor_body, -1, restitution=cfg.floor_restitution / e_d,
                          lateralFriction=cfg.mu_floor / mu_d if mu_d > 0 else 0.0,
                          rollingFriction=cfg.floor_rolling_friction / mu_d if mu_d > 0 else 0.0,
                          spinningFriction=0.0, physicsClientId=c)

    def _add_sphere(self, p, z, v, vz, angle, w, e: float, mu: float) -> int:
        pb, c, scene = self.pb, self.client, self.scene
        shape = pb.createCollisionShape(pb.GEOM_SPHERE, radius=scene.disk_radius, physicsClientId=c)
        body = pb.createMultiBody(baseMass=scene.mass, baseCollisionShapeIndex=shape, useMaximalCoordinates=True,
                                  basePosition=[float(p[0]), float(p[1]), float(z)],
                                  baseOrientation=pb.getQuaternionFromEuler([0.0, 0.0, float(angle)]),
                                  physicsClientId=c)
        # The mass again with the inertia: pybullet 3.2.7 sets a maximal-coordinate body's mass to 0 when
        # localInertiaDiagonal comes alone (measured: getDynamicsInfo said 0 g, and the sphere went NaN).
        # pybullet's rigid bodies default to linear and angular damping 0.04: none here.
        inertia = scene.inertia
        pb.changeDynamics(body, -1, mass=scene.mass, localInertiaDiagonal=[inertia] * 3, restitution=e,
                          lateralFriction=mu, rollingFriction=0.0, spinningFriction=0.0, linearDamping=0.0,
                          angularDamping=0.0, activationState=pb.ACTIVATION_STATE_DISABLE_SLEEPING,
                          physicsClientId=c)
        pb.resetBaseVelocity(body, [float(v[0]), float(v[1]), float(vz)], [float(x) for x in w], physicsClientId=c)
        return body

    def step(self, k0: int, k1: int) -> None:
        pb, c, dt = self.pb, self.client, self.dt
        set_gravity, step, where = pb.setGravity, pb.stepSimulation, pb.getBasePositionAndOrientation
        bodies, top, bottom, r = self.disks, self.top, self.bottom, self.scene.disk_radius
        while k0 < k1:
            if not self._k0 <= k0 < self._k0 + len(self._g):
                end = min(k0 + planar.CHUNK, self.schedule.total_steps)
                self._k0 = k0
                self._g = fictitious_gravity(self.scene, dt, k0, max(end, k0 + 1), planar.LAG).tolist()
            i0, i1 = k0 - self._k0, min(k1, self._k0 + len(self._g)) - self._k0
            for gx, gy in self._g[i0:i1]:
                set_gravity(gx, gy, -GRAVITY, physicsClientId=c)
                step(physicsClientId=c)
                # Every step, so a run's hops and deepest penetration are not only the frames'.
                z = np.array([where(b, physicsClientId=c)[0][2] for b in bodies])
                np.maximum(top, z, out=top)
                np.minimum(bottom, z, out=bottom)
                self.airborne += int((z >= r).sum())
            k0 = self._k0 + i1

    def _state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Dish-frame centres (N, 3) [cm], quaternions (N, 4) (x, y, z, w), velocities (N, 3) [cm/s] and angular
        velocities (N, 3) [rad/s]."""
        pb, c = self.pb, self.client
        where = [pb.getBasePositionAndOrientation(b, physicsClientId=c) for b in self.disks]
        speed = [pb.getBaseVelocity(b, physicsClientId=c) for b in self.disks]
        n = len(self.disks)
        q = np.array([p for p, _ in where], dtype=float).reshape(n, 3)
        quat = np.array([o for _, o in where], dtype=float).reshape(n, 4)
        v = np.array([u for u, _ in speed], dtype=float).reshape(n, 3)
        w = np.array([o for _, o in speed], dtype=float).reshape(n, 3)
        return q, quat, v, w

    def check(self, k: int) -> None:
        q, quat, v, w = state = self._state()
        self._rows = (k, state)
        scene, t = self.scene, k * self.dt
        r = scene.disk_radius
        limit = self.config.max_overlap_fraction * r
        ok = np.isfinite(q).all(1) & np.isfinite(v).all(1) & np.isfinite(w).all(1) & np.isfinite(quat).all(1)
        if not ok.all():
            raise SimulationError("NaN or infinite sphere state", disk=int(np.argmin(ok)), time=t)
        height = np.abs(q[:, 2] - r)
        i = int(np.argmax(height))
        if height[i] > r:
            raise SimulationError(f"sphere left the floor (centre height {q[i, 2]:.4g} cm, radius {r} cm)",
                                  disk=i, time=t)
        if r - q[i, 2] > limit:
            raise SimulationError(f"sphere-floor penetration {r - q[i, 2]:.4g} cm deeper than "
                                  f"max_overlap_fraction*radius = {limit:.4g} cm", disk=i, time=t)
        planar.check_wall(scene, self.config, q[:, :2], t)
        planar.check_pairs(q, r, limit, t)

    def read(self, k: int) -> tuple:
        q, quat, v, w = self._rows[1] if getattr(self, "_rows", (None,))[0] == k else self._state()
        sched = self.schedule
        frame = (k - sched.settle_steps) // sched.sample_every
        self.rec_z[frame], self.rec_w[frame] = q[:, 2], w
        self.contact.add(q[:, 2])
        p, u = to_lab_frame(self.scene, self.dt, k * self.dt, q[:, :2], v[:, :2], planar.LAG)
        x, y, zq, wq = quat[:, 0], quat[:, 1], quat[:, 2], quat[:, 3]
        yaw = np.arctan2(2 * (wq * zq + x * y), 1 - 2 * (y * y + zq * zq))
        return p, u, yaw, w[:, 2].copy(), None

    def floor_record(self) -> dict[str, float]:
        """The run's hops and floor penetration over every step (module docstring) [cm, and over R]."""
        r, n = self.scene.disk_radius, self.scene.n
        hop = float(np.max(self.top) - r)
        deepest = float(r - np.min(self.bottom))
        steps = max(1, self.schedule.total_steps * n)
        return {"resting_penetration": RESTING_PENETRATION, "max_hop": hop, "max_hop_over_r": hop / r,
                "max_floor_penetration": deepest, "max_floor_penetration_over_r": deepest / r,
                "airborne_fraction": self.airborne / steps}

    def system_extras(self, s: int) -> tuple[dict[str, Any], dict[str, Any]]:
        return {"floor": self.floor_record(), "floor_contact": self.contact.result()}, {"z": self.rec_z,
                                                                                       "spin_xyz": self.rec_w}

    def info(self) -> dict[str, Any]:
        return {**super().info(), "bodies": "rigid spheres (btRigidBody), static plane and ring"}


def simulate(scene: Scene, config: Any = None, **kw: Any) -> Any:
    """``swirl_bullet.simulate``: the planar mode (:func:`swirl_bullet.engine.simulate`) or, for
    ``config.floor``, this module's (same arguments and returns; on the floor ``initial`` may also give
    ``reference_dem.state.FLOOR_KEYS``, and the Trajectory has ``z`` (T, N) [cm] and ``spin_xyz`` (T, N, 3) [rad/s])."""
    if config is None or not getattr(config, "floor", False):
        return planar.simulate(scene, config, **kw)
    return driver.simulate(FloorStepper(), scene, config, **kw)

"""Bullet (``swirl_bullet``, optional extra ``bullet``): planar spheres (multibodies on prismatic x, y and revolute z
joints) against a static ring in the dish's frame, sequential impulses. The registry loads without pybullet;
running it then raises one line saying how to install it. CGS units."""

from __future__ import annotations

import dataclasses

from reference_dem import Scene
from studies.bench.families import Family, Setting, generic_family, snap

from .base import Engine

#: ``swirl bench accuracy``'s Bullet settings [s], [-]: dt at the default iterations (2e-3 s is past the guard), and
#: the iterations at the default dt (``swirl bench bullet``'s ladders without their ends).
BENCH_DTS = (1e-3, 5e-4, 2e-4)
BENCH_ITERATIONS = (10, 25, 100)
#: Its observable level: Bullet's steps are dear (3.5 CPU s a simulated second at N = 37), so N = 37 alone (where
#: f moves with dt: studies/results/bench/bullet), 2 seeds of 5 + 10 periods, the converged run at dt = 1e-4 s,
#: 4 seeds of 5 + 15 periods.
BENCH_OBS_PLAN = {"ns": (37,), "seeds": 2, "settle": 5.0, "periods": 10.0, "ref_seeds": 4, "ref_periods": 15.0}


@dataclasses.dataclass(frozen=True)
class BulletFamily(Family):
    """A :class:`Family` with its own observable plan (``studies.bench.accuracy.obs_plan`` reads ``obs_plan``)."""

    obs_plan: dict = dataclasses.field(default_factory=lambda: dict(BENCH_OBS_PLAN))


class BulletEngine(Engine):
    """Bullet (``swirl_bullet``): planar multibody spheres, sequential impulses with restitution by product of the
    bodies' coefficients, Coulomb friction, no positional correction (``BulletConfig.erp`` = 0)."""

    name = "bullet"
    label = "sequential impulses (Bullet)"
    contact_model = ("impulses: restitution e per contact kind, Coulomb friction mu, no tangential spring, "
                     "no position correction (Bullet multibodies, planar joints)")
    code = "swirl_bullet"
    batched = False
    #: Magenta: CIELAB distance 56 from the nearest other engine or fallback colour (test_figure_labels).
    style = {"color": "#ff00ff", "marker": "P"}
    #: Measured: N = 37, 3 periods at dt = 1e-3 s, 50 iterations: 1.15 ms of CPU a step (10 iterations: 0.72 ms)
    #: on the loaded 2-core machine: ~3.1e-5 s per disk-step (pybullet's multibody pipeline, three joints a disk;
    #: studies/results/bench/bullet/bench_bullet.md has the cost per step at each dt).
    cost_per_disk_step = 3.1e-5
    #: No tangential viscosity and no contact stiffness: restitution and friction only.
    unused_scene_fields = ("gamma_t",)
    #: The floor's fields (swirl_bullet.floor_config.FLOOR_FIELDS): a run on the floor says so in its contact_model.
    law_fields = ("floor", "mu_floor", "floor_rolling_friction", "floor_restitution")
    #: A run on the floor (free rigid spheres, the floor's rows) per planar run of the same N at the same dt (the
    #: planar mode's joints cost more): the floor study's runs took 0.61-1.02x the planar rows of the measured
    #: table at N = 10, 26, 37 (CPU, set-up included, mu_floor 0.1-0.5 with and without rolling friction, two
    #: sessions at load 8-11 on 2 cores; studies/results/bench/cost/floor_study_cost.csv holds the second);
    #: 0.61x (mu_floor = 0) and 0.81x (0.5) at N = 37 in the first half period from the placement. :meth:`cost`
    #: prices the floor from those rows; the generic 3.1e-5 s a disk-step times 0.8 was 2-2.6x its CPU time.
    floor_cost_factor = 0.8
    #: keep_frames: the observables accumulate while the run goes (the core driver's streaming).
    streams = True
    #: ``swirl bench bullet``: largest stable dt, f against dt and solver iterations.
    benches = ("studies.bench.bullet_bench",)
    #: The engine ``swirl bench bullet --only elastic`` runs beside it in the same Scenes: Chipmunk's sequential
    #: impulses, the other impulse engine of the planar dish.
    compared_with = "pymunk"

    @property
    def config_class(self) -> type:  # type: ignore[override]
        from swirl_bullet.config import BulletConfig

        return BulletConfig

    def _run(self, scenes, config, *, seeds, states, periods, settle, sample_every, fields, progress,
             keep_frames=None):
        from swirl_bullet import simulate
        from swirl_bullet.engine import pybullet

        pybullet()  # one line saying how to install it, before any work
        kw = dict(periods=periods, settle=settle, sample_every=sample_every, fields=fields, keep_frames=keep_frames)
        return self.one_at_a_time(lambda sc, seed, state, progress: simulate(sc, config, seed=seed, initial=state,
                                                                             progress=progress, **kw),
                                  scenes, seeds, states, progress)

    #: The contact law of a run on the floor (the planar one names its joints).
    floor_contact_model = ("impulses: restitution e per contact kind, Coulomb friction mu, no tangential spring, "
                           "no position correction (Bullet rigid spheres in 3-D on the floor)")

    def describe_contact(self, config):
        """The planar contact model, or on the floor the floor's, with the non-default floor fields named."""
        text = super().describe_contact(config)
        return text.replace(self.contact_model, self.floor_contact_model, 1) if config.floor else text

    # ---- label-only (studies.physics.LABEL_ONLY: not in the physics fingerprint) -----------------------------
    def floor_words(self, config):
        """The floor contact as ``config`` runs it, "" off the floor: its Coulomb coefficient, restitution and
        Bullet's rolling friction (a length mu_r [cm], the torque cap mu_r |F_N|; the study's mu_roll = mu_r / R,
        :meth:`floor_settings`), or none."""
        if not config.floor:
            return ""
        mu, rolling = config.mu_floor, config.floor_rolling_friction
        friction = f"μ_floor = {mu:g} (Coulomb)" if mu else "frictionless (μ_floor = 0)"
        roll = (f"μ_roll = {rolling / Scene().disk_radius:.4g} (Bullet's rolling friction, μ_r = μ_roll R = "
                f"{rolling:.4g} cm)" if rolling else "no rolling friction")
        return f"floor: {friction}, restitution {config.floor_restitution:g}, {roll}"

    def describe_floor_contact(self, config):
        """The ``contact_model`` words of a run on the floor (:attr:`floor_contact_model` and
        :meth:`floor_words`); "" off the floor."""
        return f"{self.floor_contact_model}; {self.floor_words(config)}" if config.floor else ""

    def disk_step_cost(self, config):
        return self.cost_per_disk_step * (self.floor_cost_factor if config.floor else 1.0)

    def cost_variant(self, config):
        # The floor has no rows in engine_cost.csv: its own variant (cost prices it from the planar rows).
        return "bullet-floor" if config.floor else self.name

    def cost(self, scene, config, periods, settle=0.0):
        """On the floor: :attr:`floor_cost_factor` times the planar model's measured cost of the same N, dt and
        run length (engine_cost.csv's ``bullet`` rows); off it, the table's model."""
        if not config.floor:
            return super().cost(scene, config, periods, settle)
        planar = config.replace(floor=False, mu_floor=0.0, floor_rolling_friction=0.0, floor_restitution=0.0)
        return self.floor_cost_factor * super().cost(scene, planar, periods, settle)

    def batch_cost(self, scenes, config, periods, settle=0.0):
        # Not batched: a task's runs one after the other, each priced by cost (the floor's from the planar rows).
        return sum(self.cost(sc, config, periods, settle) for sc in scenes)

    rolling_model = "Bullet's rolling friction, μ_r = μ_roll R"

    def floor_settings(self, mu_floor, mu_roll=0.0):
        """BulletConfig's floor (docs/engines.md "On a floor"): rolling resistance is Bullet's rolling friction,
        a length mu_r [cm] capping the torque at mu_r |F_N|, so the study's mu_roll (the cap over R |F_N|) is
        mu_r = mu_roll R with R the paper's sphere radius (``Scene().disk_radius`` = 0.6115 cm)."""
        return {"floor": True, "mu_floor": float(mu_floor),
                "floor_rolling_friction": float(mu_roll) * Scene().disk_radius}
    def bench_family(self):
        """Work-precision over dt and solver iterations; the impact errors are the generic probe's (restitution);
        the short-horizon reference dt = 2.5e-5 s with 100 iterations, the observable one dt = 1e-4 s (itself not
        shown converged: f still moves at 2e-4 s)."""
        d = self.default_config()

        def settings(quick: bool) -> list[Setting]:
            dts = BENCH_DTS if not quick else (d.dt,)
            out = [Setting(self.name, f"dt (it={d.iterations})", f"dt={dt:g}", d.replace(dt=snap(dt)),
                           d.replace(dt=snap(dt)) == d) for dt in dts]
            return out + [Setting(self.name, f"iterations (dt={d.dt:g})", f"iterations={it}", d.replace(iterations=it))
                          for it in (BENCH_ITERATIONS if not quick else ())]

        generic = {f.name: getattr(generic_family(self), f.name) for f in dataclasses.fields(Family)}
        return BulletFamily(**{
            **generic, "settings": settings, "columns": lambda c: {"iterations": c.iterations},
            "reference_config": lambda: d.replace(dt=snap(2.5e-5), iterations=100),
            "obs_reference": lambda quick: d.replace(dt=1e-4),
            "describe_reference": lambda c: f"dt = {c.dt:g} s, {c.iterations} iterations",
            "anchor_at_default": True})

    def wall_face(self, scene, config, phi):
        """The ring of M flat boxes: R_f / cos(off) from the centre, ``off`` the angle from the nearest face's
        middle (middles at odd multiples of pi / M, as pymunk's and Box2D's rings; 2.7 cm inside R at a middle
        at R = 1e4 cm)."""
        from swirl_bullet.engine import wall_face

        return float(wall_face(scene, config, phi))

    def guard_limit(self, scene, config):
        return float(config.dt_limit(scene))

    def cost_calibration_periods(self, variant):
        # One period for the cost benchmark's calibration run: its steps are dear (0.84 ms at N = 37).
        return 1.0


BULLET = BulletEngine()

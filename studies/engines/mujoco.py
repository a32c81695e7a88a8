"""MuJoCo (``swirl_mujoco``, optional extra ``mujoco``): soft-constraint contacts solved by convex optimisation,
planar disks and a ring wall on a driven body. The registry loads without mujoco; running it then raises one
line saying how to install it. CGS units."""

from __future__ import annotations

from reference_dem import Scene

from .base import Engine


class MujocoEngine(Engine):
    """MuJoCo (``swirl_mujoco``, optional extra ``mujoco``): soft-constraint contacts solved by convex optimisation,
    planar disks and a ring wall on a driven body. The registry loads without mujoco; running it then raises one
    line saying how to install it."""

    name = "mujoco"
    label = "soft constraints (MuJoCo)"
    contact_model = "soft constraints, regularised friction cone, no tangential spring (MuJoCo)"
    code = "swirl_mujoco"
    batched = False
    #: Its own colour (box2d has the purple diamond; the orange it had was pymunk's red at a glance, CIELAB
    #: distance 25): every engine keeps a curve of its own in shared figures.
    style = {"color": "#b8860b", "marker": "v"}
    benches = ("studies.bench.mujoco_bench",)
    #: Measured at dt = 2e-4 s (studies/results/bench/mujoco/bench_mujoco_dt.md, CPU time): 56 us a step at
    #: N = 26 and 142 at N = 37, ~4e-6 s per disk-step in the dense packs near N_c (the elliptic-cone Newton
    #: solve dominates).
    cost_per_disk_step = 4e-6
    #: A run on the floor (spheres, 6 dof each, the floor's contact rows) per planar run at the same dt:
    #: 2.3x (mu_floor = 0) and 3.3x (0.5) in a settled pack at N = 37 (studies/results/mujoco_floor/cost.csv).
    floor_cost_factor = 3.0
    #: A regularised friction cone: no tangential viscous rate.
    unused_scene_fields = ("gamma_t",)
    #: keep_frames: the observables accumulate while the run goes (memory independent of its length).
    streams = True
    bytes_per_disk = 20e3  # measured 26 kB a disk at N = 1e4 (32 kB at 5e3)

    #: The words of each contact kind by its MuJoCo condim: 3 is the regularised cone (at mu = 0 with MuJoCo's
    #: least coefficient, 1e-5), 1 the normal row alone (MujocoConfig.condim).
    CONDIM_WORDS = {3: "regularised friction cone", 1: "frictionless (condim 1: no friction rows)"}

    def describe_contact(self, config):
        """The contact model as ``config`` runs it where the config alone decides its condims; else the rule
        (:meth:`describe_contact_in` with the Scene names the kinds' condims)."""
        return self.describe_contact_in(config, None)

    def describe_contact_in(self, config, scene):
        """The words of the condims that ran (``MujocoConfig.contact_condims``): the cone words of
        :attr:`contact_model` where both kinds ran condim 3 (the floor model always: its floor contact is named by
        its settings), "frictionless (condim 1 ...)" where both ran 1, each kind named where they differ. With
        condim None on the planar model and no ``scene``, the rule itself (1 where a coefficient is 0)."""
        condims = config.fixed_condims() if scene is None else config.contact_condims(scene)
        if condims is None:
            return ("soft constraints, regularised friction cone where the friction coefficient is > 0, "
                    "frictionless (condim 1: no friction rows) where it is 0, no tangential spring (MuJoCo)")
        disk, wall = condims["disk"], condims["wall"]
        if disk == wall == 3:
            return self.contact_model
        if disk == wall:
            return f"soft constraints, {self.CONDIM_WORDS[disk]}, no tangential spring (MuJoCo)"
        return (f"soft constraints, disk-disk {self.CONDIM_WORDS[disk]}, disk-wall {self.CONDIM_WORDS[wall]}, "
                "no tangential spring (MuJoCo)")

    # ---- label-only (studies.physics.LABEL_ONLY: not in the physics fingerprint) -----------------------------
    def floor_words(self, config):
        """The floor contact as ``config`` runs it, "" off the floor: MuJoCo's condim of the sphere-floor contact
        (``MujocoConfig.floor_condim``: 1 frictionless, 3 sliding friction, 4 + torsional, 6 + rolling) with its
        coefficients, the floor's spring and damping. Condim 3 and condim 6 are other floors: a row says which."""
        if not config.floor:
            return ""
        condim, mu = config.floor_condim(), config.mu_floor
        rolling, torsional = config.floor_rolling_friction, config.floor_torsional_friction
        least = "0 (MuJoCo's least, 1e-5 cm)"
        rows = {1: "frictionless (μ_floor = 0: the normal row alone)",
                3: f"μ_floor = {mu:g} ({config.cone} cone), no rolling or torsional friction",
                4: f"μ_floor = {mu:g} ({config.cone} cone), torsional friction μ_t = {torsional:g} cm, no rolling "
                   "friction",
                6: f"μ_floor = {mu:g} ({config.cone} cone), rolling friction μ_r = {rolling:g} cm, torsional "
                   f"friction μ_t = {f'{torsional:g} cm' if torsional else least}"}[condim]
        spring = ("k_f = Y (the disk-wall spring)" if config.floor_stiffness is None
                  else f"k_f = {config.floor_stiffness:g} dyn/cm")
        damping = ("b_f = the disk-wall damping" if config.floor_damping is None
                   else f"b_f = {config.floor_damping:g} 1/s")
        return f"floor: MuJoCo condim {condim}, {rows}, {spring}, {damping}"

    def changed_settings_in(self, config, scene):
        """:meth:`changed_settings` on ``scene``: condim is no change where the default's rule (condim None) builds
        the same condims for ``config`` on ``scene`` (``MujocoConfig.contact_condims``): condim 3 where mu_disk and
        mu_wall > 0, or with friction_damping (its explicit pairs run condim 3), condim 1 where both are 0. A
        planar config stored before the field reads back as the condim 3 it ran (``MujocoConfig.upgrade_dict``):
        at the paper's friction that is the default model. Without a ``scene``, the condim as stored."""
        changed = self.changed_settings(config)
        if scene is None or "condim" not in changed:
            return changed
        try:
            rule = config.replace(condim=self.default_config().condim)
        except ValueError:
            return changed
        if rule.contact_condims(scene) == config.contact_condims(scene):
            del changed["condim"]
        return changed

    def describe_floor_contact(self, config):
        """The ``contact_model`` words of a run on the floor: the sphere contacts' (condim 3, as the floor model
        always ran them) and the floor's (:meth:`floor_words`); "" off the floor."""
        return f"{self.contact_model}; {self.floor_words(config)}" if config.floor else ""

    def contact_words_need_scene(self, config):
        """The planar model with condim None: its condims follow the Scene's mu_disk and mu_wall."""
        return config.fixed_condims() is None

    @property
    def config_class(self) -> type:  # type: ignore[override]
        from swirl_mujoco.config import MujocoConfig

        return MujocoConfig

    def _run(self, scenes, config, *, seeds, states, periods, settle, sample_every, fields, progress,
             keep_frames=None):
        from swirl_mujoco import require, simulate

        require()
        kw = dict(periods=periods, settle=settle, sample_every=sample_every, fields=fields, keep_frames=keep_frames)
        return self.one_at_a_time(lambda sc, seed, state, progress: simulate(sc, config, seed=seed, initial=state,
                                                                             progress=progress, **kw),
                                  scenes, seeds, states, progress)

    def disk_step_cost(self, config):
        return self.cost_per_disk_step * (self.floor_cost_factor if config.floor else 1.0)

    def cost_variant(self, config):
        """The planar model, the frictionless floor, the floor with friction (its friction rows cost ~1.4x
        the frictionless floor: studies/results/mujoco_floor/cost.csv; priced at mu_floor = 0.5), or the floor
        with rolling friction (condim 6: :attr:`rolling_cost_factor` times the friction floor, :meth:`cost`)."""
        if not config.floor:
            return "mujoco"
        if config.floor_condim() == 6:
            return "mujoco-floor-rolling"
        return "mujoco-floor" if config.mu_floor == 0 else "mujoco-floor-friction"

    #: CPU per step on the floor at condim 6 (rolling friction: three more rows per sphere-floor contact) over
    #: condim 3, the same spheres, mu_floor and dt. Measured, not guessed: ``python -m
    #: studies.bench.floor_study_cost --condim-ratio`` (studies/results/bench/cost/mujoco_floor_condim.csv: the
    #: floor study's configs of its cells mu_floor 0.5 with mu_roll 0.01 and 0, from the crystal placement, one
    #: warm process, the runs interleaved, medians of 5 repeats of (1.5-period run - tiny run) per step):
    #: 1.97 at N = 26 (per-repeat 1.3-2.3) and 1.87 at 37 (1.65-1.98), load 2.4-2.5 on 2 cores, nice 10; priced at
    #: their mean. The condim-6 floor has no rows of its own in engine_cost.csv: :meth:`cost` prices it from the
    #: friction floor's (a second calibrated floor variant would double the dearest part of cost_bench).
    rolling_cost_factor = 1.92

    def cost(self, scene, config, periods, settle=0.0):
        """The table's model of :meth:`cost_variant`; the condim-6 floor :attr:`rolling_cost_factor` times the
        condim-3 floor's of the same N, mu_floor, dt and run length (the ``mujoco-floor-friction`` rows)."""
        if self.cost_variant(config) != "mujoco-floor-rolling":
            return super().cost(scene, config, periods, settle)
        sliding = config.replace(floor_rolling_friction=0.0, floor_torsional_friction=0.0)
        return self.rolling_cost_factor * super().cost(scene, sliding, periods, settle)

    def batch_cost(self, scenes, config, periods, settle=0.0):
        # Not batched: a task's runs one after the other, each priced by cost (the condim-6 floor's from condim 3).
        return sum(self.cost(sc, config, periods, settle) for sc in scenes)

    def cost_variants(self):
        return {"mujoco": {}, "mujoco-floor": {"floor": True},
                "mujoco-floor-friction": {"floor": True, "mu_floor": 0.5}}

    def cost_calibration_periods(self, variant):
        # MuJoCo's solver is dearer in the first periods after the crystal start: a full period past its settling.
        return 1.5

    rolling_model = "MuJoCo's rolling friction (condim 6), μ_r = μ_roll R, torsional friction at its default"

    def floor_settings(self, mu_floor, mu_roll=0.0):
        """MujocoConfig's floor (docs/engines.md, MuJoCo "Torsional and rolling friction"): without rolling
        resistance the floor contact is condim 3 (1 at mu_floor = 0), its fields as before rolling was mapped (so
        the committed folders' cells compare equal); with it, MuJoCo's rolling friction, a length mu_r [cm]
        capping the rolling torque at mu_r N (condim 6), so the study's mu_roll (the cap over R N) is
        mu_r = mu_roll R with R the paper's sphere radius (``Scene().disk_radius`` = 0.6115 cm): Bullet's map
        (``studies.engines.bullet``, the same expression, so both engines' cells run the same mu_r to the last
        bit). The torsional coefficient stays at its default (0: MuJoCo's least within condim 6, 1e-5 cm)."""
        floor = {"floor": True, "mu_floor": float(mu_floor)}
        return {**floor, "floor_rolling_friction": float(mu_roll) * Scene().disk_radius} if mu_roll else floor

    def guard_limit(self, scene, config):
        return float(config.dt_limit(scene))

    def impacts(self, config, stiffness=None):
        from swirl_mujoco import require
        from swirl_mujoco.impacts import probe

        require()
        return probe(config, stiffness)

    def wall_face(self, scene, config, phi):
        """The ring of M capsules along chords: the face at a capsule's middle (phi = pi / M) lies
        R_v cos(pi / M) - r_s from the centre."""
        import math

        from swirl_mujoco.model import ring_geometry

        r_v, r_s, _ = ring_geometry(scene, config)
        half = math.pi / config.wall_segments
        off = (phi % (2 * half)) - half
        return r_v * math.cos(half) / math.cos(off) - r_s


MUJOCO = MujocoEngine()

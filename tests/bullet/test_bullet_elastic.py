"""Bullet near restitution 1 at the default config: an undriven frictionless dish of N = 37 keeps its kinetic energy
at e = 1 and only loses it below (a closed form: the walls and the disks are all there is, and no contact may add
energy). With Bullet's own positional correction (erp = 0.2) the same dish's energy grew x21 in 0.5 s at e = 1
and x20 at e = 0.99 (studies/results/bench/bullet/bench_bullet_elastic.md): this test fails there."""

from __future__ import annotations

import pytest

from reference_dem import Scene

pytest.importorskip("pybullet")

from studies.bench.bullet_bench import gamma_for  # noqa: E402
from studies.stress.classify import kinetic, random_velocities, run_batch  # noqa: E402
from swirl_bullet import BulletConfig  # noqa: E402

#: The stress test's bound on an undriven dish's energy growth (studies.stress: ENERGY_GROWTH).
GROWTH = 1.01


def _energy(e_disk: float, config: BulletConfig):
    scene = Scene(n=37, amplitude=0.0, mu_disk=0.0, mu_wall=0.0, gamma_n=gamma_for(e_disk) if e_disk < 1 else 0.0)
    assert scene.restitution_disk == pytest.approx(e_disk, abs=1e-9)
    (tr,) = run_batch("bullet", [scene], config, duration=0.5, seeds=[0], initial=[random_velocities(scene, 0)],
                      sample_dt=2e-3)
    ke = kinetic(tr)
    return ke / ke[0]


def test_an_elastic_frictionless_pack_keeps_its_energy_at_the_default_config():
    # Measured: max 1.003, last 0.996 of the first frame's (2500 steps, many contacts at once in the pack).
    ratio = _energy(1.0, BulletConfig())
    assert ratio.max() <= GROWTH and ratio.min() >= 1 / GROWTH


def test_a_nearly_elastic_pack_only_loses_energy_at_the_default_config():
    # e_disk = 0.99 (e_wall 0.986): measured max 1.000, last 0.30.
    ratio = _energy(0.99, BulletConfig())
    assert ratio.max() <= GROWTH and ratio[-1] < 0.9

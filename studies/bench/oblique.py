"""Oblique-impact table: the three contact models on one disk-wall and one disk-disk impact. CGS units.

``swirl bench oblique [--out studies/results]`` (or ``python -m studies.bench.oblique``) writes
``oblique_impacts.csv`` and ``oblique_impacts.md``: for a disk hitting the wall and for two disks hitting
each other, normal approach speed v_n = 20 cm/s, tangential-to-normal ratio v_t / v_n in
{0, 0.25, 0.5, 1, 2, 3, 5, 10}, no initial spin, the paper's Scene (mu = 0.5, k = I/(m r^2) = 1/2) and each
engine's default config (what the studies run: ``dem`` the paper's viscous law, ``dem-spring`` the
Cundall-Strack spring, ``pymunk`` impulses), every engine reached through ``studies.engines``:

* ``e_n``: normal restitution, -(relative normal velocity after) / v_n;
* ``vt_ratio``: relative tangential velocity of the centres after / before (NaN for v_t = 0);
* ``r_omega_over_vn``: r W' / v_n of the disk whose contact is on its +x side (the wall, or disk 0 of the
  pair; W counterclockwise);

beside the rigid-body Coulomb limits with the Scene's restitution e (e_wall, e_disk) and s = v_t / v_n:
sliding throughout if s >= (1 + 1/k) mu (1 + e) (vt_ratio = 1 - mu (1 + e) / s, r W' / v_n = -mu (1 + e) / k,
half that for a disk of the pair), else rolling at the end (vt_ratio = 1/(1 + k) = 2/3, r W' / v_n =
-s / (1 + k), half for the pair). The wall is flat: dish radius 1e4 cm, the impact at a segment's middle
of pymunk's ring. A soft disk pair stays in contact ~1 ms while sliding past each other at up to 200 cm/s,
so its line of centres turns during the contact (by ~0.16 rad at v_t / v_n = 10): the rigid limits, for an
instantaneous impact, do not hold there for the soft models.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from reference_dem import Scene
from studies import engines
from studies.bench.common import RESULTS, table
from studies.engines.base import WALL_ANGLE
from studies.table import git_revision

#: Normal approach speed [cm/s] and the tangential-to-normal ratios of the table.
V_N = 20.0
RATIOS = (0.0, 0.25, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0)
#: Dish radius [cm]: big, so the wall is flat over the contact (at R = 20 cm a disk sliding at 200 cm/s
#: turns the soft wall's normal by 0.015 rad during the 1.5 ms contact, which raised e_n by 0.15), initial
#: gap [cm] and run length [s] (the contact lasts ~1.5 ms).
DISH_RADIUS = 1e4
GAP = 0.01
DURATION = 0.01
COLUMNS = ["kind", "vt_over_vn", "engine", "e_n", "vt_ratio", "r_omega_over_vn", "rigid_regime",
           "rigid_vt_ratio", "rigid_r_omega_over_vn"]


def rigid_limits(kind: str, s: float, scene: Scene) -> tuple[str, float, float]:
    """(regime, vt_ratio, r W'/v_n) of a rigid Coulomb impact at s = v_t / v_n (see the module docstring)."""
    k, mu, e = scene.inertia_factor, (scene.mu_wall if kind == "wall" else scene.mu_disk), scene.restitution(kind)
    half = 1.0 if kind == "wall" else 0.5
    if s == 0:
        return "head-on", math.nan, 0.0
    if s >= (1 + 1 / k) * mu * (1 + e):
        return "sliding", 1 - mu * (1 + e) / s, -half * mu * (1 + e) / k
    return "rolling", 1 / (1 + k), -half * s / (1 + k)


def impact(engine_name: str, kind: str, s: float) -> dict[str, float]:
    """One impact on ``engine_name``'s default config: e_n, vt_ratio, r W'/v_n."""
    engine = engines.get(engine_name)
    config = engine.default_config()
    scene = Scene(n=1 if kind == "wall" else 2, amplitude=0.0, dish_radius=DISH_RADIUS)
    r, vt = scene.disk_radius, s * V_N
    # Start a time t_hit = GAP / V_N before touching, on the straight line that touches at the contact
    # point aimed at (so the contact starts head-on in the normal direction whatever v_t).
    t_hit = GAP / V_N
    if kind == "wall":
        phi = WALL_ANGLE  # where each engine's wall is struck (a faceted wall: a facet's middle)
        nrm = np.array([math.cos(phi), math.sin(phi)])
        tan = np.array([-nrm[1], nrm[0]])
        pos = [(engine.wall_face(scene, config, phi) - r - GAP) * nrm - vt * t_hit * tan]
        vel = [V_N * nrm + vt * tan]
    else:
        nrm, tan = np.array([1.0, 0.0]), np.array([0.0, 1.0])
        pos = [[-(r + GAP / 2), -vt * t_hit / 2], [r + GAP / 2, vt * t_hit / 2]]
        vel = [[V_N / 2, vt / 2], [-V_N / 2, -vt / 2]]
    initial = {"pos": np.asarray(pos), "vel": np.asarray(vel), "spin": np.zeros(scene.n)}
    tr = engine.simulate_one(scene, config, periods=DURATION / scene.period, initial=initial, sample_every=10)
    v, w = tr.vel[-1], tr.spin[-1]
    rel = v[0] if kind == "wall" else v[0] - v[1]
    return {
        "e_n": float(-(rel @ nrm) / V_N),
        "vt_ratio": float(rel @ tan / vt) if vt else math.nan,
        "r_omega_over_vn": float(r * w[0] / V_N),
    }


def run(out_dir: str | Path = RESULTS, argv: Sequence[str] | None = None) -> pd.DataFrame:
    """Compute the table, write ``oblique_impacts.csv`` / ``.md`` into ``out_dir`` and return it."""
    rows = []
    scene = Scene()
    for kind in ("wall", "disk"):
        for s in RATIOS:
            regime, rigid_vt, rigid_w = rigid_limits(kind, s, scene)
            for name in engines.names():
                rows.append({"kind": kind, "vt_over_vn": s, "engine": name, **impact(name, kind, s),
                             "rigid_regime": regime, "rigid_vt_ratio": rigid_vt, "rigid_r_omega_over_vn": rigid_w})
    df = pd.DataFrame(rows, columns=COLUMNS)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    df.to_csv(out / "oblique_impacts.csv", index=False, float_format="%.6g")
    cmd = "swirl bench oblique" + (" " + " ".join(argv) if argv else "")
    lines = [
        "# Oblique impacts: paper's viscous law, Cundall-Strack spring, pymunk impulses",
        "",
        f"Command: `{cmd}` (studies/bench/oblique.py) at git revision `{git_revision()}`.",
        f"v_n = {V_N:g} cm/s, the paper's Scene (mu = 0.5, k = 1/2, e_wall = {scene.restitution_wall:.3f}, "
        f"e_disk = {scene.restitution_disk:.3f}), each engine's default config; rigid-body Coulomb limits "
        "with the Scene's e beside them (module docstring). `vt_ratio`: relative tangential velocity of the "
        "centres after/before; `r_omega_over_vn`: r W'/v_n of the wall's disk or of disk 0 of the pair.",
        "",
    ]
    for kind in ("wall", "disk"):
        part = df[df.kind == kind]
        wide = part.pivot(index="vt_over_vn", columns="engine", values=["e_n", "vt_ratio", "r_omega_over_vn"])
        wide.columns = [f"{q}[{e}]" for q, e in wide.columns]
        rigid = part.groupby("vt_over_vn")[["rigid_regime", "rigid_vt_ratio", "rigid_r_omega_over_vn"]].first()
        wide = wide.join(rigid).reset_index()
        lines += [f"## disk-{kind}", "", table(wide, digits=3), ""]
    (out / "oblique_impacts.md").write_text("\n".join(lines))
    return df


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="swirl bench oblique", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default=str(RESULTS), help="output folder (default studies/results)")
    args = parser.parse_args(argv)
    df = run(args.out, argv=None if args.out == str(RESULTS) else ["--out", args.out])
    print(f"wrote {Path(args.out) / 'oblique_impacts.csv'} ({len(df)} rows)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

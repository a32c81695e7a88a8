"""MuJoCo's floor with rolling friction (condim 6), the floor study's rolling cells run beside it:
``studies/results/floor_mujoco_rolling/`` (docs/results/floor.md).

``swirl study floor`` maps its rolling-resistance axis mu_roll per engine through ``Engine.floor_settings``: the
soft engine's sds model (``floor_rolling = "sds"``), Bullet's rolling friction mu_r = mu_roll R, and now MuJoCo's
rolling friction mu_r = mu_roll R (condim 6). When these cells ran MuJoCo's entry (``studies/engines/mujoco.py``)
mapped none: its cells with mu_roll > 0 were not in the committed floor folders' plan (they are still not: a
folder's settings decide, ``studies.floor.as_recorded``), and ``--set-mujoco floor_rolling_friction=...`` is refused
there, since the rows would be tagged mu_roll = 0. So each rolling cell here is a ``swirl study reversal`` folder
``DIR/mu<m>_roll<r>/`` (as studies/results/mujoco_floor/ is made) running the floor study's MuJoCo cell: solid
spheres (``--scene inertia_factor=0.4``), ``MujocoConfig(floor=True, mu_floor=m)`` at the study's dt and run length
(10 + 20 periods, crystal start, seeds 0 and 1), with ``floor_rolling_friction`` = mu_r = r R (R =
``Scene().disk_radius``, the same map as Bullet's): MuJoCo's condim 6 floor contact, a torque up to mu_r N against
the sphere's rolling relative to the floor, in one elliptic cone with the sliding friction (and MuJoCo's least
torsional coefficient, 1e-5 cm). Each row's ``config`` column says what ran; mu_roll is read back from it.

    python -m studies.floor_mujoco_rolling [DIR]    writes DIR/summary.csv (the floor study's summary columns,
                                                    one row per cell folder) and DIR/fig_floor_rolling.png

The figure sets each cell's f(N) beside the floor study's MuJoCo cell without rolling resistance at the same
mu_floor (``FLOOR``: studies/results/floor). Units: f in rad/s, mu_r in cm, mu_floor and mu_roll dimensionless.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pandas as pd

from reference_dem import Scene
from reference_dem.atomic import save_figure

from .critical import PAPER_NC, seed_means
from .derived import write_derived
from .figures import read_runs, use_agg
from .floor_summary import floor_runs, summary_row

RESULTS = Path(__file__).resolve().parent / "results"
#: The folder of the cells, and the floor study's folder with MuJoCo's cells without rolling resistance.
DEFAULT, FLOOR = RESULTS / "floor_mujoco_rolling", RESULTS / "floor"
ENGINE = "mujoco"


def cell_folders(folder: Path) -> list[Path]:
    """The reversal study folders of ``folder`` (each with runs.csv), in name order."""
    return sorted(p for p in Path(folder).iterdir() if (p / "runs.csv").is_file())


def cell_rows(sub: Path) -> tuple[pd.DataFrame, float, float]:
    """The rows (N > 1, status ok) of one cell folder and its (mu_floor, mu_roll), read from the rows' config (a
    ValueError naming the folder where they ran no MuJoCo floor or more than one config)."""
    df = read_runs(sub, study="reversal")
    df = df[(df["engine"] == ENGINE) & (df["n"] > 1)]
    configs = {c for c in df["config"]}
    if len(configs) != 1:
        raise ValueError(f"{sub}: {len(configs)} MuJoCo configs in runs.csv; a cell folder holds one")
    config = json.loads(configs.pop())
    if config.get("floor") is not True:
        raise ValueError(f"{sub}: its MuJoCo rows ran no floor (config floor = {config.get('floor')!r})")
    roll = round(float(config["floor_rolling_friction"]) / Scene().disk_radius, 9)
    return df, float(config["mu_floor"]), roll


def summary(folder: Path = DEFAULT, n_boot: int = 1000, write: bool = True) -> pd.DataFrame:
    """``folder/summary.csv``: one row per cell folder (:func:`studies.floor_summary.summary_row`, the floor
    study's columns and bootstrap), written under the folder's lock with a provenance entry (``write``)."""
    rows = []
    for sub in cell_folders(folder):
        df, mu, roll = cell_rows(sub)
        rows.append({**summary_row(df, mu, roll, ENGINE, n_boot), "folder": sub.name})
    t = pd.DataFrame(rows).sort_values(["mu_floor", "mu_roll"], ignore_index=True)
    if write:
        write_derived(folder, {"summary.csv": t.to_csv(index=False)}, {"n_boot": n_boot})
    return t


def plot(folder: Path = DEFAULT, floor: Path = FLOOR) -> Path:
    """``folder/fig_floor_rolling.png``: per mu_floor of the cells, MuJoCo's f(N) without rolling resistance
    (the floor study's cell) and with each mu_roll run, seed means with their errors."""
    plt = use_agg()
    base = floor_runs(floor)
    base = base[(base["engine"] == ENGINE) & (base["mu_roll"] == 0) & (base["n"] > 1)]
    cells = [cell_rows(sub) for sub in cell_folders(folder)]
    mus = sorted({mu for _, mu, _ in cells})
    fig, axes = plt.subplots(1, len(mus), figsize=(5.2 * len(mus), 4.2), squeeze=False)
    for ax, mu in zip(axes[0], mus, strict=True):
        curves = [(0.0, base[base["mu_floor"] == mu], "floor/ (condim 3)")]
        curves += [(roll, df, f"floor_mujoco_rolling/ (condim 6, μ_r = {roll * Scene().disk_radius:.4g} cm)")
                   for df, m, roll in cells if m == mu]
        for k, (roll, df, where) in enumerate(sorted(curves, key=lambda c: c[0])):
            m = seed_means(df, "f")
            ax.errorbar(m["n"] + 0.25 * (k - 1), m["mean"], yerr=m["err"], marker="osD"[k % 3], ms=4, capsize=2,
                        label=f"μ_roll = {roll:g}: {where}")
        ax.axhline(0, color="k", lw=0.6)
        ax.axvline(PAPER_NC, color="gray", ls=":", lw=0.8, label=f"the paper's N_c = {PAPER_NC:g}")
        ax.set(xlabel="N (spheres)", ylabel="f [rad/s]", title=f"MuJoCo's floor, μ_floor = {mu:g}")
        ax.legend(fontsize=7, loc="upper right")
    fig.suptitle("MuJoCo's rolling friction (μ_r = μ_roll R) against none: seed means of 2 seeds, 10 + 20 periods",
                 fontsize=9)
    fig.tight_layout()
    path = save_figure(fig, Path(folder) / "fig_floor_rolling.png", dpi=130)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    folder = Path(args[0]) if args else DEFAULT
    if len(args) > 1 or not folder.is_dir() or not cell_folders(folder):
        print("usage: python -m studies.floor_mujoco_rolling [DIR] (a folder of reversal study folders with "
              "runs.csv; default studies/results/floor_mujoco_rolling)", file=sys.stderr)
        return 2
    t = summary(folder)
    print(t[["cell", "N_c", "ci_low", "ci_high", "f_10", "f_26", "f_37", "seeds", "runs"]].to_string(index=False))
    print(f"wrote {folder / 'summary.csv'} and {plot(folder)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

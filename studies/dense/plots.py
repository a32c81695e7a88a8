"""Figures and the summary of a ``swirl study dense`` folder. Angular velocities in rad/s."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from reference_dem import Scene
from reference_dem.atomic import save_figure
from reference_dem.starts import STARTS

from ..critical import PAPER_NC, critical_n, nc_text, seed_means, tag
from ..derived import write_derived
from ..figures import engine_order, figures_dir, read_runs, use_agg

#: One colour and marker per start protocol.
START_STYLE = {
    "crystal": {"color": "#1f4e9c", "marker": "o"},
    "compress": {"color": "#c0392b", "marker": "s"},
    "pour": {"color": "#1e8449", "marker": "^"},
    "remove": {"color": "#8e44ad", "marker": "v"},
}
#: What each start protocol is, in the legends (reference_dem/starts.py).
START_LABELS = {
    "crystal": "crystal: one stored best packing",
    "compress": "compress: random, radii grown",
    "pour": "pour: N − 1 run + a disk dropped in (up-sweep)",
    "remove": "remove: N + 1 run − a random disk (down-sweep)",
}


def _label(df: pd.DataFrame, engine: str, folder: Path) -> str:
    """The engine's label with the settings of its rows that are not its defaults (as run on the Scene the
    folder records for them, studies.labels)."""
    from ..labels import row_scenes, run_label

    rows = df[df["engine"] == engine]
    return run_label(engine, rows["config"] if "config" in rows else (), sep="\n", scenes=row_scenes(folder, rows))


def summarise(df: pd.DataFrame) -> pd.DataFrame:
    """Per (engine, start, N): seed means of f, omega_l, omega_wall [rad/s] with their error bars (seed_means),
    the seeds, and the difference of f from the crystal start in units of the combined error (``f_sigma``)."""
    rows = []
    for (engine, start), g in df.groupby(["engine", "start"]):
        f = seed_means(g, "f").set_index("n")
        om = seed_means(g, "omega_l").set_index("n")
        ow = seed_means(g, "omega_wall").set_index("n")
        for n in f.index:
            rows.append({"engine": engine, "start": start, "n": int(n), "seeds": int(f.loc[n, "seeds"]),
                         "f": f.loc[n, "mean"], "f_err": f.loc[n, "err"], "omega_l": om.loc[n, "mean"],
                         "omega_l_err": om.loc[n, "err"], "omega_wall": ow.loc[n, "mean"],
                         "omega_wall_err": ow.loc[n, "err"],
                         "contacts_per_disk": g[g["n"] == n]["contacts_per_disk"].mean()})  # fmt: skip
    out = pd.DataFrame(rows)
    if out.empty:
        return out
    ref = out[out["start"] == "crystal"].set_index(["engine", "n"])
    sig = []
    for _, r in out.iterrows():
        key = (r["engine"], r["n"])
        if key in ref.index:
            c = ref.loc[key]
            sig.append((r["f"] - c["f"]) / math.hypot(r["f_err"], c["f_err"]) if r["start"] != "crystal" else 0.0)
        else:
            sig.append(math.nan)
    out["f_sigma"] = sig
    return out


def nc_table(df: pd.DataFrame, n_boot: int = 1000) -> pd.DataFrame:
    """N_c from f per (engine, start), with its 95 % bootstrap interval (critical.critical_n)."""
    rows = []
    for (engine, start), g in df.groupby(["engine", "start"]):
        rows.append({"engine": engine, "start": start, **critical_n(g, "f", n_boot=n_boot)})
    return pd.DataFrame(rows)


def draw(folder: Path, out: Path | None = None) -> list[Path]:
    """``swirl plot dense FOLDER``: fig_dense.png (f, Omega_L and the wall layer's angular velocity against N,
    one curve per start protocol, error bars from the seeds, one column per engine), fig_dense_long.png (the
    long runs' f in windows) and FOLDER/summary.csv, FOLDER/nc.csv."""
    folder = Path(folder)
    df = read_runs(folder, study="dense")
    plt = use_agg()
    figs = figures_dir(folder, out)
    summary = summarise(df)
    # The folder's derived tables: under its lock, recorded in provenance.json when they change.
    write_derived(folder, {"summary.csv": summary.to_csv(index=False), "nc.csv": nc_table(df).to_csv(index=False)},
                  {"n_boot": 1000})
    names = engine_order(df["engine"])
    # At least 9 in wide, so the title and the legend fit a one-engine folder too.
    fig, axes = plt.subplots(3, len(names), figsize=(max(4.2 * len(names), 9.0), 8.6), sharex=True, squeeze=False)
    for j, engine in enumerate(names):
        rows = (("f", "f (paper's eq. measure) [rad/s]"), ("omega_l", r"$\Omega_L$ (moment-weighted) [rad/s]"),
                ("omega_wall", "wall layer's angular velocity\nabout the dish centre [rad/s]"))
        for i, (col, label) in enumerate(rows):
            ax = axes[i, j]
            for start in STARTS:
                s = summary[(summary["engine"] == engine) & (summary["start"] == start)].sort_values("n")
                if s.empty:
                    continue
                st = START_STYLE[start]
                ax.errorbar(s["n"] + 0.08 * (STARTS.index(start) - 1.5), s[col], yerr=s[col + "_err"],
                            color=st["color"], marker=st["marker"], ms=4, lw=1, capsize=2,
                            label=START_LABELS.get(start, start))
            ax.axhline(0, color="0.6", lw=0.6)
            ax.set_ylabel(label)
            if i == 0:
                ax.set_title(_label(df, engine, folder), fontsize=10)
            if i == len(rows) - 1:
                ax.set_xlabel("number of disks N")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels) if len(names) > 2 else 2, fontsize=8,
               frameon=False, title="start protocol", title_fontsize=8)
    fig.suptitle("Dense packs: does the preparation matter? f, Ω_L and the wall layer against N for four start "
                 "protocols\n(error bars: error of the seed mean, max(seed spread, block error) / √seeds)",
                 fontsize=10)
    fig.tight_layout(rect=(0, 0.06 if len(names) > 2 else 0.09, 1, 1))
    paths = [figs / "fig_dense.png"]
    save_figure(fig, paths[0], dpi=130)
    plt.close(fig)
    long_path = folder / "long.csv"
    if long_path.exists():
        lg = pd.read_csv(long_path)
        lg = lg[lg["status"] == "ok"]
        if not lg.empty:
            lnames = engine_order(lg["engine"])
            fig, axes = plt.subplots(1, len(lnames), figsize=(max(4.2 * len(lnames), 9.0), 3.4 + (len(lnames) < 3)),
                                     squeeze=False, sharey=True)
            for j, engine in enumerate(lnames):
                ax = axes[0, j]
                for start in STARTS:
                    s = lg[(lg["engine"] == engine) & (lg["start"] == start)].sort_values("window")
                    if s.empty:
                        continue
                    mid = 0.5 * (s["t_start"] + s["t_end"])
                    ax.plot(mid, s["f"], color=START_STYLE[start]["color"], marker=START_STYLE[start]["marker"],
                            ms=2.5, lw=0.8, label=START_LABELS.get(start, start))
                ax.axhline(0, color="0.6", lw=0.6)
                ax.set_title(f"{_label(df, engine, folder)}, N = {int(lg['n'].iloc[0])}", fontsize=9.5)
                ax.set_xlabel("time t [s]")
                window = float((s["t_end"] - s["t_start"]).median()) / Scene().period
                axes[0, 0].set_ylabel(f"f in {window:.3g}-period windows [rad/s]")
            handles, labels = axes[0, 0].get_legend_handles_labels()
            fig.legend(handles, labels, loc="lower center", ncol=len(labels) if len(lnames) > 2 else 2, fontsize=8,
                       frameon=False)
            fig.suptitle("Long runs at the dense end: f in windows, seed 0, by start protocol", fontsize=10)
            fig.tight_layout(rect=(0, 0.1 if len(lnames) > 2 else 0.18, 1, 1))
            paths.append(figs / "fig_dense_long.png")
            save_figure(fig, paths[-1], dpi=130)
            plt.close(fig)
    return paths


def study_text(folder: Path, n_boot: int = 1000) -> str:
    """What ``swirl study dense`` prints when it ends, like every study: N_c from f per (engine, start protocol)
    with its 95 % bootstrap interval (the N_c table of every study), and each long run's f [rad/s] in its first
    and last window (does a jammed start unjam?)."""
    folder = Path(folder)
    df = read_runs(folder, study="dense")
    text = nc_text(nc_table(df, n_boot), [tag("engine", 10), tag("start", 9)],
                   [("sign changes", 12, lambda r: f"{int(r['sign_changes']):3d}")],
                   f"(N_c from f; paper: N_c = {PAPER_NC})")
    long_path = folder / "long.csv"
    lg = pd.read_csv(long_path) if long_path.exists() else pd.DataFrame()
    lg = lg[lg["status"] == "ok"] if not lg.empty else lg
    if not lg.empty:
        text += (f"\nlong runs (N = {int(lg['n'].iloc[0])}, seed 0): f [rad/s] in the first and the last window "
                 f"of {float((lg['t_end'] - lg['t_start']).median()) / Scene().period:.3g} periods")
        for (engine, start), g in lg.groupby(["engine", "start"]):
            g = g.sort_values("window")
            a, b = g.iloc[0], g.iloc[-1]
            text += (f"\n  {engine:10s} {start:9s} {a['f']:+.3f} ± {a['f_err']:.3f}  ->  {b['f']:+.3f} ± "
                     f"{b['f_err']:.3f}  (t = {b['t_end']:.0f} s, {len(g)} windows)")
    return text


__all__ = ["START_LABELS", "START_STYLE", "draw", "nc_table", "study_text", "summarise"]

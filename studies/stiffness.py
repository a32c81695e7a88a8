"""``swirl study stiffness``: does N_c depend on the tangential stiffness of the Cundall-Strack law?

The Cundall-Strack engine (``dem-spring``: a tangential spring k_t with contact history, capped by Coulomb)
is run at the paper's set-up (Scene defaults) for four spring constants k_t / Y in {1/7, 2/7, 1/2, 1}
(``DemConfig.tangential_stiffness_ratio``; 2/7 is the engine's default; Y is the Scene's normal stiffness
[dyn/cm]) at N across the transition. Everything else, the tangential dashpot (gamma_t / gamma_N = 1/2)
included, stays at the engine's defaults.

Output folder (--out; the committed study is studies/results/stiffness):

    settings.json, provenance.json   as for every study (a rerun with the same settings resumes; more N
                      values or seeds only add rows)
    runs.csv          one row per (k_t/Y, N, seed): the reversal study's columns + kt_ratio, cell
    nc_line.csv       per (k_t/Y, observable f or omega_l): N_c (first + to - sign change of the seed-mean
                      curve) with its 95 % bootstrap interval, the number of sign changes and the other
                      crossings in their own columns, the fraction of bootstrap replicas without a
                      crossing, f at the smallest and largest N,
                      the most negative seed mean (f_min +- f_min_err at n_at_f_min), runs

The printed table ends with the test of a constant N_c(k_t/Y): chi^2 of the weighted mean (sigma = half the
95 % interval / 1.96), the largest pairwise difference in sigma and the slope of a weighted line in
log2(k_t/Y) (disks per doubling of k_t).

``swirl plot stiffness DIR`` writes ``DIR/figures/fig_stiffness.png``: (a) N_c from f against k_t/Y with
the 95 % intervals, beside the paper's viscous law (dem) and pymunk from the committed reversal study
(studies/results/full/nc_dem.csv, nc_pymunk.csv) as labelled bands; (b) f(N) per k_t/Y (error bars:
max(seed spread, rms block error) / sqrt(seeds), the error model of every study) with the two reference
laws' seed means.

Units: angular velocities rad/s (positive counterclockwise), k_t / Y dimensionless.
"""

from __future__ import annotations

import argparse
import itertools
import math
import sys
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from reference_dem.atomic import save_figure

from . import engines
from .critical import NC_COLUMNS, PAPER_NC, curve_row, nc_text, seed_means, tag
from .derived import stored_or, write_derived
from .figures import engine_style, figures_dir, interval_bar, read_runs, use_agg
from .grid import add_grid_options, grid_settings, run_grid, select_cells
from .labels import run_settings, settings_text
from .study_options import PRESET_RULE, chosen_preset
from .sweep import Cell

#: The engine whose tangential spring is varied (the entry naming this study in its ``studies``: the
#: Cundall-Strack entry), and its config field.
ENGINE = engines.with_role("stiffness")[0]
FIELD = "tangential_stiffness_ratio"
#: k_t / Y values (exact fractions, for the cell names and the axis labels).
RATIOS = (Fraction(1, 7), Fraction(2, 7), Fraction(1, 2), Fraction(1))
OBSERVABLES = ("f", "omega_l")
#: The committed reversal study whose N_c are the reference bands of the figure.
REFERENCE = Path(__file__).resolve().parent / "results" / "full"
#: The engines of the reference study drawn beside it (the default study set behind the committed tables).
REFERENCE_ENGINES = engines.DEFAULT_STUDY_ENGINES

PRESETS: dict[str, dict[str, Any]] = {
    # The committed run (studies/results/stiffness/README.md): issue 12's grid, 8 seeds (>= 4 asked; a run
    # of the 4 x 6 x 8 grid takes ~2 min on 2 cores with the numba backend).
    "full": {"n": [26, 30, 32, 33, 34, 37], "seeds": 8, "periods": 30.0, "settle": 10.0},
    # A smoke test of the whole pipeline (seconds; no physics).
    "quick": {"n": [30, 34], "seeds": 2, "periods": 2.0, "settle": 0.5},
}

STIFFNESS_TAGS = ["kt_ratio", "cell"]


def cell_name(ratio: Fraction) -> str:
    return f"kt={ratio}"


def stiffness_cells() -> list[Cell]:
    """One cell per k_t / Y, run on the Cundall-Strack engine only."""
    return [Cell({"kt_ratio": float(r), "cell": cell_name(r)}, {}, config={ENGINE: {FIELD: float(r)}},
                 engines=(ENGINE,)) for r in RATIOS]


def check_options(args: argparse.Namespace, settings: dict[str, Any]) -> None:
    """One-line ValueErrors naming the option: only dem-spring has the spring, and the cells set k_t."""
    others = [e for e in args.engines if e != ENGINE]
    if others:
        raise ValueError(f"--engines: this study varies the tangential spring of {ENGINE} only, got "
                         f"{' '.join(args.engines)}")
    cfg = settings["configs"][ENGINE]
    if cfg.get("tangential") != "spring":
        raise ValueError(f"--set-{ENGINE} tangential={cfg.get('tangential')}: this study needs the spring law")
    default = getattr(engines.get(ENGINE).default_config(), FIELD)
    if not math.isclose(cfg.get(FIELD, default), default):
        raise ValueError(f"--set-{ENGINE} {FIELD}: set by the study's cells "
                         f"({', '.join(cell_name(r) for r in RATIOS)}); choose them with --only")


def nc_line(out: Path, n_boot: int = 1000, write: bool = True) -> pd.DataFrame:
    """``nc_line.csv`` (see the module docstring), written (``write``; under the folder's lock, recorded in
    provenance.json: ``studies.derived``) and returned."""
    df = read_runs(out, columns=tuple(STIFFNESS_TAGS), study="stiffness")
    rows = []
    for (ratio, engine), g in df.groupby(["kt_ratio", "engine"], sort=True):
        for observable in OBSERVABLES:
            curve = curve_row(g, observable, n_boot)
            rows.append({
                "kt_ratio": ratio, "cell": g["cell"].iloc[0], "engine": engine, "observable": observable,
                **{k: curve[k] for k in (*NC_COLUMNS, "f_at_n_min", "f_at_n_max", "f_min", "f_min_err",
                                         "n_at_f_min", "runs")},
                "seeds": int(g.groupby("n")["seed"].nunique().min()),
            })  # fmt: skip
    t = pd.DataFrame(rows)
    if write:
        write_derived(out, {"nc_line.csv": t.to_csv(index=False)}, {"n_boot": n_boot})
    return t


def sigma_of(r: pd.Series) -> float:
    """A 95 % interval as one standard deviation [disks]: half its width / 1.96 (NaN without one)."""
    return (r["ci_high"] - r["ci_low"]) / (2 * 1.96)


def dependence(t: pd.DataFrame, observable: str = "f") -> dict[str, float]:
    """Is N_c(k_t/Y) constant? chi^2 and degrees of freedom of the weighted mean, the weighted mean, and the
    largest pairwise difference |N_c,i - N_c,j| / sqrt(s_i^2 + s_j^2) with the pair's k_t/Y, and the slope of
    a weighted straight line in log2(k_t/Y) [disks per doubling of k_t] with its standard error."""
    rows = t[(t["observable"] == observable) & np.isfinite(t["N_c"]) & np.isfinite(t["ci_low"])]
    rows = rows[[sigma_of(r) > 0 for _, r in rows.iterrows()]]
    out = {"chi2": math.nan, "dof": max(len(rows) - 1, 0), "mean": math.nan, "max_sigma": math.nan,
           "pair_low": math.nan, "pair_high": math.nan, "slope": math.nan, "slope_err": math.nan}
    if len(rows) < 2:
        return out
    nc = rows["N_c"].to_numpy(float)
    s = np.array([sigma_of(r) for _, r in rows.iterrows()])
    w = 1 / s**2
    mean = float((w * nc).sum() / w.sum())
    out.update(chi2=float((w * (nc - mean) ** 2).sum()), mean=mean)
    # Weighted straight line N_c = a + b log2(k_t/Y): b [disks per doubling of k_t] and its standard error.
    x = np.log2(rows["kt_ratio"].to_numpy(float))
    design = np.stack([np.ones_like(x), x], 1)
    cov = np.linalg.inv(design.T @ (design * w[:, None]))
    out.update(slope=float((cov @ (design.T @ (w * nc)))[1]), slope_err=float(math.sqrt(cov[1, 1])))
    for i, j in itertools.combinations(range(len(rows)), 2):
        z = abs(nc[i] - nc[j]) / math.hypot(s[i], s[j])
        if not np.isfinite(out["max_sigma"]) or z > out["max_sigma"]:
            out.update(max_sigma=z, pair_low=float(rows["kt_ratio"].iloc[i]), pair_high=float(rows["kt_ratio"].iloc[j]))
    return out


def format_nc_line(t: pd.DataFrame) -> str:
    text = nc_text(t, [tag("cell", 8), tag("observable", 10)],
                   [tag("f_at_n_min", -8, "+.2f", "f(N_min)"), tag("f_at_n_max", -9, "+.2f", "f(N_max)"),
                    tag("seeds", -5, "d")])
    for observable in OBSERVABLES:
        d = dependence(t, observable)
        if not np.isfinite(d["chi2"]):
            text += f"\nN_c from {observable} constant in k_t/Y? untested: fewer than 2 crossings with an interval"
        else:
            text += (f"\nN_c from {observable} constant in k_t/Y? weighted mean {d['mean']:.2f}, chi^2 = "
                     f"{d['chi2']:.1f} for {d['dof']} dof; largest pairwise difference {d['max_sigma']:.1f} sigma "
                     f"(k_t/Y = {Fraction(d['pair_low']).limit_denominator(20)} vs "
                     f"{Fraction(d['pair_high']).limit_denominator(20)}); slope {d['slope']:+.2f} +- "
                     f"{d['slope_err']:.2f} per doubling of k_t")
    return text


def cmd_stiffness(args: argparse.Namespace) -> int:
    out = Path(args.out)
    made: dict[str, pd.DataFrame] = {}

    def derive() -> None:
        made["t"] = nc_line(out, n_boot=args.n_boot)

    if not args.summary_only:
        preset = chosen_preset(args, PRESETS)
        cells = stiffness_cells()
        settings = grid_settings(args, preset, "stiffness", cells)
        check_options(args, settings)
        run_grid(args, settings, select_cells(cells, args.only, "cell"), STIFFNESS_TAGS, ["cell"], "stiffness",
                 derive)
        if args.estimate:  # the plan and estimate printed, nothing run: no summary
            return 0
    else:
        derive()
    t = made["t"]
    print(format_nc_line(t), flush=True)
    print(f"tables in {out}; draw the figure with: swirl plot stiffness {out}", file=sys.stderr)
    return 0


# ---- figure ------------------------------------------------------------------------------------------


def _reference_nc(reference: Path) -> list[tuple[str, pd.Series]]:
    """(engine, its f row of nc_<engine>.csv) of the reference study, for the engines whose table exists."""
    out = []
    for engine in REFERENCE_ENGINES:
        path = reference / f"nc_{engine}.csv"
        if path.exists():
            t = pd.read_csv(path)
            t = t[t["observable"] == "f"]
            if not t.empty and np.isfinite(t["N_c"].iloc[0]):
                out.append((engine, t.iloc[0]))
    return out


def _named(engine: str) -> str:
    """An engine's legend label with its registry name, once."""
    label = engine_style(engine)["label"]
    return label if engine in label else f"{label} ({engine})"


def _reference_table(reference: Path) -> pd.DataFrame | None:
    """The reference study's rows (the one reader, ``read_runs``), or None where it has no finished run."""
    if not (reference / "runs.csv").exists():
        return None
    try:
        return read_runs(reference, ok_only=False)
    except ValueError:
        return None


def _reference_runs(reference: Path) -> str:
    """" (N = a..b, P periods)" of the reference study's runs.csv, or "" without one."""
    ref = _reference_table(reference)
    if ref is None:
        return ""
    periods = ", ".join(f"{p:g}" for p in sorted(ref["periods"].unique()))
    return f" (N = {ref['n'].min()}..{ref['n'].max()}, {periods} periods)"


def _other_settings(configs: Any, reference: Path) -> dict[str, Any]:
    """The settings of the reference study's ENGINE rows that differ from this study's rows (``configs``), the
    varied FIELD aside: the star drawn beside 2/7 is the same law only where this is empty (the committed
    reversal study's rows run the Coulomb rule ``total``, this study's the earlier ``spring_only``)."""
    ref = _reference_table(reference)
    if ref is None or "config" not in ref:
        return {}
    mine, theirs = run_settings(ENGINE, configs), run_settings(ENGINE, ref[ref["engine"] == ENGINE]["config"])
    default = engines.get(ENGINE).default_config()
    return {k: theirs.get(k, getattr(default, k, None)) for k in dict.fromkeys([*mine, *theirs]) if k != FIELD
            and theirs.get(k, getattr(default, k, None)) != mine.get(k, getattr(default, k, None))}


def _panel_nc(ax: Any, line: pd.DataFrame, reference: Path, configs: Any = ()) -> None:
    for engine, r in _reference_nc(reference):
        st = engine_style(engine)
        ax.axhspan(r["ci_low"], r["ci_high"], color=st["color"], alpha=0.18, lw=0,
                   label=f"{_named(engine)}, reversal study: N_c = {r['N_c']:.1f} "
                   f"[{r['ci_low']:.1f}, {r['ci_high']:.1f}]")
        ax.axhline(r["N_c"], color=st["color"], lw=0.8, alpha=0.7)
    spring = reference / f"nc_{ENGINE}.csv"
    if spring.exists():  # the same engine at its default k_t in the reversal study: a consistency point
        t = pd.read_csv(spring)
        t = t[t["observable"] == "f"]
        if not t.empty and np.isfinite(t["N_c"].iloc[0]):
            r = t.iloc[0]
            other = _other_settings(configs, reference)
            rule = f", with {settings_text(other)}" if other else ""
            interval_bar(ax, float(Fraction(2, 7)) * 1.06, r["N_c"], r["ci_low"], r["ci_high"], horizontal=False,
                         marker="*", ms=10, color="0.35", capsize=2,
                                  label=f"{ENGINE}, k_t/Y = 2/7, reversal study{_reference_runs(reference)}{rule}: N_c "
                         "(drawn right of 2/7)")
    g = line[line["observable"] == "f"].sort_values("kt_ratio")
    st = engine_style(ENGINE)
    ok = np.isfinite(g["N_c"]).to_numpy()
    has_ci = ok & np.isfinite(g["ci_low"]).to_numpy()
    ax.plot(g["kt_ratio"][ok], g["N_c"][ok], color=st["color"], lw=1.4,
            label=f"{_named(ENGINE)}, this study: N_c with its 95 % bootstrap interval")
    for (_, r), ci in zip(g[ok].iterrows(), has_ci[ok], strict=True):
        low, high = (r["ci_low"], r["ci_high"]) if ci else (r["N_c"], r["N_c"])
        interval_bar(ax, r["kt_ratio"], r["N_c"], low, high, horizontal=False, color=st["color"],
                     marker=st["marker"], ms=7, capsize=3, lw=1.4)
    for _, r in g[~ok].iterrows():
        ax.annotate("no crossing", (r["kt_ratio"], PAPER_NC), fontsize=8, ha="center", color=st["color"])
    ax.axhline(PAPER_NC, color="0.5", ls=":", lw=1, label=f"paper: N_c = {PAPER_NC}")
    ax.set_xscale("log")
    ax.set_xticks([float(r) for r in RATIOS])
    ax.set_xticklabels([str(r) for r in RATIOS])
    ax.minorticks_off()
    ax.set_xlim(float(RATIOS[0]) / 1.35, float(RATIOS[-1]) * 1.35)
    ax.set_xlabel("tangential stiffness k_t / Y  (log scale; Y = normal stiffness)")
    ax.set_ylabel("N_c  (number of disks at the first + to − sign change of f)")
    ax.set_title("(a) critical number against the tangential spring", fontsize=10)
    # Below the panel, never over its points.
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=1, frameon=False)


def _panel_f(plt: Any, ax: Any, df: pd.DataFrame, reference: Path) -> None:
    ns = sorted(df["n"].unique())
    ref = _reference_table(reference)
    if ref is not None:
        ref = ref[(ref["status"] == "ok") & ref["n"].isin(ns)]
        for engine in REFERENCE_ENGINES:
            m = seed_means(ref[ref["engine"] == engine], "f")
            if not m.empty:
                st = engine_style(engine)
                ax.plot(m["n"], m["mean"], color=st["color"], ls="--", lw=1, alpha=0.8,
                        label=f"{_named(engine)}, reversal study (seed means)")
    ratios = sorted(df["kt_ratio"].unique())
    cmap = plt.get_cmap("viridis")
    marker = engine_style(ENGINE)["marker"]
    for k, ratio in enumerate(ratios):
        m = seed_means(df[df["kt_ratio"] == ratio], "f")
        shift = 0.08 * (k - (len(ratios) - 1) / 2)  # so the error bars of the four curves do not overlap
        ax.errorbar(m["n"] + shift, m["mean"], yerr=m["err"], color=cmap(k / max(len(ratios) - 1, 1) * 0.9),
                    marker=marker, ms=4, capsize=2, lw=1.1,
                    label=f"{ENGINE}, k_t/Y = {Fraction(ratio).limit_denominator(20)}")
    ax.axhline(0, color="0.3", lw=0.8)
    ax.axvline(PAPER_NC, color="0.5", ls=":", lw=1, label=f"paper: N_c = {PAPER_NC}")
    ax.set_xticks(ns)
    ax.set_xlabel("number of disks N  (the k_t curves' points shifted by up to ±0.12 in N)")
    ax.set_ylabel("cluster angular velocity f [rad/s]  (seed mean ± error, studies.critical)")
    ax.set_title("(b) f(N) per tangential stiffness", fontsize=10)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, frameon=False)


def plot_stiffness(folder: Path, out: Path | None = None, reference: Path = REFERENCE) -> list[Path]:
    """``fig_stiffness.png`` (see the module docstring) from ``folder``; returns the files written."""
    plt = use_agg()
    df = read_runs(folder, columns=tuple(STIFFNESS_TAGS), study="stiffness")
    line = stored_or(folder, "nc_line.csv", lambda: nc_line(folder, write=False))
    out = figures_dir(folder, out)
    fig, axes = plt.subplots(1, 2, figsize=(13, 6.6))
    _panel_nc(axes[0], line, Path(reference), df["config"])
    _panel_f(plt, axes[1], df, Path(reference))
    periods = ", ".join(f"{p:g}" for p in sorted(df["periods"].unique()))
    # Every setting of the rows that is not today's default, the varied k_t aside (the committed rows: the
    # earlier Coulomb rule), so the figure is not read as today's default law's.
    other = {k: v for k, v in run_settings(ENGINE, df["config"]).items() if k != FIELD}
    fig.suptitle(f"Cundall–Strack law ({ENGINE}{', ' + settings_text(other) if other else ''}) at the paper's "
                 "set-up: N_c against the tangential spring "
                 f"({int(line['seeds'].min())} seeds, {periods} measured periods per run)", fontsize=10)
    fig.tight_layout()
    path = out / "fig_stiffness.png"
    save_figure(fig, path, dpi=130)
    plt.close(fig)
    return [path]


def register(sub: argparse._SubParsersAction, groups: dict[str, argparse._SubParsersAction]) -> None:
    from .options import add_command, add_plot_command

    p = add_command(groups["study"], "stiffness", __doc__, "the Cundall-Strack law at k_t/Y = 1/7, 2/7, 1/2, 1: "
                    "does N_c depend on the tangential stiffness?", cmd_stiffness, "\nPresets: --quick (default; "
                    "a smoke test) and --full (the committed run). " + PRESET_RULE + " --only chooses the k_t "
                    "cells to run now.")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--quick", action="store_true", help="smoke-test preset (default): N = 30, 34, 2 seeds, "
                      "2 periods")
    mode.add_argument("--full", action="store_true", help="full preset (the committed run): N = 26, 30, 32, 33, "
                      "34, 37, 8 seeds, 30 periods after 10 settling")
    add_grid_options(p, "studies/results/stiffness")
    p.set_defaults(engines=[ENGINE])
    for action in p._actions:  # the shared option's help names the other studies' default engines
        if action.dest == "engines":
            action.help = f"engines to run (default and only choice: {ENGINE}, the law with a tangential spring)"
    add_plot_command(groups["plot"], "stiffness", __doc__, "N_c against k_t/Y from a `swirl study stiffness` folder",
                     plot_stiffness, "a `swirl study stiffness` output folder")


__all__ = ["dependence", "nc_line", "plot_stiffness", "stiffness_cells"]

"""The notes and figures of ``swirl bench accuracy``: bench_accuracy.md and bench_accuracy_<engine>.png."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from reference_dem.atomic import save_figure
from studies import engines as registry

from .common import command, table, write_keeping_notes
from .workprecision import IMPACT_KEYS, PLOT_OBS_NS, family, obs_pass_table


def plot_accuracy(kinds: pd.DataFrame, obs_err: pd.DataFrame, out: Path) -> list[Path]:
    from studies.figures import use_agg

    plt = use_agg()

    from .workprecision import pareto_mask

    paths = []
    for engine, g in kinds.groupby("engine", sort=False):
        panels = [("impact", "err_impact", "cost_n37", "impact: max rel. error (e, t_c, spin)"),
                  ("short", "short_rms_n10", "cost_n10", "short horizon T/20, N=10: RMS dpos / r"),
                  ("short", "short_rms_n37", "cost_n37", "short horizon T/20, N=37: RMS dpos / r")]
        for q in ("f", "omega_l") if len(obs_err) else ():  # --no-observables: the first row alone
            for n in PLOT_OBS_NS:
                panels.append(("obs", (q, n), "cost_n37", f"|d {q}| N={n} [rad/s] (bars: sigma, v: 2 sigma)"))
        rows = len(panels) // 3
        fig, axes = plt.subplots(rows, 3, figsize=(15, 12.5 * rows / 3 + (0.6 if rows == 1 else 0)), squeeze=False)
        families = list(dict.fromkeys(g.family))
        colors = {f: plt.cm.tab10(i % 10) for i, f in enumerate(families)}
        for ax, (kind, col, xcol, title) in zip(axes.ravel(), panels, strict=False):
            if kind == "obs":
                q, n = col
                e = obs_err[(obs_err.engine == engine) & (obs_err.n == n)].set_index("label")
                gg = g[g.label.isin(e.index)].copy()
                gg["y"] = [e.loc[lab, f"d_{q}"] for lab in gg.label]
                gg["s"] = [e.loc[lab, f"sigma_{q}"] for lab in gg.label]
                gg["eff"] = [e.loc[lab, f"eff_{q}"] for lab in gg.label]
            else:
                gg = g.copy()
                gg["y"] = gg[col]
                gg["s"] = np.nan
                gg["eff"] = gg[col]
            if gg.empty:
                ax.set_visible(False)
                continue
            x = gg[xcol].to_numpy(float)
            floor = 1e-17
            for fam in families:
                h = gg[gg.family == fam]
                if family(engine).anchor_at_default and fam != "straightforward" and not h.is_default.any():
                    h = pd.concat([h, gg[gg.is_default]])  # each one-knob family is anchored at the default
                h = h.sort_values(xcol)
                if h.empty:
                    continue
                ax.plot(h[xcol], np.maximum(h.y, floor), "o-", color=colors[fam], label=fam, ms=5)
                if kind == "obs":
                    ax.errorbar(h[xcol], np.maximum(h.y, floor), yerr=h.s, fmt="none", ecolor=colors[fam],
                                alpha=0.6, capsize=2)
                    ax.plot(h[xcol], 2 * h.s, "v", color=colors[fam], alpha=0.5, ms=4)
            mask = pareto_mask(x, gg.eff.to_numpy(float))
            ax.plot(x[mask], np.maximum(gg.eff.to_numpy(float)[mask], floor), "o", mfc="none", mec="k", ms=12,
                    mew=1.5, label="Pareto front" + (" (of max(|d|, 2 sigma))" if kind == "obs" else ""))
            d = gg[gg.is_default]
            ax.plot(d[xcol], np.maximum(d.y, floor), "*", color="gold", mec="k", ms=16, label="default", zorder=5)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel(f"CPU s per simulated s (N={xcol[-2:]}, one system, median)")
            ax.set_title(title, fontsize=9)
            ax.grid(True, which="both", alpha=0.3)
        axes.ravel()[0].legend(fontsize=7)
        fig.suptitle(f"{engine}: error against run time (swirl bench accuracy)")
        fig.tight_layout()
        p = out / f"bench_accuracy_{engine}.png"
        save_figure(fig, p, dpi=90)
        plt.close(fig)
        paths.append(p)
    return paths


def _plan_text(plan: dict, names: list[str]) -> str:
    """The observable plan in words: the common one, then each engine that runs its own (its family's obs_plan)."""

    def one(p: dict) -> str:
        return (f"N = {', '.join(str(n) for n in p['ns'])}, {p['seeds']} seeds, settle {p['settle']:g} + "
                f"{p['periods']:g} periods; converged run {p['ref_seeds']} seeds x {p['ref_periods']:g} periods")

    own = {name: p for name, p in plan.get("engines", {}).items() if name in names
           and any(p[k] != plan[k] for k in ("ns", "seeds", "settle", "periods", "ref_seeds", "ref_periods"))}
    extra = [f"{name} {' and '.join(['default', *family(name).extra_seed_labels])} +{family(name).extra_seeds} seeds"
             for name in names if family(name).extra_seeds]
    return (one(plan) + (f" ({'; '.join(extra)})" if extra else "")
            + "".join(f"; {name}'s own plan: {one(p)}" for name, p in own.items()))


def _short_reference_text(names: list[str]) -> str:
    """Each engine's short-horizon reference, as its settings that differ from its default."""
    from studies.engines.defaults import settings_text

    return "; ".join(f"{name}: {settings_text(registry.get(name).changed_settings(family(name).reference_config()))}"
                     for name in names)


def write_accuracy_md(path, args, kinds, verdicts, obs_err, comb, ratio, plan, plots, elapsed, load0, load1):
    """bench_accuracy.md: how it was made, the Pareto verdicts, the observable checks, the issue's targets."""
    from .common import bench_folder

    names = list(dict.fromkeys(kinds.engine))
    refs = "; ".join(f"{name}: {family(name).describe_reference(cfg)}" for name, cfg in plan["refs"].items()
                     if name in names)
    measured = {name: [c for c in IMPACT_KEYS if c in kinds and kinds[kinds.engine == name][c].notna().any()]
                for name in names}
    impacts = "; ".join(f"{name}: {', '.join(keys) or 'none'}" for name, keys in measured.items())
    out_given = Path(args.out).resolve() != bench_folder("accuracy").resolve()
    cmd = command("accuracy" + (" --quick" if args.quick else "") + f" --jobs {args.jobs} --repeats {args.repeats}"
                   + (f" --engines {args.engines}" if args.engines != ",".join(registry.DEFAULT_STUDY_ENGINES) else "")
                   + (f" --reuse-observables {args.reuse_observables}" if args.reuse_observables else "")
                   + (" --no-observables" if getattr(args, "no_observables", False) else "")
                   + (f" --out {args.out}" if out_given else ""))
    L = [f"# Work-precision of {', '.join(names)} (`{cmd}`)\n",
         f"Produced by `{cmd}` (every bench_accuracy*.csv and .png here), {elapsed:.0f} s wall. Machine: "
         f"{load0} at start, {load1} at the end; the machine is shared, so only ratios measured in this run "
         "are quoted, and every cost is the median of "
         f"{args.repeats} runs made one after the other in one process (min/max in bench_accuracy_settings.csv "
         "show the noise).\n",
         "Cost = seconds per simulated second of one system alone (N = 37 unless stated), timed on one drive "
         "period from a settled start, as process CPU time: the runs are single-threaded, so this is the wall "
         "time on an idle core, and far less disturbed by the other users than the wall time (also recorded: "
         "wall_n10/wall_n37 in bench_accuracy_settings.csv). Errors: *impact* = max over the engine's impact "
         "probes, relative to the closed forms: restitution disk-disk and disk-wall (e_disk, e_wall), contact "
         "time (tc_disk, tc_wall), outgoing spin of an oblique wall strike (spin_wall), the sideways kick of a "
         f"radial wall strike between vertex and mid-segment (wall_kick) ({impacts}); *short* = RMS position "
         "difference after 1/20 of a drive period (20 ms) from the same settled start, in disk radii, against the "
         "same engine at a much smaller dt (dt rounded so that 20 ms is a whole number of steps; after a full "
         f"period every setting is saturated by chaos at ~1 radius: period_rms_* columns); reference: "
         f"{_short_reference_text(names)}; *observable* = "
         "|f - f_conv| and |Omega_L - Omega_L,conv| [rad/s], seed means against a converged longer run "
         f"({_plan_text(plan, names)}; converged runs: {refs}). "
         "For the Pareto verdict "
         "the observable error is max(|d|, 2 sigma): a setting cannot be more accurate than its noise.\n"]
    L += ["## Pareto verdicts (default settings)\n",
          "cost_factor_to_front = default cost / cost of the cheapest setting at most as wrong (1 = on the "
          "front); within_10pct = factor <= 1.1. *joint*: no setting is >= 10% cheaper and at most as wrong "
          "in all three kinds at once.\n",
          table(verdicts), ""]
    if args.reuse_observables:
        L += [f"**Observable runs reused** from `{args.reuse_observables}` (`--reuse-observables`): they were made "
              "by the same command without that option, at the nominal dt of each label (the short-horizon dt "
              "rounding changes dt by at most 1.2 %).\n"]
    if getattr(args, "no_observables", False):
        L += ["**Observable level not run** (`--no-observables`): err_obs is empty, so the verdicts above are on "
              "cost, impact and short-horizon errors alone (the joint one over those two kinds).\n"]
    if len(obs_err):
        ns = ", ".join(str(n) for n in sorted(set(obs_err.n)))
        L += [f"## Observable level: comparisons outside 2 sigma (N = {ns}; f and Omega_L)\n",
              "One outside 2 sigma in ~8 comparisons happens by chance about a third of the time; two or more, "
              "or max |d|/sigma > 3, is a resolved bias (bench_accuracy_obs.csv has every number).\n",
              table(obs_pass_table(obs_err)), ""]
    cols = ["engine", "label", "dt", "cost_n10", "cost_n37", "err_impact", "err_short", "period_rms_n10",
            "period_rms_n37", "err_obs"]
    L += ["## All settings (cost [CPU s / sim s], errors)\n", table(kinds[[c for c in cols if c in kinds]]), ""]
    # The cross-engine targets: an engine's default reproduces its reference engine's converged f.
    checks = [(c, family(c).cross_check) for c in registry.names() if c in set(comb.engine)] if len(comb) else []
    for cand, ref in checks:
        if ref is None or ref not in set(comb.engine):
            continue
        ref_conv = comb[(comb.engine == ref) & (comb.label == "reference")].set_index("n")
        cand_def = comb[(comb.engine == cand) & comb.label.isin(kinds[kinds.is_default & (kinds.engine == cand)]
                                                                 .label)].set_index("n")
        rows = []
        for n in cand_def.index:
            if n not in ref_conv.index:
                continue
            d = cand_def.loc[n, "f"] - ref_conv.loc[n, "f"]
            s = math.hypot(cand_def.loc[n, "f_err"], ref_conv.loc[n, "f_err"])
            rows.append({"n": n, f"f_{cand}_default": cand_def.loc[n, "f"], "err": cand_def.loc[n, "f_err"],
                         "f_reference_conv": ref_conv.loc[n, "f"], "err_ref": ref_conv.loc[n, "f_err"],
                         "diff": d, "sigma": s, "diff_over_sigma": d / s, "within_2sigma": abs(d) <= 2 * s})
        L += [f"## Target: {cand} default reproduces the reference engine's f (N = "
              f"{', '.join(str(r['n']) for r in rows)})\n",
              table(pd.DataFrame(rows)), ""]
    if len(ratio):
        base = ratio.attrs.get("engine", "")
        pm_default = list(kinds[kinds.is_default & (kinds.engine == base)].label)
        within = obs_err[(obs_err.engine == base) & obs_err.label.isin(pm_default + ["straightforward"])][
            ["label", "n", "f", "f_err", "f_ref", "d_f", "sigma_f", "within_f"]] if len(obs_err) else pd.DataFrame()
        L += [f"## Target: {base} default costs <= 1/2 of the straightforward set-up per simulated second\n",
              "Alternating runs of 4 periods from the same placement (placement not timed), same process "
              "(bench_accuracy_cost.csv); ratio = default / straightforward in CPU time (wall_ratio: in wall time).\n",
              table(ratio[["n", "default_cpu_per_sim_s", "straightforward_cpu_per_sim_s", "ratio", "wall_ratio"]]),
              f"\nMedian ratio over N: {ratio.ratio.median():.3g}; max {ratio.ratio.max():.3g}.\n",
              *([f"f of both against the converged {base} run (within = |d| <= 2 sigma):\n", table(within)]
                if len(within) else []), ""]
    if plots:
        L += ["## Plots\n"] + [f"![{p.stem}]({p.name})" for p in plots] + [""]
    write_keeping_notes(path, "\n".join(L))


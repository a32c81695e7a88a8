"""Every number the README quotes from a committed table, recomputed from that table (issue 14).

Each entry of ``CLAIMS`` is a README phrase with ``{fields}`` and a function that computes the fields from
the committed CSVs under studies/results. The test formats the phrase and looks for it in the README
(whitespace-insensitive, so line breaks do not matter). When a table is regenerated and a number moves,
the test fails and names the phrase the README should now contain: edit the README, or, if a phrase was
reworded on purpose, the phrase here. Negative numbers are written with the typographic minus (−).

The N_c table is checked for every engine that has an ``nc_<engine>.csv``: a README table row naming the
engine in backticks must hold its N_c and intervals, so a third engine's rows need a third README row.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable

import pandas as pd
import pytest

from reference_dem import Scene
from studies.critical import PAPER_NC
from tests.docs.readme_tables import (
    FULL,
    ablation,
    at,
    bench_obs,
    crossing_of,
    csv,
    drive,
    facet,
    first_invocation,
    halving_drift,
    means,
    nc,
    nc_engines,
    num,
    pair_diff,
    phase_nc,
    span,
    spread,
    toi,
    user_text,
    wall_f,
)
from tests.studies.test_committed_results import PARTIAL


def readme() -> str:
    """README.md and the docs pages, whitespace-normalised (a claim may live in either)."""
    return " ".join(user_text().split())


# ---- the claims: (README phrase, how to recompute its fields) -----------------------------------------


def _reptation() -> dict:
    d = -pair_diff("f").loc[33:37]
    lo, hi = d["sigma"].idxmin(), d["sigma"].idxmax()
    return {"mean": num(d["diff"].mean(), ".2f"), "slo": num(d.loc[lo, "sigma"], ".1f"), "nlo": lo,
            "shi": num(d.loc[hi, "sigma"], ".1f"), "nhi": hi, "dhi": num(d.loc[hi, "diff"], ".2f")}


def _largest_f_difference() -> dict:
    d = pair_diff("f")
    n = int(d["diff"].abs().idxmax())
    within = 100 * (d["sigma"].abs() < 2).mean()
    return {"d": num(abs(d.loc[n, "diff"]), ".2f"), "n": n, "omega": num(Scene().omega, ".1f"),
            "within": num(within, ".0f")}


def _fastest() -> dict:
    # By f and by Omega_L separately: f's minimum is at 38 in the soft model, Omega_L's at 37 in every engine
    # (issue 19); the phrase names one N for Omega_L, so all engines must share it.
    out = {}
    for e in ("dem", "pymunk"):
        m = means(e, "f")["mean"]
        out[f"n_{e}"], out[f"f_{e}"] = int(m.idxmin()), num(m.min(), ".2f")
    engines = ("dem", "dem-spring", "pymunk", "box2d", "mujoco", "bullet")
    # The phrase says "every engine": every one with rows at N = 1..42.
    assert set(engines) == set(nc_engines()) - PARTIAL
    lows = {e: means(e, "omega_l")["mean"] for e in engines}
    out["n_ol"] = {int(m.idxmin()) for m in lows.values()}.pop() if len({m.idxmin() for m in lows.values()}) == 1 \
        else "different N"
    out["ol"] = " / ".join(num(lows[e].min(), ".2f") for e in engines)
    return out


def _d_peak() -> dict:
    out = {}
    for e in ("dem", "pymunk"):
        m = means(e, "D")["mean"]
        out[f"d_{e}"], out[f"n_{e}"] = num(m.max(), ".0f"), int(m.idxmax())
    d = pair_diff("D")
    n = int(d["diff"].abs().idxmax())
    out.update(dd=num(abs(d.loc[n, "diff"]), ".0f"), dn=n, dsig=num(abs(d.loc[n, "sigma"]), ".1f"))
    return out


def _wall_layer() -> dict:
    w = {e: crossing_of(e, "omega_wall") for e in ("dem", "pymunk")}
    lag = [w[e] - nc(e).loc["f", "N_c"] for e in w]
    return {"wd": num(w["dem"], ".1f"), "wp": num(w["pymunk"], ".1f"), "lag": span(lag, ".1f")}


def _drive() -> dict:
    d, p = drive("dem"), drive("pymunk")
    return {"da": num(d["accurate"], ".1f"), "di": num(d["inaccurate"], ".1f"), "du": num(d["unstable"], ".0f"),
            "pa": num(p["accurate"], ".1f"), "pi": num(p["inaccurate"], ".1f")}


def _ratio_list() -> dict:
    t = csv("bench/accuracy/bench_accuracy_cost.csv")
    return {"ratios": ", ".join(num(r, ".2f") for r in t["ratio"]), "ns": ", ".join(str(n) for n in t["n"])}


def _facets() -> dict:
    f60, f75 = facet(96, 60.0), facet(96, 75.0)
    return {"e60": f"{num(f60['e_min'], '.2f')}–{num(f60['e_max'], '.2f')}",
            "e75": f"{num(f75['e_min'], '.2f')}–{num(f75['e_max'], '.2f')}", "eref": num(f75["e_ref"], ".3f"),
            "bias": num(100 * (f75["e_mean"] / f75["e_ref"] - 1), ".1f"),
            "fr": f"{num(f75['friction_min'], '.2f')}–{num(f75['friction_max'], '.2f')}"}


def _toi() -> dict:
    t20 = toi(20.0)
    return {"d20": num(1e3 * t20["delta"].max(), ".0f"), "d5": num(1e3 * toi(5.0)["delta"].max(), ".0f"),
            "af": num(100 * t20.groupby("alpha_deg")["delta"].mean().max() / Scene().mu_disk, ".1f")}


def _artefact_bounds() -> dict:
    """The README's bounds on what the artefacts do to f at N = 37 [rad/s] (reasoning in bench_pymunk_wall.md):
    the 96 -> 384 ring change scaled to a perfect circle (x 4/3, facet tilts ~ 1/M) at 2 sigma; pymunk's whole
    dt-dependence f(5e-4) - f(1.25e-4) scaled the same way (the normal error ~ dt); and the largest
    anti-friction at 20 cm/s times the steepest |df/dln mu| at N = 37 in the ablation runs (mu 0.25 -> 0.5)."""
    r37, b37 = wall_f(37, 384), wall_f(37, 96)
    facets = 4 / 3 * (abs(r37["diff_vs_96"]) + 2 * math.hypot(r37["err"], b37["err"]))
    dt = csv("bench/pymunk/bench_pymunk_dt.csv").query("n == 37 and dt == 0.0005")["diff"].iloc[0] * 4 / 3
    runs = csv("ablation/runs.csv").query("status == 'ok' and n == 37 and engine == 'pymunk'")
    f_mu = runs.groupby("variant")["f"].mean()
    slope = abs(f_mu["baseline"] - f_mu["mu=0.25"]) / math.log(2)
    anti = toi(20.0).groupby("alpha_deg")["delta"].mean().max() / Scene().mu_disk
    fric = max(abs(facet(96, a)["friction_mean"] / facet(96, a)["friction_ref"] - 1) for a in (30.0, 60.0, 75.0))
    gap = -pair_diff("f").loc[37, "diff"]
    return {"facets": num(facets, ".2f"), "third": "a third" if round(3 * facets / gap) == 1 else "?",
            "dt": num(dt, ".2f"), "mu": num(anti * slope, ".3f"), "fric": num(100 * fric, ".1f")}


def _settings(label: str) -> pd.Series:
    return csv("bench/accuracy/bench_accuracy_settings.csv").set_index("label").loc[label]


def _dem_front() -> dict:
    """The reference engine's impact error [%] and cost at N = 37 [CPU s per simulated s] from t_c/100 over the
    default to 1e-4 s; Gear-5's cost per step over Verlet's at the same dt (N = 10 and 37); its cheapest run."""
    labels = ("verlet dt=1.02e-05", "verlet dt=5e-05", "verlet dt=0.0001")
    out = {f"e{k}": num(100 * _settings(lab)["err_impact"], ".1f") for k, lab in enumerate(labels)}
    out.update({f"c{k}": num(_settings(lab)["cost_n37"], ".2f" if k else ".1f") for k, lab in enumerate(labels)})
    out["c0"] = num(_settings(labels[0])["cost_n37"], ".1f")
    g, v = _settings("gear5 dt=1.02e-05"), _settings("verlet dt=1.02e-05")
    out["g"] = span([g[c] / v[c] for c in ("cost_n10", "cost_n37")], ".1f")
    out["cheap"] = num(_settings("gear5 dt=1.8e-05")["cost_n37"] / _settings("verlet dt=5e-05")["cost_n37"], ".2f")
    return out


def _pymunk_front() -> dict:
    p = (csv("bench/accuracy/bench_accuracy_pareto.csv").query("engine == 'pymunk'")
         .set_index("kind")["cost_factor_to_front"])
    obs = csv("bench/accuracy/bench_accuracy_obs.csv").query("engine == 'pymunk'")
    coarse = obs[obs["label"] == "dt=0.001"]
    s48 = obs[(obs["label"] == "segments=48") & (obs["n"] == 37)].iloc[0]
    return {"short": num(p["short"], ".1f"), "obs": num(p["obs"], ".1f"),
            "out": int((~coarse[["within_f", "within_omega_l"]]).to_numpy().sum()), "of": 2 * len(coarse),
            "s48": num(s48["d_f"] / s48["sigma_f"], ".1f")}


def _long() -> dict:
    t = csv("stress_long_full/long.csv").set_index("engine")
    return {"drift": f"{t.loc['pymunk', 'dish_drift']:.1e}", "drift_d": num(t.loc["dem", "dish_drift"], ".2g"),
            "op": num(t.loc["pymunk", "max_overlap"], ".3f"), "od": num(t.loc["dem", "max_overlap"], ".3f"),
            "kp": num(t.loc["pymunk", "ke_ratio"], ".3f"), "kpe": num(t.loc["pymunk", "ke_ratio_err"], ".4f"),
            "kd": num(t.loc["dem", "ke_ratio"], ".3f"), "kde": num(t.loc["dem", "ke_ratio_err"], ".3f")}


def _impacts() -> dict:
    """Worst-onset-phase restitution error of both integrators at t_c/dt = 200 [1e-3], and the orders."""
    t = csv("bench/dem/dem_impact_convergence.csv").query("nominal_tc_over_dt == 200")
    o = csv("bench/dem/bench_dem_orders.csv").set_index(["integrator", "problem"])["slope"]
    return {"worst": span(1e3 * t["e_err_worst"][t["alignment"] == "generic"], ".1f"),
            "v": num(o["verlet", "harmonic pair gamma_N=0, position"], ".2f"),
            "g": num(o["gear5", "harmonic pair gamma_N=0, position"], ".1f")}


def _stress_row(integrator: str) -> dict:
    """The README stress table's measured columns for a soft-disk integrator: accurate / stable dt [us] at
    1, 10 and 100 times the paper's stiffness (studies/results/stress/limits.csv)."""
    t = csv("stress/limits.csv").query(f"engine == 'dem' and integrator == '{integrator}'").set_index(
        "stiffness_factor")
    cells = [f"accurate ≤ {1e6 * t.loc[k, 'measured_accurate_max']:.0f} µs, stable ≤ "
             f"{1e6 * t.loc[k, 'measured_stable_max']:.0f} µs" for k in (1, 10, 100)]
    return {"cells": " | ".join(cells), "name": integrator}


def _wall_f() -> dict:
    out = {}
    for n in (26, 37):
        r = wall_f(n, 384)
        out[f"d{n}"], out[f"e{n}"] = num(r["diff_vs_96"], "+.3f"), num(math.hypot(r["err"], wall_f(n, 96)["err"]),
                                                                        ".3f")
    return out


def _dem_dt() -> dict:
    """The reference engine's f at the default dt minus f at dt/4, at N = 26, 38, 42, with its error."""
    t = csv("bench/dem/bench_dem_dt.csv").query("integrator == 'verlet' and dt == 5e-05").sort_values("n")
    out = {}
    for k, (d, e) in zip("abc", zip(t["delta_vs_dt4"], t["sigma_dt4"], strict=True), strict=True):
        spec = ".2f" if e > 0.01 else ".3f"
        out[k], out[k + "e"] = num(d, spec), num(e, spec)
    return out


def _long_runs() -> dict:
    t = csv("stress_long_full/long.csv").set_index("engine")
    return {"p": num(t.loc["pymunk", "f"], ".3f"), "pe": num(t.loc["pymunk", "f_err"], ".3f"),
            "d": num(t.loc["dem", "f"], ".3f"), "de": num(t.loc["dem", "f_err"], ".3f")}


def _bench_vs_reference() -> dict:
    """pymunk's default f against the reference engine's converged f in bench accuracy, and in the main study."""
    out = {}
    for n in (32, 37):
        p, d = bench_obs("dt=0.0005", n), bench_obs("verlet dt=5e-05", n, "dem")
        diff = d["f_ref"] - p["f"]
        out[f"d{n}"], out[f"s{n}"] = num(diff, ".2f"), num(diff / math.hypot(p["f_err"], d["f_ref_err"]), ".1f")
        m = pair_diff("f").loc[n]
        out[f"m{n}"], out[f"g{n}"] = num(-m["diff"], ".2f"), num(-m["sigma"], ".1f")
    return out


CLAIMS: list[tuple[str, Callable[[], dict]]] = [
    # The main study (studies/results/full)
    ("{seeds} seeds each, {settle:g} settling + {periods:g} measured periods",
     lambda: {k: (len(v) if k == "seeds" else v) for k, v in json.loads((FULL / "settings.json").read_text()).items()
              if k in ("seeds", "settle", "periods")}),
    ("The `pymunk` rows ({runs} runs) were made at git revision {rev} (that invocation ran `dem` too, on the "
     "numpy path: {minutes} min on the 2-core machine",
     lambda: {"runs": int((pd.read_csv(FULL / "runs.csv")["git_rev"] == first_invocation()["git_rev"]).sum()),
              "rev": first_invocation()["git_rev"][:7], "minutes": num(first_invocation()["wall_s"] / 60, ".1f")}),
    ("made at git revision {rev}", lambda: {"rev": first_invocation()["git_rev"][:7]}),
    ("f(32) = {d32} (dem) and {p32} (pymunk) rad/s, f(33) = {d33} and {p33} rad/s (seed-to-seed spread {sp})",
     lambda: {"d32": num(at("dem", "f", 32), "+.2f"), "p32": num(at("pymunk", "f", 32), "+.2f"),
              "d33": num(at("dem", "f", 33), ".2f"), "p33": num(at("pymunk", "f", 33), ".2f"),
              "sp": span([spread(e, "f", n) for e in ("dem", "pymunk") for n in (32, 33)], ".2f")}),
    ("in both engines, {apart} disks apart. The paper's N_c = 32 is {lower} disks lower",
     lambda: {"apart": num(abs(nc("dem").loc["f", "N_c"] - nc("pymunk").loc["f", "N_c"]), ".1f"),
              "lower": span([nc(e).loc["f", "N_c"] - PAPER_NC for e in ("dem", "pymunk")], ".1f")}),
    ("f differs by at most {d} rad/s (at N = {n}, on a scale of {omega}), within 2 standard errors at {within} % "
     "of the N values", _largest_f_difference),
    ("(N = 33–37) pymunk's f is on average {mean} rad/s more negative ({slo} σ at N = {nlo} to {shi} σ at N = {nhi}, "
     "where it is {dhi} rad/s)", _reptation),
    ("drifts by {drift} % per halving of dt", lambda: {"drift": num(halving_drift(), ".1f")}),
    ("at N = 6 (bistable: seed spread {sp} rad/s)",
     lambda: {"sp": span([spread(e, "f", 6) for e in ("dem", "pymunk")], ".1f")}),
    ("a plateau of {lo}–{hi} rad/s for N = 8–20",
     lambda: {"lo": num(min(means(e, "f").loc[8:20, "mean"].min() for e in ("dem", "pymunk")), ".1f"),
              "hi": num(max(means(e, "f").loc[8:20, "mean"].max() for e in ("dem", "pymunk")), ".1f")}),
    ("fastest at N = {n_dem} in the soft model by f (f = {f_dem} rad/s) and at N = {n_pymunk} with pymunk "
     "({f_pymunk}), and at N = {n_ol} in every engine by Ω_L ({ol} rad/s in dem / dem-spring / pymunk / box2d / "
     "mujoco / bullet)", _fastest),
    ("f(40) = {d40} / {p40}, f(41) = {d41} / {p41}, f(42) = {d42} / {p42} rad/s (dem / pymunk), while Ω_L(40) is "
     "{od} / {op}",
     lambda: {**{f"{e[0]}{n}": num(at(e, "f", n), ".3f" if n == 42 else ".2f") for e in ("dem", "pymunk")
                 for n in (40, 41, 42)},
              "od": num(at("dem", "omega_l", 40), ".2f"), "op": num(at("pymunk", "omega_l", 40), ".2f")}),
    ("Ω_L (dashed) crosses zero {dd} (dem) and {dp} (pymunk) disks before f",
     lambda: {f"d{e[0]}": num(nc(e).loc["f", "N_c"] - nc(e).loc["omega_l", "N_c"], ".1f")
              for e in ("dem", "pymunk")}),
    ("peaks at {d_dem} cm²/s (dem, N = {n_dem}) and {d_pymunk} cm²/s (pymunk, N = {n_pymunk})", _d_peak),
    ("(largest difference {dd} cm²/s at N = {dn}, {dsig} σ)", _d_peak),
    ("falls through {d32} cm²/s at N = 32 to {d37} cm²/s at N = 37",
     lambda: {"d32": span([at(e, "D", 32) for e in ("dem", "pymunk")], ".0f"),
              "d37": span([at(e, "D", 37) for e in ("dem", "pymunk")], ".0f")}),
    ("changes sign between N = 36 and 37 in both engines (dem and pymunk: at {wd} and {wp}), {lag} disks after f",
     _wall_layer),
    ("trails the inertial force by {l10} rad at N = 10 falling to {l37} rad at N = 37 and {l42} rad at N = 42",
     lambda: {f"l{n}": span([at(e, "phase_lag", n) for e in ("dem", "pymunk")], ".1f") for n in (10, 37, 42)}),
    # Engines and benchmarks
    ("the batched N = 1…42 ensemble costs {us} µs per system-step (aim: ≤ 10), {x} cheaper per system than one "
     "at a time; N = 42 alone {alone} µs per step",
     lambda: {"us": num(csv("bench/scaling/bench_scaling_batch.csv").set_index("batch")
                        .loc[42, "us_per_system_step"], ".1f"),
              "x": num(csv("bench/scaling/bench_scaling_ensemble.csv").set_index("case")["us_per_system_step"].pipe(
                  lambda s: s["N=1..42 one at a time"] / s["N=1..42 batched"]), ".1f") + "×",
              "alone": num(csv("bench/scaling/bench_scaling_n.csv")
                           .query("dish == 'paper' and engine == 'dem' and n == 42")["us_per_step"].iloc[0], ".0f")}),
    ("(−{c:.2f} at 1e-3, −{m:.2f} at 5e-4, −{f:.2f} rad/s at 6.25e-5)",
     lambda: {"c": -csv("bench/pymunk/bench_pymunk_dt.csv").query("n == 37 and dt == 0.001")["f_dt"].iloc[0],
              "m": -csv("bench/pymunk/bench_pymunk_dt.csv").query("n == 37 and dt == 0.0005")["f_dt"].iloc[0],
              "f": -csv("bench/pymunk/bench_pymunk_dt.csv").query("n == 37 and dt == 0.00025")["f_dt4"].iloc[0]}),
    ("Speed at N = 42: {s} simulated s per CPU s, {x}× a straightforward set-up",
     lambda: {"s": num(csv("bench/pymunk/bench_pymunk.csv").set_index("label").loc["default", "sim_s_per_cpu_s"],
                       ".1f"),
              "x": num(csv("bench/pymunk/bench_pymunk.csv").set_index("label")
                       .loc["default", "speedup_vs_straightforward"], ".2f")}),
    ("`space.step` takes {s} % of the time, the dish update {d} %, reads and checks {r} %",
     lambda: {k: num(100 * csv("bench/pymunk/bench_pymunk_split.csv")[c].iloc[0], ".0f")
              for k, c in (("s", "frac_space_step"), ("d", "frac_dish"), ("r", "frac_reads"))}),
    ("measured {ratios} at N = {ns}", _ratio_list),
    ("throughput rising to {t}·10⁵ system-steps/s at a batch of {b} systems",
     lambda: {"t": num(csv("bench/scaling/bench_scaling_batch.csv")["system_steps_per_s"].max() / 1e5, ".1f"),
              "b": int(csv("bench/scaling/bench_scaling_batch.csv").set_index("batch")["system_steps_per_s"]
                       .idxmax())}),
    ("the bench's own runs find pymunk lower by {d32} rad/s at N = 32 ({s32} σ) and {d37} rad/s at N = 37 "
     "({s37} σ); the main study finds {m32} ({g32} σ) and {m37} rad/s ({g37} σ)", _bench_vs_reference),
    ("From t_c/100 → default → 1e-4 s the impact error goes {e0} % → {e1} % → {e2} % at a cost of {c0} → {c1} → {c2} "
     "s/s. Gear-5 costs {g}× more per step, is no better on impacts, and its cheapest stable run costs {cheap}× the "
     "default", _dem_front),
    ("not within 10 % of the front for the short-horizon (factor {short}) or observable ({obs}) error alone; the "
     "cheaper points there are dt = 1e-3 s (biased: {out} of {of} comparisons outside 2σ) and a 48-segment wall "
     "({s48}σ off at N = 37)", _pymunk_front),
    ("no dish drift ({drift} cm, {drift_d}), no escape, level overlaps ({op} r, {od} r), kinetic energy last/first "
     "third {kp} ± {kpe} and {kd} ± {kde}", _long),
    ("but **{worst}e-3 in the worst onset phase**", _impacts),
    ("Measured orders: harmonic pair Verlet {v}, Gear-5 {g}", _impacts),
    ("| DEM {name} | {cells} |", lambda: _stress_row("verlet")),
    ("| DEM {name} | {cells} |", lambda: _stress_row("gear5")),
    ("Main study: `--full` {m} min", lambda: {"m": num(first_invocation()["wall_s"] / 60, ".1f")}),
    ("soft disks accurate up to {da} g (overlaps > 0.05 r from {di} g, unstable from {du} g); pymunk accurate up to "
     "{pa} g (first inaccurate run at {pi} g)", _drive),
    ("f(5e-5) − f(1.25e-5) = {a} ± {ae}, {b} ± {be}, {c} ± {ce} rad/s", _dem_dt),
    ("f = {p} ± {pe} (pymunk) against {d} ± {de} rad/s (soft disks)", _long_runs),
    ("The safety checks cost {d} % (DEM) and {p} % (pymunk) of a two-period N = 37 run (`stress/cost.csv`",
     lambda: {k: num(100 * csv("stress/cost.csv").set_index("engine").loc[e, "overhead"], ".1f")
              for k, e in (("d", "dem"), ("p", "pymunk"))}),
    ("Sphere instead of disk inertia raises f by {df} rad/s and N_c by {dn}",
     lambda: {"df": span([ablation("sphere_inertia", e)["df_vs_baseline"] for e in ("dem", "pymunk")], ".2f"),
              "dn": span([ablation("sphere_inertia", e)["N_c"] - ablation("baseline", e)["N_c"]
                          for e in ("dem", "pymunk")], ".1f")}),
    # The pymunk artefacts (studies/results/bench/pymunk/bench_pymunk_wall*)
    ("restitution against the circle's normal ranges over {e60} at 60° and {e75} at 75° from the normal (circle: "
     "{eref}; mean over the hit point {bias} % high), and the friction ratio |J_t|/J_n of a sliding hit over {fr}",
     _facets),
    ("turned by up to {d5} mrad at 5 cm/s and {d20} mrad at 20 cm/s, an anti-friction of at most {af} % of the "
     "Coulomb force at 20 cm/s", _toi),
    ("a 384-segment ring changes f by {d26} ± {e26} rad/s at N = 26 and {d37} ± {e37} at N = 37", _wall_f),
    ("averaged over a segment, friction is right within {fric} %", _artefact_bounds),
    ("the facets' whole effect at N = 37 is below {facets} rad/s, {third} of the gap to the soft model. The normal "
     "error, ∝ dt, is bounded by pymunk's whole dt-dependence at N = 37 ({dt} rad/s) and estimated at ≤ {mu} rad/s "
     "from f's sensitivity to μ", _artefact_bounds),
    # Beyond the paper (studies/results/ablation, phase)
    ("μ = 0.25: N_c = {a} (dem) / {b} (pymunk); μ = 0.5 (paper): {c} / {d}; μ = 1: {e} / {f}",
     lambda: {k: num(ablation(v, e)["N_c"], ".1f") for k, (v, e) in zip(
         "abcdef", [(v, e) for v in ("mu=0.25", "baseline", "mu=1") for e in ("dem", "pymunk")], strict=True)}),
    ("Restitution matters weakly from e = 0.1 to 0.66 (N_c {r})",
     lambda: {"r": span([ablation(v, e)["N_c"] for v in ("e=0.1", "e=0.4", "baseline") for e in ("dem", "pymunk")],
                        ".1f")}),
    ("Amplitude 0.8 → 2.3 cm lowers N_c from {lo} to {hi}",
     lambda: {"lo": span(csv("phase/nc_line.csv").query("axis == 'amplitude' and value == 0.8")["N_c"], ".1f"),
              "hi": span(csv("phase/nc_line.csv").query("axis == 'amplitude' and value == 2.3")["N_c"], ".1f")}),
    ("frequency 1.75 → 4 Hz leaves it at {r}", lambda: {"r": span(phase_nc("frequency"), ".1f")}),
]


@pytest.mark.parametrize("phrase, compute", CLAIMS, ids=[re.sub(r"\W+", "_", p[:40]) for p, _ in CLAIMS])
def test_readme_quotes_the_committed_tables(phrase, compute):
    expected = " ".join(phrase.format(**compute()).split())
    assert expected in readme(), f"README should say: {expected!r}"


@pytest.mark.parametrize("engine", nc_engines())
def test_readme_nc_table_row_per_engine(engine):
    t = nc(engine)

    def est(obs: str) -> tuple[float, float, float]:
        # N_c is the first + to - crossing (the reversal coming from rotation; studies/critical.py), in the
        # README as in the tables and fig_reversal; a curve crossing more than once names its last one.
        r = t.loc[obs]
        return r["N_c"], r["ci_low"], r["ci_high"]

    (fc, fl, fh), (oc, ol, oh) = est("f"), est("omega_l")
    cells = f"**{fc:.1f}** | [{fl:.1f}, {fh:.1f}] | {oc:.1f} | [{ol:.1f}, {oh:.1f}]"
    if int(t.loc["f", "sign_changes"]) > 1:
        cells += f" | last crossing of f: {t.loc['f', 'N_c_last']:.1f}"
    rows = [line for line in user_text().splitlines()
            if line.startswith("|") and f"`{engine}`" in line and "N_c" not in line]
    assert any(cells in " ".join(r.split()) for r in rows), f"README N_c table needs a `{engine}` row with {cells}"

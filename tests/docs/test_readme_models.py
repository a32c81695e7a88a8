"""The README's numbers about the three contact models (the Cundall-Strack engine, its stiffness study, the
oblique impacts, the compiled backend and the quick study's time), recomputed from the committed tables the way
tests/docs/test_readme_numbers.py does for the rest (same helpers; a failing phrase names what the README should say).
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable

import pytest

from tests.docs.readme_tables import FULL, at, csv, means, nc, num, pair_diff, span
from tests.docs.test_readme_numbers import readme


def _invocation_of(engine: str) -> dict:
    """The main study's invocation that made all of ``engine``'s rows (they carry its git revision), and only
    that engine's rows."""
    rows = csv("full/runs.csv")
    revs = set(rows[rows["engine"] == engine]["git_rev"])
    assert len(revs) == 1, f"{engine}'s rows come from several invocations: {revs}"
    rev = revs.pop()
    assert set(rows[rows["git_rev"] == rev]["engine"]) == {engine}
    inv = [e for e in json.loads((FULL / "provenance.json").read_text()) if e["git_rev"] == rev][-1]
    return {"runs": inv["runs"], "wall": num(inv["wall_s"], ".0f"), "rev": rev[:7]}


def _spring_invocation() -> dict:
    return _invocation_of("dem-spring")


def _dem_rerun() -> dict:
    return _invocation_of("dem")


def _spring() -> dict:
    d = pair_diff("f", "dem", "dem-spring")
    plateau, rept = -d.loc[8:22], d.loc[33:38]
    dd = -pair_diff("D", "dem", "dem-spring").loc[8:22]
    f40 = means("dem-spring", "f").loc[40]
    # Each difference with the sigma of its own N (issue 19: the 112 cm^2/s and the 9.2 sigma were two N).
    lo, hi, dx = plateau["diff"].idxmin(), plateau["diff"].idxmax(), dd["diff"].idxmax()
    rlo, rhi = rept["sigma"].idxmin(), rept["sigma"].idxmax()
    return {"f32": num(at("dem-spring", "f", 32), "+.2f"), "f33": num(at("dem-spring", "f", 33), ".2f"),
            "nc": num(nc("dem-spring").loc["f", "N_c"], ".1f"),
            "pm": num(plateau["diff"].mean(), ".2f"),
            "pr": f"{num(plateau.loc[lo, 'diff'], '.2f')} rad/s at N = {lo}, {num(plateau.loc[lo, 'sigma'], '.1f')} "
                  f"σ, to {num(plateau.loc[hi, 'diff'], '.2f')} rad/s at N = {hi}, "
                  f"{num(plateau.loc[hi, 'sigma'], '.1f')} σ",
            "dm": num(dd["diff"].mean(), ".0f"), "dx": num(dd.loc[dx, "diff"], ".0f"), "dn": dx,
            "ds": num(dd.loc[dx, "sigma"], ".1f"), "rm": num(rept["diff"].mean(), ".2f"),
            "rs": f"{num(rept.loc[rlo, 'sigma'], '.2f')} σ at N = {rlo} to {num(rept.loc[rhi, 'sigma'], '.2f')} σ "
                  f"at N = {rhi}",
            "nmin": int(means("dem-spring", "f")["mean"].idxmin()),
            "fmin": num(means("dem-spring", "f")["mean"].min(), ".2f"),
            "omin": int(means("dem-spring", "omega_l")["mean"].idxmin()),
            "ofmin": num(means("dem-spring", "omega_l")["mean"].min(), ".2f"),
            "f40": num(f40["mean"], "+.3f"), "e40": num(f40["err"], ".3f"),
            "last": num(nc("dem-spring").loc["f", "N_c_last"], ".1f")}



def _error_example() -> dict:
    """The error model's example (docs/results/reversal.md, "Error bars"): pymunk's f at N = 34."""
    m = means("pymunk", "f").loc[34]
    runs = csv("full/runs.csv").query("engine == 'pymunk' and n == 34 and status == 'ok'")
    assert m["err"] == m["err_blocks"] > 5 * m["err_seeds"]  # the example's point: the block floor decides
    return {"s": num(m["err_seeds"], ".3f"), "b": span(runs["f_err"], ".3f"), "e": num(m["err"], ".3f")}


def _oblique() -> dict:
    t = csv("bench/oblique/oblique_impacts.csv")
    w = t[(t["kind"] == "wall") & (t["vt_over_vn"] == 1)].set_index("engine")
    rigid = w["rigid_r_omega_over_vn"].iloc[0]
    same = [w.loc[e, "r_omega_over_vn"] for e in ("dem", "pymunk")] + [rigid]
    return {"spring": num(w.loc["dem-spring", "r_omega_over_vn"], ".3f"), "others": span(same, ".3f")}


def _oblique_e_n() -> dict:
    t = csv("bench/oblique/oblique_impacts.csv")
    wall = t[(t["kind"] == "wall") & t["engine"].isin(["dem", "dem-spring"])]["e_n"]
    assert wall.max() - wall.min() < 5e-4  # the same at every angle (off the step-boundary tie)
    graze = t[(t["kind"] == "disk") & (t["vt_over_vn"] == 10)].set_index("engine")["e_n"]
    assert abs(graze["dem"] - graze["dem-spring"]) < 5e-4
    conv = csv("bench/oblique/oblique_impacts_dt.csv")
    pm = conv[(conv["engine"] == "pymunk") & (conv["kind"] == "disk") & (conv["vt_over_vn"] == 10)]
    pm = pm.set_index("dt_factor")
    return {"wall": num(wall.mean(), ".3f"), "soft": num(graze["dem"], ".3f"), "pm": num(graze["pymunk"], ".3f"),
            "moves": num(abs(pm.loc[1.0, "e_n"] - pm.loc[0.5, "e_n"]), ".3f")}



def _coulomb() -> dict:
    t = csv("bench/oblique/oblique_coulomb.csv")
    w = t[(t["kind"] == "wall") & (t["vt_over_vn"] == 1)].set_index("rule")
    return {"total": num(w.loc["total", "slip_ratio"], ".3f"), "only": num(w.loc["spring_only", "slip_ratio"], ".3f"),
            "stick": num(w["sticking_slip_ratio"].iloc[0], ".3f")}



def _stiffness() -> dict:
    t = csv("stiffness/nc_line.csv")
    f = t[t["observable"] == "f"].sort_values("kt_ratio")
    runs = csv("stiffness/runs.csv")
    runs = runs[(runs["status"] == "ok") & (runs["n"] == 26)].groupby("kt_ratio")["f"].mean().sort_index()
    return {"nc": ", ".join(num(v, ".2f") for v in f["N_c"]), "f26": ", ".join(num(v, ".2f") for v in runs)}



def _make_study() -> dict:
    """make study's measured cost in a fresh clone (studies/tools/time_make_study.py): the install, then the study
    and its figures from a cold and a warm cache, seconds."""
    t = csv("bench/timing/make_study_timing.csv").set_index("case")
    out = {"load": span(t["load_1min"].round(0), ".0f"), "install": num(t.loc["cold", "install_s"], ".0f")}
    for case in ("cold", "warm"):
        out[case] = num(t.loc[case, "total_s"], ".0f")
        out[f"{case}_study"] = num(t.loc[case, "study_s"], ".0f")
        out[f"{case}_plot"] = num(t.loc[case, "plot_s"], ".0f")
    # issue 32's aims for study + figures (install excluded), wall seconds on 2 cores
    met = t.loc["cold", "total_s"] <= 180 and t.loc["warm", "total_s"] <= 90
    out["verdict"] = "within" if met else "outside"
    return out


def _quick_s() -> str:
    return num(csv("bench/timing/quick_timing.csv")["wall_s"].iloc[0], ".0f")



def _spring_cost() -> dict:
    t = csv("bench/dem/bench_backend.csv")
    b = t[t["section"] == "batch"].set_index(["backend", "law"])["value"]
    return {"np": num(b[("numpy", "spring")] / b[("numpy", "viscous")], ".2f"),
            "nb": num(b[("numba", "spring")] / b[("numba", "viscous")], ".2f")}



def _backend() -> dict:
    t = csv("bench/dem/bench_backend.csv")
    v = t[t["law"] == "viscous"].set_index(["section", "case", "backend"])["value"]
    s = t[(t["section"] == "study") & (t["unit"] == "wall_s")].set_index("case")["value"]
    lone_nb, lone_np = v[("lone", "N=37", "numba")], v[("lone", "N=37", "numpy")]
    b_nb, b_np = v[("batch", "N=1..42", "numba")], v[("batch", "N=1..42", "numpy")]
    return {"lnb": num(lone_nb, ".1f"), "lnp": num(lone_np, ".0f"), "lr": num(lone_np / lone_nb, ".1f"),
            "bnb": num(b_nb, ".2f"), "bnp": num(b_np, ".1f"), "br": num(b_np / b_nb, ".0f"),
            "sd": num(s["dem (auto: numba)"], ".0f"), "sp": num(s["pymunk"], ".0f")}


# ---- the near-N_c study (studies/results/near_nc) -------------------------------------------------------

NEAR = FULL.parent / "near_nc"


def _near() -> dict:
    """The two soft laws near N_c from the committed compare.csv / nc_difference.csv, which must equal what
    studies.critical computes from the folder's runs.csv."""
    import numpy as np
    import pandas as pd

    from studies.critical import compare_curves

    runs = pd.read_csv(NEAR / "runs.csv")
    c = pd.read_csv(NEAR / "compare.csv")
    f = c[c["observable"] == "f"].set_index("n")
    again = compare_curves(runs[runs["engine"] == "dem"], runs[runs["engine"] == "dem-spring"], "f").set_index("n")
    assert np.allclose(f[again.columns], again)
    lo, mid, hi = f.loc[26:32], f.loc[33:34], f.loc[35:38]
    assert (lo["diff"] < 0).all() and (hi["diff"] > 0).all() and (mid["z"].abs() < 2).all()
    d = pd.read_csv(NEAR / "nc_difference.csv").set_index("observable")
    nc_a = pd.read_csv(NEAR / "nc_dem.csv").set_index("observable").loc["f"]
    nc_b = pd.read_csv(NEAR / "nc_dem-spring.csv").set_index("observable").loc["f"]

    def iv(r, lo="ci_low", hi="ci_high", spec=".2f") -> str:
        return f"[{num(r[lo], spec)}, {num(r[hi], spec)}]"

    return {"d26": num(-lo.loc[26, "diff"], ".2f"), "z26": num(-lo.loc[26, "z"], ".1f"),
            "d32": num(-lo.loc[32, "diff"], ".2f"), "z32": num(-lo.loc[32, "z"], ".1f"),
            "z33": num(abs(mid.loc[33, "z"]), ".1f"), "z34": num(abs(mid.loc[34, "z"]), ".1f"),
            "hlo": num(hi["diff"].min(), ".2f"), "hhi": num(hi["diff"].max(), ".2f"),
            "zlo": num(hi["z"].min(), ".1f"), "zhi": num(hi["z"].max(), ".1f"),
            "nca": num(nc_a["N_c"], ".2f"), "cia": iv(nc_a), "ncb": num(nc_b["N_c"], ".2f"), "cib": iv(nc_b),
            "dnc": num(abs(d.loc["f", "dN_c"]), ".2f"), "dci": iv(d.loc["f"]),
            "dol": num(d.loc["omega_l", "dN_c"], ".2f"), "dcol": iv(d.loc["omega_l"])}


def _near_settings() -> dict:
    s = json.loads((NEAR / "settings.json").read_text())
    assert s["engines"]["dem-spring"]["tangential_coulomb"] == "total"
    return {"n": f"{min(s['n'])}-{max(s['n'])}", "seeds": len(s["seeds"]), "p": f"{s['periods']:g}",
            "s": f"{s['settle']:g}"}



def _spring_dt() -> dict:
    """dem-spring's f at its default dt minus f at dt/2.5 (studies/results/spring_dt/dt_convergence.csv, which
    must equal what studies.critical computes from the two folders' runs.csv)."""
    import numpy as np
    import pandas as pd

    from studies.critical import compare_curves

    root = FULL.parent / "spring_dt"
    t = pd.read_csv(root / "dt_convergence.csv").query("observable == 'f'").set_index("n")
    again = compare_curves(pd.read_csv(root / "dt_over_2.5" / "runs.csv"),
                           pd.read_csv(root / "dt_default" / "runs.csv"), "f").set_index("n")
    assert np.allclose(t[again.columns], again) and list(t.index) == [20, 33, 37]
    assert set(t["dt_b"]) == {5e-5} and set(t["dt_a"]) == {2e-5}
    return {"diffs": ", ".join(f"{num(r['diff'], '+.3f')} ± {num(r['err'], '.3f')}" for _, r in t.iloc[:2].iterrows())
            + f" and {num(t.iloc[2]['diff'], '+.3f')} ± {num(t.iloc[2]['err'], '.3f')}",
            "z": ", ".join(num(abs(z), ".1f") for z in t["z"].iloc[:2]) + f" and {num(abs(t['z'].iloc[2]), '.1f')}"}


NEAR_CLAIMS: list[tuple[str, Callable[[], dict]]] = [
    ("f(5e-5 s) − f(2e-5 s) = {diffs} rad/s ({z} σ)", _spring_dt),
    ("`swirl study reversal --n {n} --seeds {seeds} --periods {p} --settle {s} --engines dem dem-spring`",
     _near_settings),
    ("Below N_c the spring's f is lower, by {d26} rad/s at N = 26 ({z26} σ) down to {d32} rad/s at N = 32 ({z32} σ); "
     "at N = 33 and 34 the two agree ({z33} and {z34} σ); above, the spring counter-rotates more slowly, by {hlo} to "
     "{hhi} rad/s ({zlo} to {zhi} σ over N = 35–38)", _near),
    ("N_c from f is {nca} {cia} (dem) and {ncb} {cib} (dem-spring): N_c(dem-spring) − N_c(dem) = {dnc} disks, 95 % "
     "interval {dci}. From Ω_L the spring reverses slightly earlier, by {dol} {dcol} disks", _near),
]


CLAIMS: list[tuple[str, Callable[[], dict]]] = [
    ("`dem-spring` rows ({runs} runs, {wall} s with the numba backend on the shared machine) at revision {rev}",
     _spring_invocation),
    ("`dem` rows ({runs} runs, {wall} s with the numba backend) at revision {rev}", _dem_rerun),
    ("f(32) = {f32} and f(33) = {f33} rad/s: N_c = {nc}", _spring),
    ("N_c = {nc}, {where} the other two models'", lambda: {"nc": num(nc("dem-spring").loc["f", "N_c"], ".1f"),
     "where": "between" if min(nc(e).loc["f", "N_c"] for e in ("dem", "pymunk")) < nc("dem-spring").loc["f", "N_c"]
     < max(nc(e).loc["f", "N_c"] for e in ("dem", "pymunk")) else "outside"}),
    ("over the plateau N = 8–22 its f is {pm} rad/s below the paper's law on average ({pr}) and its "
     "D is {dm} cm²/s lower on average (at most {dx} cm²/s, at N = {dn}: {ds} σ)", _spring),
    ("over N = 33–38 the spring's f is {rm} rad/s more positive on average ({rs}), and its f is most negative at "
     "N = {nmin} ({fmin} rad/s), its Ω_L at N = {omin} ({ofmin} rad/s)", _spring),
    ("pymunk's f(34) has s/√4 = {s} rad/s, but its runs' block errors are {b} rad/s, so its error bar is {e} "
     "rad/s", _error_example),
    ("(f(40) = {f40} ± {e40} rad/s", _spring),
    ("hence the \"last crossing\" {last}", _spring),
    ("N_c from f = {nc} (intervals about", _stiffness),
    ("N = 37 alone {lnb} µs per step against {lnp} ({lr}×); the batched N = 1…42 ensemble {bnb} against {bnp} µs "
     "per system-step ({br}×); `swirl study reversal --quick --engines dem` {sd} s wall against pymunk's {sp} s",
     _backend),
    ("the spring law costs {np}× the viscous law on the numpy path and {nb}× compiled", _spring_cost),
    ("f below N_c does depend on k_t (f(26) = {f26} rad/s)", _stiffness),
    ("a wall hit at v_t = v_n leaves r W/v_n = {spring} against {others} for the viscous law, pymunk and the "
     "rigid-body limit", _oblique),
    ("wall hit throws the slip back to u′/u₀ = {total} under `total` and {only} under `spring_only`, against\n  "
     "{stick} for sticking", _coulomb),
    ("The soft wall's e_n is the same at every angle ({wall} for both soft laws", _oblique_e_n),
    ("({soft} soft, {pm} pymunk at\n  v_t = 10 v_n, where pymunk's value still moves by {moves}", _oblique_e_n),
    ("ran all three contact models in {s} s on 2 cores", lambda: {"s": _quick_s()}),
    ("made by `studies/tools/time_make_study.py` in a fresh clone while the 2 cores were shared at load {load}): "
     "the install {install} s, then {cold} s from a cold cache (the compiled soft-disk kernels are built on first "
     "use; study {cold_study} s, figures {cold_plot} s) and {warm} s warm (kernels cached; study {warm_study} s, "
     "figures {warm_plot} s), {verdict} the 180 s cold and 90 s warm aimed at (install excluded)", _make_study),
    ("runs all three contact models in {s} s", lambda: {"s": _quick_s()}),
    *NEAR_CLAIMS,
]


@pytest.mark.parametrize("phrase, compute", CLAIMS, ids=[re.sub(r"\W+", "_", p[:40]) for p, _ in CLAIMS])
def test_readme_quotes_the_committed_tables(phrase, compute):
    expected = " ".join(phrase.format(**compute()).split())
    assert expected in readme(), f"README should say: {expected!r}"


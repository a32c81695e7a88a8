"""The documentation's numbers about the Bullet engine, recomputed from its committed tables
(studies/results/bench/bullet/bench_bullet_*.csv, the main study's bullet rows), as tests/docs/test_readme_box2d.py
does for Box2D: each phrase with its ``{fields}`` must appear in the README or the docs pages."""

from __future__ import annotations

import json

import pytest

from tests.docs.readme_tables import FULL, csv, means, nc, num
from tests.docs.test_readme_numbers import readme


def _dt() -> dict:
    t = csv("bench/bullet/bench_bullet_dt.csv").set_index("dt")
    runs = csv("bench/bullet/bench_bullet_dt_runs.csv")
    return {"f": ", ".join(num(t.loc[dt, "f"], ".2f") for dt in (2e-3, 1e-3, 5e-4, 2e-4)),
            "err_lo": num(t.f_err.min(), ".2f"), "err_hi": num(t.f_err.max(), ".2f"),
            "cpu_lo": num(runs.cpu_us_per_step.min() / 1e3, ".2f"),
            "cpu_hi": num(runs.cpu_us_per_step.max() / 1e3, ".2f"),
            "step": num(t.loc[5e-4, "f"] - t.loc[2e-4, "f"], ".2f"),
            "z": num(abs(t.loc[5e-4, "z"]), ".1f")}


def _stability() -> dict:
    s = csv("bench/bullet/bench_bullet_stability.csv")
    ok = s[s.status == "ok"].dt
    bad = s[s.status != "ok"].dt
    assert ok.max() < bad.min()  # one threshold: every dt below it ran, none above
    return {"ok": num(ok.max() * 1e3, "g"), "bad": num(bad.min() * 1e3, "g")}


def _bullet_invocations() -> list[dict]:
    """The main study's Bullet invocations in provenance.json, in order: N = 32, 33 first, then the rows around."""
    return [p for p in json.loads((FULL / "provenance.json").read_text()) if "--engines bullet" in p["command"]]


def _study() -> dict:
    inv = _bullet_invocations()[0]
    out = {"runs": inv["runs"], "min": num(inv["wall_s"] / 60, ".0f"), "rev": inv["git_rev"][:7],
           "drop": num(means("bullet", "f").loc[32, "mean"] - means("bullet", "f").loc[33, "mean"], ".2f")}
    for e, key in (("bullet", "b"), ("box2d", "x"), ("pymunk", "p")):
        m = means(e, "f")
        out[f"{key}32"], out[f"{key}33"] = num(m.loc[32, "mean"], "+.2f"), num(m.loc[33, "mean"], "+.2f")
        out[f"{key}e32"], out[f"{key}e33"] = num(m.loc[32, "err"], ".2f"), num(m.loc[33, "err"], ".2f")
        t = nc(e)
        out[f"{key}f"], out[f"{key}o"] = num(t.loc["f", "N_c"], ".1f"), num(t.loc["omega_l", "N_c"], ".1f")
        out[f"{key}fl"], out[f"{key}fh"] = num(t.loc["f", "ci_low"], ".1f"), num(t.loc["f", "ci_high"], ".1f")
        out[f"{key}ol"] = num(t.loc["omega_l", "ci_low"], ".1f")
        out[f"{key}oh"] = num(t.loc["omega_l", "ci_high"], ".1f")
    return out


def _added(k: int) -> dict:
    """The k-th Bullet invocation that ran rows after the first (1: N = 30, 31, 34, 35 asked; 2: the resume of
    N = 30, 31), the rows it finished and f at the N it added."""
    inv = [p for p in _bullet_invocations()[1:] if p["runs"] > 0][k - 1]
    m = means("bullet", "f")
    runs = csv("full/runs.csv")
    # the N this invocation added: its rows carry its revision (a later resume may finish the N it left)
    mine = set(runs[(runs.engine == "bullet") & (runs.git_rev == inv["git_rev"])].n)
    done = sorted(int(n) for n in inv["n"] if n in mine and n in m.index)
    return {"asked": inv["runs"], "finished": inv.get("finished_runs", inv["runs"]), "rev": inv["git_rev"][:7],
            "hours": num(inv["wall_s"] / 3600, ".1f"), "min": num(inv["wall_s"] / 60, ".0f"),
            "f": ", ".join(f"f({n}) = {num(m.loc[n, 'mean'], '+.2f')} ± {num(m.loc[n, 'err'], '.2f')}" for n in done)}


def _around() -> dict:
    return _added(1)


def _resumed() -> dict:
    return _added(2)


def _complete() -> dict:
    """The two invocations that completed N = 1..42 (3: the N >= 30 resume stopped after N = 41, 42; 4: the rest)
    and what the whole curve says, against pymunk and Box2D."""
    late, rest = _added(3), _added(4)
    f = means("bullet", "f")
    t = nc("bullet")
    plateau = {e: means(e, "f").loc[10:20, "mean"] for e in ("bullet", "pymunk", "box2d")}
    out = {"rev3": late["rev"], "fin3": late["finished"], "asked3": late["asked"], "hours3": late["hours"],
           "f3": late["f"], "rev4": rest["rev"], "asked4": rest["asked"], "min4": rest["min"],
           "nc": num(t.loc["f", "N_c"], ".1f"),
           "lo": num(t.loc["f", "ci_low"], ".1f"), "hi": num(t.loc["f", "ci_high"], ".1f"),
           "nmin": int(f["mean"].idxmin()), "fmin": num(f["mean"].min(), ".2f"),
           "f40": num(f.loc[40, "mean"], ".2f"), "e40": num(f.loc[40, "err"], ".2f")}
    for key, e in (("p", "bullet"), ("pm", "pymunk"), ("bx", "box2d")):
        out[f"{key}lo"], out[f"{key}hi"] = num(plateau[e].min(), ".1f"), num(plateau[e].max(), ".1f")
    # the page's words: one sign change, locked up to N = 3, no crossing back
    assert t.loc["f", "sign_changes"] == 1 and (f.loc[41:42, "mean"] < 0).all() and f.loc[40, "mean"] < 0
    # locked to the drive (f = Omega = 15.7 rad/s) from N = 2 up to the first N that is not
    locked = f["mean"] > 15.5
    first_free = int(locked[~locked].index.min())
    assert locked.loc[2:first_free - 1].all()
    out.update(nlock=first_free - 1, nfree=first_free, ffree=num(f.loc[first_free, "mean"], ".1f"))
    assert len(set(csv("full/runs.csv").query("engine == 'bullet'").n)) == 42
    return out


CLAIMS = [
    ("--n 32,33 --out studies/results/full --jobs 2` ({runs} runs, {min} min", _study),
    ("revision {rev}; only N = 32 and 33", _study),
    ("f(32) = {b32} ± {be32} and f(33) = {b33} ± {be33} rad/s, N_c = {bf} [{bfl}, {bfh}] from f and "
     "{bo} [{bol}, {boh}] from Ω_L, against Box2D's {xf} and {xo} (f(32) = {x32}, f(33) = {x33}) and pymunk's "
     "{pf} and {po} ({p32}, {p33})",
     _study),
    ("f falls by {drop} rad/s from N = 32 to 33", _study),
    ("(revision {rev}, nice 10 beside other sessions' test loops, which left each worker about 4 % of a core: "
     "{finished} of its {asked} runs finished in {hours} h", _around),
    ("adds {f} rad/s: past the crossing f keeps falling", _around),
    ("(revision {rev}, nice 10 beside other sessions' work: {finished} of its {asked} runs finished in {min} min",
     _resumed),
    ("adds {f} rad/s: before the crossing", _resumed),
    ("(revision {rev3}, beside two whole-suite test loops: {fin3} of its {asked3} runs finished in {hours3} h; "
     "stopped by SIGTERM) adds {f3} rad/s", _complete),
    ("(revision {rev4}, nice 10 beside other work: {asked4} runs in {min4} min) completes **N = 1–42 with 4 seeds**",
     _complete),
    ("locked to the drive up to N = {nlock} (f({nfree}) = {ffree} rad/s), a plateau of {plo}–{phi} rad/s over "
     "N = 10–20 (pymunk {pmlo}–{pmhi}, Box2D {bxlo}–{bxhi}), one sign change (N_c = {nc} [{lo}, {hi}] from f, "
     "as from its first rows), its counter-rotation fastest at N = {nmin} (f = {fmin} rad/s)", _complete),
    ("no crossing back at N = 40 (f(40) = {f40} ± {e40} rad/s)", _complete),
    ("f = {f} rad/s at dt = 2·10⁻³, 10⁻³, 5·10⁻⁴, 2·10⁻⁴ s (errors {err_lo}–{err_hi}), {cpu_lo}–{cpu_hi} ms of CPU a "
     "step", _dt),
    ("(5·10⁻⁴ → 2·10⁻⁴) moved it by {step} rad/s ({z}σ)", _dt),
    ("Largest stable dt: {ok}·10⁻³ s ({bad}·10⁻³ and above trip the deep-overlap guard in both seeds", _stability),
]


@pytest.mark.parametrize("phrase, compute", CLAIMS, ids=[c[0][:40] for c in CLAIMS])
def test_docs_quote_the_bullet_tables(phrase, compute):
    expected = " ".join(phrase.format(**compute()).split())
    assert expected in readme(), f"the docs should say: {expected!r}"

"""The Bullet work-precision numbers that docs/engines.md and docs/results/performance.md quote, recomputed from the
committed tables of ``swirl bench accuracy --engines bullet`` (studies/results/bench/accuracy/bullet/). When the
bench is rerun and a number moves, the test names the phrase the page should now hold."""

from __future__ import annotations

import re
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[2]
FOLDER = ROOT / "studies" / "results" / "bench" / "accuracy" / "bullet"


def _flat(text: str) -> str:
    return re.sub(r"\s+", " ", text)


def _pct(x: float, fmt: str = ".2f") -> str:
    return f"{100 * x:{fmt}} %"


def _phrases() -> dict[str, list[str]]:
    s = pd.read_csv(FOLDER / "bench_accuracy_settings.csv").set_index("label")
    o = pd.read_csv(FOLDER / "bench_accuracy_obs.csv").set_index("label")
    d = s.loc["dt=0.0002"]
    cost = ", ".join(f"{s.loc[lab, 'cost_n37']:.2f}" for lab in ("dt=0.001", "dt=0.0005", "dt=0.0002"))
    its = [s.loc[f"iterations={k}", "cost_n37"] / d.cost_n37 for k in (10, 25, 100)]
    per_step = [s.loc[lab, "cost_n37"] * dt / (d.cost_n37 * 2e-4) for lab, dt in (("dt=0.0005", 5e-4),
                                                                                  ("dt=0.001", 1e-3))]
    short = [s.loc[lab, "short_rms_n37"] for lab in ("dt=0.0005", "dt=0.001")]
    short_it = ", ".join(_pct(s.loc[f"iterations={k}", "short_rms_n37"]) for k in (10, 25, 100))
    wall = max(s.loc[lab, "e_wall"] for lab in ("dt=0.001", "dt=0.0005", "dt=0.0002"))
    ref, dflt, coarse = o.iloc[0], o.loc["dt=0.0002"], o.loc["dt=0.001"]
    assert max(s.e_disk) < 1e-12  # "e_disk is the closed form at every setting"
    engines = [f"Cost at N = 37: {cost} CPU s per simulated s",
               f"and {', '.join(f'{r:.2f}×' for r in its)} the default's with 10, 25, 100 iterations",
               f"{_pct(d.short_rms_n37)} of a radius at the default, {_pct(short[0], '.1f')} and {_pct(short[1])} at "
               f"5·10⁻⁴ and 10⁻³ s, {short_it} with 10, 25, 100 iterations",
               f"e_wall within {_pct(wall)} at every dt",
               f"f = −{-ref.f_ref:.3f} ± {ref.f_ref_err:.3f} rad/s",
               f"the default within {dflt.d_f / dflt.sigma_f:.1f}σ (−{-dflt.f:.2f} ± {dflt.f_err:.2f})",
               f"dt = 10⁻³ s {coarse.d_f:.2f} rad/s less negative ({coarse.d_f / coarse.sigma_f:.1f}σ",
               f"its own noise (2σ = {dflt.eff_omega_l:.2f} rad/s)"]
    performance = [f"({cost} CPU s per simulated s at N = 37",
                   f"a step costs {min(per_step):.1f}–{max(per_step):.1f}× the default's at the coarser two",
                   f"cost {its[0]:.2f}× and {its[1]:.2f}× the default's 50",
                   f"({_pct(s.loc['iterations=10', 'short_rms_n37'])}, {_pct(s.loc['iterations=25', 'short_rms_n37'])} "
                   f"against {_pct(d.short_rms_n37)} of a radius after T/20)"]
    assert dflt.eff_omega_l == max(dflt.eff_f, dflt.eff_omega_l)  # the noise quoted is the verdict's error
    return {"docs/engines.md": engines, "docs/results/performance.md": performance}


def test_the_quoted_bullet_accuracy_numbers_are_the_tables():
    for page, phrases in _phrases().items():
        text = _flat((ROOT / page).read_text())
        missing = [p for p in phrases if _flat(p) not in text]
        assert not missing, f"{page} should say: {missing}"

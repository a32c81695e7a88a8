"""The stress test's summaries: plain-text lines for the terminal and the markdown report (stress.md)."""

from __future__ import annotations

import math
from pathlib import Path

from studies.markdown import md_table


def _g(x: float, unit: str = "") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return f"{x:.3g}{unit}"


def _read(out: Path, name: str):  # noqa: ANN202
    import pandas as pd

    p = out / f"{name}.csv"
    if not p.exists() or p.stat().st_size == 0:
        return None
    df = pd.read_csv(p)
    return df if len(df) else None


def _md(header: list[str], rows: list[list[str]]) -> str:
    import pandas as pd

    return md_table(pd.DataFrame(rows, columns=header))


def format_summary(out: Path) -> str:
    """Plain-text "safe up to" lines from limits.csv and the class counts per section."""
    lines = []
    lim = _read(out, "limits")
    if lim is not None:
        for _, r in lim.iterrows():
            lines.append(
                f"{r.engine:6s} {r.integrator:7s} Y x {r.stiffness_factor:<4g} accurate up to "
                f"{r.measured_accurate_max:.3g} s, stable up to {r.measured_stable_max:.3g} s "
                f"(first unstable {r.measured_unstable_min:.3g} s); guard allows up to "
                f"{r.guard_allows_max:.3g} s"
            )
    for name in ("drive", "hard", "long"):
        df = _read(out, name)
        if df is not None:
            counts = df.groupby(["engine", "cls"]).size().to_dict()
            lines.append(f"{name}: " + ", ".join(f"{e}/{c}: {k}" for (e, c), k in sorted(counts.items())))
    return "\n".join(lines)


def _limits(lim) -> list[str]:  # noqa: ANN001
    lines = ["### Safe up to (dt ladder steps of sqrt 2; N = 37 dense pack + two-body impacts)", ""]
    lines.append(_md(
        ["engine", "integrator", "stiffness", "accurate (<= 2 %) up to", "stable up to", "first unstable",
         "largest scanned dt the guard allows"],
        [[r.engine, r.integrator, f"Y x {r.stiffness_factor:g}", _g(r.measured_accurate_max, " s"),
          _g(r.measured_stable_max, " s"), _g(r.measured_unstable_min, " s"), _g(r.guard_allows_max, " s")]
         for _, r in lim.iterrows()]))  # fmt: skip
    theory = lim[lim["theory_guard"].notna()] if "theory_guard" in lim else lim.iloc[:0]
    if len(theory):
        lines += ["", "### Measured against theoretical limits (DEM; one isolated contact, from "
                  "reference_dem/stability.py)", ""]  # fmt: skip
        lines.append(_md(
            ["integrator", "stiffness", "t_c (disk)", "2/omega0", "spring limit (undamped)",
             "spring-dashpot limit (disk)", "viscous tangential limit", "guard (binding)",
             "measured stable / first unstable"],
            [[r.integrator, f"Y x {r.stiffness_factor:g}", _g(r.theory_contact_time, " s"),
              _g(r.theory_spring_2_over_w0, " s"), _g(r.theory_spring_undamped, " s"),
              _g(r.theory_normal_damped_disk, " s"), _g(r.theory_tangential_viscous, " s"),
              _g(r.theory_guard, " s"), f"{_g(r.measured_stable_max)} / {_g(r.measured_unstable_min)} s"]
             for _, r in theory.iterrows()]))  # fmt: skip
    return lines


def _drive(df) -> list[str]:  # noqa: ANN001
    lines = ["", "### Driving at the default dt (N = 37; class, deepest overlap / r; x = guard refuses)", ""]
    for engine, g in df.groupby("engine"):
        amps = sorted(g.amp_factor.unique())
        freqs = sorted(g.freq_factor.unique())
        lines += [f"**{engine}** (dt = {g['dt'].iloc[0]:g} s) rows: amplitude x, columns: frequency x", ""]
        rows = []
        for a in amps:
            cells = [f"{a:g}"]
            for f in freqs:
                r = g[(g.amp_factor == a) & (g.freq_factor == f)]
                if not len(r):
                    cells.append("")
                    continue
                r = r.iloc[0]
                mark = " x" if r.guard == "refused" else ""
                cells.append(f"{r.cls[:4]} {_g(r.max_overlap)} ({r.peak_accel_g:.2g} g){mark}")
            rows.append(cells)
        lines += [_md(["A x \\ f x"] + [f"{f:g}" for f in freqs], rows), ""]
    return lines


def _hard(df) -> list[str]:  # noqa: ANN001
    names = sorted(df.engine.unique())
    rows = []
    for case, g in df.groupby("case", sort=False):
        cells = [f"{case} ({g.detail.iloc[0]})"]
        for engine in names:
            r = g[g.engine == engine]
            if not len(r):
                cells.append("")
                continue
            r = r.iloc[0]
            why = f": {r.reason}" if isinstance(r.reason, str) and r.reason else ""
            cells.append(f"{r.cls}{why} (overlap {_g(r.max_overlap)} r)")
        rows.append(cells)
    return ["### Hard scenes (default configs)", "", _md(["case"] + names, rows)]


def _long(df) -> list[str]:  # noqa: ANN001
    rows = []
    for _, r in df.iterrows():
        why = f" ({r.reason})" if isinstance(r.reason, str) and r.reason else ""
        rows.append([r.engine, f"{r.periods:g}", f"{r['dt']:g}", f"{r.cls}{why}",
                     f"{_g(r.max_overlap)} ({_g(r.overlap_first_half)}, {_g(r.overlap_second_half)})",
                     f"{_g(r.ke_ratio)} +- {_g(r.ke_ratio_err)}", _g(r.max_radius), _g(r.dish_drift),
                     f"{_g(r.f)} +- {_g(r.f_err)}"])  # fmt: skip
    header = ["engine", "periods", "dt", "class", "deepest overlap / r (1st half, 2nd half)",
              "KE last/first third (after spin-up)", "max radius of a centre [cm]", "dish drift [cm]", "f [rad/s]"]
    return ["", "### Long runs (N = 37, default settings)", "", _md(header, rows)]


def _cost(df) -> list[str]:  # noqa: ANN001
    rows = [[r.engine, f"{r.periods:g}", str(r.check_every), f"{r.wall_s_checks:.3g}", f"{r.wall_s_no_checks:.3g}",
             f"{100 * r.overhead:+.1f} %"] for _, r in df.iterrows()]  # fmt: skip
    header = ["engine", "periods", "check_every", "with checks [s]", "checks only at 2 frames [s]", "overhead"]
    return ["", "### Cost of the safety checks (N = 37, CPU time, best of 3)", "", _md(header, rows)]


def format_report(out: Path) -> str:
    """Markdown tables of a finished study in ``out``: safe-up-to, measured vs theory, drive, hard, long."""
    lines: list[str] = []
    for name, part in (("limits", _limits), ("drive", _drive), ("hard", _hard), ("long", _long), ("cost", _cost)):
        df = _read(out, name)
        if df is not None:
            lines += part(df)
    return "\n".join(lines) + "\n"

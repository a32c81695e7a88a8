"""``swirl show DIR`` and ``swirl report DIR``: a results folder's numbers without rerunning anything.

``show`` prints, per engine (and per cell of a grid study: variant, parameter, start, changed Scene
fields), the seed means of f, Omega_L [rad/s] and D [cm^2/s] at every N with their error bars (the error
model of ``studies.critical``), and N_c (the first + to - crossing of f and of Omega_L) with its 95 %
interval: from the folder's ``nc_<engine>.csv`` where the study wrote one, else computed now from
``runs.csv`` with the same definition (a seeded bootstrap, so the same folder prints the same numbers).

``report`` writes one Markdown page (default ``DIR/report.md``) with the folder's settings and provenance,
the N_c table, the f / Omega_L / D tables and every figure in ``DIR/figures`` (PNG embedded, GIFs and PDFs
linked), with paths relative to the page.
"""

from __future__ import annotations

import argparse
import json
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from reference_dem.atomic import atomic_write_text

from . import engines
from .critical import critical_n, seed_means
from .figures import engine_order, folder_scene, read_runs
from .labels import contact_of, row_scenes, run_label

#: The observables ``show`` and ``report`` tabulate: (column, heading, unit, format).
OBSERVABLES = (("f", "f", "rad/s", ".3f"), ("omega_l", "Omega_L", "rad/s", ".3f"), ("D", "D", "cm^2/s", ".1f"))
#: Bootstrap replicas when N_c is computed here (the studies' default for their own tables is 1000-2000).
N_BOOT = 1000

__all__ = ["N_BOOT", "OBSERVABLES", "cell_columns", "nc_table", "observable_table", "show_text", "write_report"]


def cell_columns(df: pd.DataFrame) -> list[str]:
    """The columns naming a row's cell: those before ``engine`` in the table (a grid's variant, param, value;
    a changed Scene field) and ``start`` when the folder holds more than one start protocol."""
    cols = list(df.columns)
    tags = cols[: cols.index("engine")] if "engine" in cols else []
    if "start" in df.columns and df["start"].nunique(dropna=True) > 1:
        tags.append("start")
    return tags


def _read(folder: Path) -> pd.DataFrame:
    """The folder's finished runs (``read_runs``, with the table's own cell columns as its key)."""
    path = Path(folder) / "runs.csv"
    try:
        head = list(pd.read_csv(path, nrows=0).columns) if path.exists() else []
    except (pd.errors.EmptyDataError, pd.errors.ParserError, UnicodeDecodeError):
        head = []
    return read_runs(folder, columns=tuple(head[: head.index("engine")]) if "engine" in head else ())


def _groups(df: pd.DataFrame, tags: Sequence[str]):  # noqa: ANN202 - yields (cell dict, engine, rows)
    keys = [*tags, "engine"]
    order = {e: k for k, e in enumerate(engine_order(df["engine"]))}
    grouped = sorted(df.groupby(keys, sort=True, dropna=False),
                     key=lambda kv: (tuple(str(x) for x in kv[0][:-1]), order[kv[0][-1]]))
    for key, g in grouped:
        key = key if isinstance(key, tuple) else (key,)
        yield dict(zip(tags, key[:-1], strict=True)), key[-1], g


def observable_table(df: pd.DataFrame, tags: Sequence[str] = ()) -> pd.DataFrame:
    """One row per (cell, engine, N): seeds and, for f, omega_l, D, the seed mean and its error bar."""
    rows = []
    for cell, engine, g in _groups(df, tags):
        per = {col: seed_means(g, col).set_index("n") for col, *_ in OBSERVABLES if col in g}
        for n in sorted(g["n"].unique()):
            row: dict[str, Any] = {**cell, "engine": engine, "n": int(n), "seeds": int((g["n"] == n).sum())}
            for col, *_ in OBSERVABLES:
                m = per.get(col)
                ok = m is not None and n in m.index
                row[col] = float(m.loc[n, "mean"]) if ok else math.nan
                row[col + "_err"] = float(m.loc[n, "err"]) if ok else math.nan
            rows.append(row)
    return pd.DataFrame(rows)


def nc_table(folder: Path, df: pd.DataFrame, tags: Sequence[str] = ()) -> pd.DataFrame:
    """N_c of f and of Omega_L per (cell, engine): the folder's ``nc_<engine>.csv`` when the table holds one
    cell and the file exists (the study's own numbers), else computed now (``source`` says which)."""
    rows = []
    one_cell = not tags or len(df[list(tags)].drop_duplicates()) == 1  # a study's own nc files are per engine
    for cell, engine, g in _groups(df, tags):
        stored = Path(folder) / f"nc_{engine}.csv"
        table = pd.read_csv(stored).set_index("observable") if one_cell and stored.exists() else None
        for obs in ("f", "omega_l"):
            if table is not None and obs in table.index:
                r, source = table.loc[obs].to_dict(), stored.name
            else:
                r = critical_n(g, obs, n_boot=N_BOOT)
                source = f"computed now from runs.csv, {N_BOOT} bootstrap replicas"
            rows.append({**cell, "engine": engine, "observable": obs, "N_c": r["N_c"], "ci_low": r["ci_low"],
                         "ci_high": r["ci_high"], "sign_changes": r.get("sign_changes", math.nan),
                         "N_c_last": r.get("N_c_last", math.nan), "source": source})
    return pd.DataFrame(rows)


def _pm(value: float, err: float, fmt: str) -> str:
    if not np.isfinite(value):
        return "—"
    return f"{value:{fmt}} ± {err:{fmt}}" if np.isfinite(err) else f"{value:{fmt}}"


def _nc_cell(r: pd.Series) -> str:
    if not np.isfinite(r["N_c"]):
        return "no + to − crossing"
    text = f"{r['N_c']:.2f} [{r['ci_low']:.2f}, {r['ci_high']:.2f}]"
    if np.isfinite(r.get("sign_changes", np.nan)) and int(r["sign_changes"]) > 1 and np.isfinite(r["N_c_last"]):
        text += f" (last crossing {r['N_c_last']:.2f})"
    return text


def _label(engine: str, rows: pd.DataFrame | None, folder: Path) -> str:
    # The registry's label and every setting of these rows that is not the engine's default, on the Scene the
    # folder records for each row (studies.labels).
    if rows is None or "config" not in rows:
        return run_label(engine)
    return run_label(engine, rows["config"], scenes=row_scenes(folder, rows))


def _contact(engine: str, rows: pd.DataFrame, folder: Path) -> str:
    # The contact law of these rows as run, on the Scene of each (MuJoCo's condim None: its condims follow it).
    if "config" not in rows:
        return contact_of(engine)
    return contact_of(engine, rows["config"], scenes=row_scenes(folder, rows))


def _cell_text(cell: dict[str, Any]) -> str:
    return ", ".join(f"{k} = {v}" for k, v in cell.items())


def _settings(folder: Path) -> dict[str, Any]:
    path = Path(folder) / "settings.json"
    try:
        raw = json.loads(path.read_text()) if path.exists() else {}
    except (json.JSONDecodeError, UnicodeDecodeError):
        return {}
    return raw if isinstance(raw, dict) else {}  # `[]` or `null`: no settings to show (an AttributeError before)


def _header(folder: Path, df: pd.DataFrame) -> list[str]:
    s = _settings(folder)
    lines = [f"{folder}: study {s.get('study', '?')}, {len(df)} finished runs, engines "
             + ", ".join(engine_order(df["engine"]))]
    if "periods" in s:
        if "start" in s:
            start = f"start {s['start']}"
        elif isinstance(s.get("starts"), list):  # the dense study compares several
            start = f"starts {', '.join(s['starts'])}"
        else:
            start = "crystal start"
        lines.append(f"runs of {s['settle']:g} settling + {s['periods']:g} measured drive periods, {start}")
    scene = folder_scene(folder)  # the fields changed from the paper's (one at the paper's value is none)
    if scene:
        lines.append("scene: " + ", ".join(f"{k} = {v}" for k, v in scene.items())
                     + " (other fields the paper's; CGS units)")
    return lines


def show_text(folder: Path, ns: Sequence[int] | None = None, only: Sequence[str] | None = None) -> str:
    """The text ``swirl show`` prints (see the module docstring)."""
    df = _read(folder)
    if only:
        df = df[df["engine"].isin(only)]
        if df.empty:
            raise ValueError(f"--engines {' '.join(only)}: no finished runs of these engines in {folder}")
    tags = cell_columns(df)
    obs, nc = observable_table(df, tags), nc_table(folder, df, tags)
    if ns:
        obs = obs[obs["n"].isin(ns)]
    out = _header(folder, df)
    heads = "".join(f"{f'{h} [{u}]':>22s}" for _, h, u, _ in OBSERVABLES)
    for (cell, engine, g), (_, g_nc) in zip(_groups(df, tags), nc.groupby([*tags, "engine"], sort=False,
                                                                          dropna=False), strict=True):
        o = obs[(obs["engine"] == engine)]
        for k, v in cell.items():
            o = o[o[k] == v]
        name = f"{engine} ({_label(engine, g, folder)})" + (f"  [{_cell_text(cell)}]" if cell else "")
        out += ["", name, f"{'N':>4s}{'seeds':>6s}{heads}"]
        for _, r in o.iterrows():
            out.append(f"{r['n']:4d}{r['seeds']:6d}" + "".join(f"{_pm(r[c], r[c + '_err'], fmt):>22s}"
                                                              for c, _, _, fmt in OBSERVABLES))
        for _, r in g_nc.iterrows():
            what = "f" if r["observable"] == "f" else "Omega_L"
            out.append(f"  N_c from {what:8s} {_nc_cell(r)}   ({r['source']})")
    out.append("")
    out.append("N_c: the first + to − crossing of the seed-mean curve, linearly interpolated; [95 % interval]. "
               "Errors: max(seed spread, rms block error) / sqrt(seeds).")
    if any((np.isfinite(obs[c]) & ~np.isfinite(obs[c + "_err"])).any() for c, _, _, _ in OBSERVABLES):
        out.append("A value without ± has no error: one seed, and runs too short for a block error (a block "
                   "spans a drive period; an error needs >= 2 measured periods).")
    return "\n".join(out)


def _md_table(rows: list[list[str]], head: list[str]) -> str:
    return "\n".join(["| " + " | ".join(head) + " |", "|" + " --- |" * len(head),
                      *("| " + " | ".join(r) + " |" for r in rows)])


def write_report(folder: Path, out: Path | None = None) -> Path:
    """Write the Markdown report of ``folder`` (see the module docstring); returns its path."""
    folder = Path(folder)
    df = _read(folder)
    out = Path(out) if out is not None else folder / "report.md"
    tags = cell_columns(df)
    obs, nc = observable_table(df, tags), nc_table(folder, df, tags)
    s = _settings(folder)
    rel = Path(os.path.relpath(folder, out.parent))
    lines = [f"# {s.get('study', 'study').capitalize()} study: `{folder}`", ""]
    head = _header(folder, df)
    lines += [f"{len(df)} finished runs.", *(f"{x[0].upper()}{x[1:]}." for x in head[1:]), "", "Engines:", ""]
    by_engine = {e: df[df["engine"] == e] for e in engine_order(df["engine"])}
    lines += [f"* `{e}`: {_label(e, g, folder)}" + (f"; contact model: {_contact(e, g, folder)}"
                                            if e in engines.ENGINES else "") for e, g in by_engine.items()]
    lines.append("")
    prov = Path(folder) / "provenance.json"
    if prov.exists():
        try:
            entries = json.loads(prov.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError):
            entries = []
        if entries:
            lines += ["Made by:", ""]
            lines += [f"* `{e.get('command', '?')}` at revision {e.get('git_rev', '?')}, {e.get('started', '?')}"
                      + (f", {e['wall_s']:.0f} s" if isinstance(e.get("wall_s"), (int, float)) else "")
                      for e in entries]
            lines.append("")
    lines += ["## N_c", "", "The first + to − crossing of the seed-mean curve, linearly interpolated, with its 95 % "
              "bootstrap interval.", ""]
    nc_rows = []
    for (_, g) in nc.groupby([*tags, "engine"], sort=False, dropna=False):
        r_f, r_l = g.set_index("observable").loc["f"], g.set_index("observable").loc["omega_l"]
        cell = [str(r_f[t]) for t in tags]
        nc_rows.append([*cell, f"`{r_f['engine']}`", _nc_cell(r_f), _nc_cell(r_l)])
    lines += [_md_table(nc_rows, [*tags, "engine", "N_c from f", "N_c from Ω_L"]), ""]
    figs = sorted((folder / "figures").glob("*")) if (folder / "figures").is_dir() else []
    if figs:
        lines += ["## Figures", ""]
        for p in figs:
            if p.suffix == ".png":
                lines += [f"![{p.stem}]({(rel / 'figures' / p.name).as_posix()})", ""]
        others = [p for p in figs if p.suffix in (".gif", ".pdf")]
        if others:
            lines += ["Also: " + ", ".join(f"[{p.name}]({(rel / 'figures' / p.name).as_posix()})" for p in others),
                      ""]
    lines += ["## f, Ω_L and D", "", "Seed means ± their error (max(seed spread, rms block error) / √seeds); f and "
              "Ω_L in rad/s, D in cm²/s.", ""]
    for (cell, engine, g) in _groups(df, tags):
        o = obs[obs["engine"] == engine]
        for k, v in cell.items():
            o = o[o[k] == v]
        lines += [f"### `{engine}` ({_label(engine, g, folder)})" + (f", {_cell_text(cell)}" if cell else ""), ""]
        rows = [[str(r["n"]), str(r["seeds"]), *(_pm(r[c], r[c + "_err"], fmt) for c, _, _, fmt in OBSERVABLES)]
                for _, r in o.iterrows()]
        lines += [_md_table(rows, ["N", "seeds", "f", "Ω_L", "D"]), ""]
    atomic_write_text(out, "\n".join(lines))
    return out


# ---- commands -----------------------------------------------------------------------------------------


def _folder(text: str) -> Path:
    path = Path(text)
    if not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is not a folder")
    return path


def cmd_show(args: argparse.Namespace) -> int:
    from .study_options import int_list_option

    # Options first, the folder's content after: a bad option is named even where the folder has no table.
    ns = int_list_option("--n", args.n, low=1) if args.n else None
    only = None
    if args.engines is not None:
        only = [name for part in args.engines for name in part.split(",") if name.strip()]
        if not only:
            raise ValueError(f"--engines {' '.join(args.engines)}: give one or more engine names, e.g. "
                             "--engines dem pymunk")
    print(show_text(args.folder, ns, only))
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    print(write_report(args.folder, Path(args.out) if args.out else None))
    return 0


def register(sub: argparse._SubParsersAction, groups: dict[str, argparse._SubParsersAction]) -> None:
    from .options import add_command

    p = add_command(sub, "show", __doc__, "print f, Omega_L, D and N_c per engine from a results folder "
                    "(no rerun)", cmd_show)
    p.add_argument("folder", type=_folder, help="a study's output folder (with runs.csv)")
    p.add_argument("--n", default=None, help="only these N, e.g. 30-36 (default: every N in the table)")
    p.add_argument("--engines", nargs="+", choices=engines.names(), default=None,
                   help="only these engines (default: every engine in the folder)")
    r = add_command(sub, "report", __doc__, "write one Markdown page with a results folder's tables and "
                    "figures", cmd_report)
    r.add_argument("folder", type=_folder, help="a study's output folder (with runs.csv)")
    r.add_argument("--out", default=None, metavar="FILE", help="the page to write (default FOLDER/report.md)")

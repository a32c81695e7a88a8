"""What every figure of the studies shares: the headless matplotlib set-up, the figures folder, the
results table, and one style per engine (its entry's ``style`` in ``studies.engines.ENGINES``)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from reference_dem.atomic import inside

from . import engines

#: Styles of the engines whose entry gives none (``Engine.style``), in registry order.
#: Their colours are far (CIELAB distance > 30) from every entry's and from each other's, as the entries' are.
FALLBACK_STYLES = (
    {"color": "#17a2b8", "marker": "P"}, {"color": "#e377c2", "marker": "X"}, {"color": "#000000", "marker": "*"},
)  # fmt: skip
#: Line styles and marker faces of the 1st, 2nd, ... engine where one figure draws all engines in one colour.
LINESTYLES = ("-", "--", ":", "-.")


def use_agg() -> Any:
    """Select matplotlib's headless Agg backend (figures go to files, never to a window); returns pyplot."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


#: Markers of the fallback styles past FALLBACK_STYLES (each with every fallback colour).
FALLBACK_MARKERS = ("h", "d", "p", "<", ">", "8", "H", "^")


def fallback_styles() -> Iterator[dict[str, str]]:
    """The styles of entries that give none: FALLBACK_STYLES, then each further (colour, marker) pair of their
    colours and FALLBACK_MARKERS, each pair once (as many as there are engines)."""
    yield from FALLBACK_STYLES
    seen = {(f["color"], f["marker"]) for f in FALLBACK_STYLES}
    for marker in (*(f["marker"] for f in FALLBACK_STYLES), *FALLBACK_MARKERS):
        for colour in (f["color"] for f in FALLBACK_STYLES):
            if (colour, marker) not in seen:
                seen.add((colour, marker))
                yield {"color": colour, "marker": marker}


def engine_style(name: str) -> dict[str, str]:
    """Colour, marker and legend label (the registry's ``label``) of engine ``name``; an engine missing from
    the registry (a table from elsewhere) is drawn in grey crosses labelled with its name."""
    if name not in engines.ENGINES:
        return {"color": "0.4", "marker": "x", "label": name}
    # Fallbacks skip the styles an entry has taken, so every engine keeps a curve of its own.
    taken = {(e.style["color"], e.style["marker"]) for e in engines.ENGINES.values() if e.style}
    fallback = (f for f in fallback_styles() if (f["color"], f["marker"]) not in taken)
    for known in engines.ENGINES:
        style = engines.get(known).style or next(fallback)
        if known == name:
            return {**style, "label": engines.get(name).label}
    raise AssertionError("unreachable")  # pragma: no cover


#: Every registered engine's style, in registry order.
ENGINE_STYLE: dict[str, dict[str, str]] = {name: engine_style(name) for name in engines.ENGINES}


def engine_order(present: Any) -> list[str]:
    """The engine names in ``present`` (e.g. a table's column): registry order first, unknown ones after."""
    present = list(dict.fromkeys(present))
    return [e for e in engines.ENGINES if e in present] + sorted(e for e in present if e not in engines.ENGINES)


def figures_dir(folder: Path, out: Path | None = None) -> Path:
    """The folder a study's figures go to (``out``, default ``folder/figures``), created."""
    out = Path(out) if out is not None else inside(folder, "figures")  # a linked figures/ is refused
    out.mkdir(parents=True, exist_ok=True)
    return out


def read_runs(folder: Path, ok_only: bool = True, columns: tuple[str, ...] = (), study: str | None = None,
              optional: tuple[str, ...] = ()) -> pd.DataFrame:
    """``folder/runs.csv`` through the one reader of study tables (``studies.rows``): torn, duplicated,
    wrongly typed and foreign rows (outside the folder's recorded grid or the engine registry) are dropped,
    with one warning naming the file and each line; only the rows with status "ok" unless ``ok_only`` is
    False. A ValueError naming the file if there is no table, its header lacks a study column (cut short, or
    another study's table: ``columns`` are the ones this study adds), it holds no finished run, or the
    folder's ``settings.json`` names another study than ``study``. ``optional``: columns the study's tables may
    predate (the floor study's hops and floor penetration), NaN in a table without them. Nothing is written."""
    import io

    from .rows import folder_grid, foreign_reason, read_table, rows_text, warn_dropped

    check_study(folder, study)
    path = Path(folder) / "runs.csv"
    if not path.exists():
        raise ValueError(f"{folder} has no runs.csv: run the study with --out {folder} first")
    parsed = read_table(path)
    missing = [c for c in ("engine", "n", "seed", "status", "f", *columns) if c not in parsed.header]
    if missing:
        raise ValueError(f"{path}: no column(s) {', '.join(missing)}: the file is cut short or belongs to another "
                         "study")
    grid = folder_grid(Path(folder))
    kept, dropped = [], list(parsed.dropped)
    for line, row in zip(parsed.lines, parsed.rows, strict=True):
        why = foreign_reason(row, grid)
        if why:
            dropped.append((line, f"foreign: {why}"))
        else:
            kept.append(row)
    warn_dropped(path, sorted(dropped), "left out")
    try:
        df = pd.read_csv(io.StringIO(rows_text(parsed, kept)))
    except (pd.errors.EmptyDataError, pd.errors.ParserError) as exc:
        raise ValueError(f"{path}: not a readable study table ({' '.join(str(exc).split())})") from None
    df = with_engine_code(df).assign(**{c: np.nan for c in optional if c not in df.columns})
    ok = df[df["status"] == "ok"]
    if ok.empty:
        raise ValueError(f"{path}: no finished runs yet ({len(df)} rows, none with status ok)")
    return ok if ok_only else df


def with_engine_code(df: pd.DataFrame) -> pd.DataFrame:
    """``df`` with its ``engine_code`` column complete: rows of a table written before the column get their
    entry's engine code (``engine`` has always named the registry entry, the model)."""
    from reference_dem.trajectory import legacy_engine_code

    filled = df["engine"].map(lambda e: engines.get(e).code if e in engines.ENGINES else legacy_engine_code(e))
    if "engine_code" in df.columns:
        given = df["engine_code"].fillna("").astype(str)
        filled = given.where(given != "", filled)
    return df.assign(engine_code=filled)


#: Units of the Scene fields, for figure notes.
SCENE_UNITS = {"dish_radius": "cm", "amplitude": "cm", "frequency": "Hz", "disk_radius": "cm", "density": "g/cm³",
               "stiffness": "g/s²", "gamma_n": "1/s", "gamma_t": "1/s"}


def folder_scene(folder: Path) -> dict[str, Any]:
    """The Scene fields a study folder changed from the paper's (its settings.json ``scene``, without fields at
    the paper's value; CGS), {} for the paper's scene: what a figure's paper references depend on."""
    import json

    from .study_options import scene_changes

    path = Path(folder) / "settings.json"
    try:
        scene = json.loads(path.read_text()).get("scene") if path.exists() else None
    except (json.JSONDecodeError, UnicodeDecodeError, AttributeError):
        scene = None
    if not isinstance(scene, dict):
        return {}
    try:
        return scene_changes(scene)
    except (TypeError, ValueError):  # a hand-edited scene: not the paper's, named as stored
        return dict(scene)


def scene_note(folder: Path) -> str:
    """"Scene: dish_radius = 5 cm, ... (other fields the paper's)" for a study run with ``--scene`` (from its
    settings.json), else "" (the paper's scene needs no note)."""
    scene = folder_scene(folder)
    if not scene:
        return ""
    return "Scene: " + ", ".join(f"{k} = {v:g} {SCENE_UNITS.get(k, '')}".rstrip() for k, v in scene.items()) + (
        " (other fields the paper's)")


def check_study(folder: Path, study: str | None) -> None:
    """Refuse (ValueError) a folder whose ``settings.json`` names another study than ``study`` (a plot of one
    study drawn from another's table would average over its variants or protocols)."""
    path = Path(folder) / "settings.json"
    if study is None or not path.exists():
        return
    import json

    try:
        stored = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: unreadable settings file ({' '.join(str(exc).split())})") from None
    found = stored.get("study") if isinstance(stored, dict) else None
    if found != study:
        hint = f"; draw it with: swirl plot {found} {folder}" if isinstance(found, str) else ""
        raise ValueError(f"{folder} holds a swirl study {found or '(unnamed)'} folder, not a {study} one{hint}")


def interval_bar(ax: Any, x: float, y: float, low: float, high: float, *, horizontal: bool = True,
                 **style: Any) -> None:
    """A point estimate at (x, y) with its interval [low, high] along x (``horizontal``) or y, drawn as they
    are: a bootstrap percentile interval need not contain its point (few seeds, a curve that crosses near
    an end of the range), and errorbar's offsets would then be negative. ``style`` goes to the marker
    (color, marker, ms, label) and the bar (color, capsize, lw)."""
    bar = {k: style.pop(k) for k in ("capsize", "lw") if k in style}
    if np.isfinite(low) and np.isfinite(high):
        mid, half = (low + high) / 2, abs(high - low) / 2
        where = ([mid], [y]) if horizontal else ([x], [mid])
        # The bar above the point (zorder 3 > 2): an interval narrower than the marker stays in sight.
        ax.errorbar(*where, **({"xerr": [half]} if horizontal else {"yerr": [half]}), fmt="none",
                    color=style.get("color"), zorder=3, **bar)
    ax.plot([x], [y], ls="none", zorder=2, **style)

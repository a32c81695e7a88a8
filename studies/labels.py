"""Labels that follow the physics that ran: an engine's name, its contact law and every setting that is not
its default, read from the rows of a results table (their ``config`` column, the config as run), for
``swirl show``, ``swirl report`` and the figures. A study of ``dem-spring`` at ``tangential_stiffness_ratio = 1``
is labelled with it everywhere, never as the default's.

A default that is a rule over the Scene (MuJoCo's condim None: 1 where a friction coefficient is 0, else 3) is
compared on the Scene each row ran (:func:`row_scenes`, from its folder's settings.json): a row whose stored
value is what the rule gives there ran the default model and is labelled so (``Engine.changed_settings_in``)."""

from __future__ import annotations

import json
import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from reference_dem import Scene

from . import engines
from .engines.defaults import settings_text

__all__ = ["contact_of", "contact_words_of", "floor_words_of", "row_scenes", "run_label", "run_settings",
           "settings_text"]

#: The Scenes of a table's rows: one per row (None: not known), one for every row, or None (none known).
Scenes = Iterable[Scene | None] | Scene | None


def contact_words_of(entry: Any, config: Any, scene: Any = None) -> str:
    """``entry``'s contact words of a run of the config object ``config`` on ``scene`` (None: not known): the
    ``contact_model`` cell of its rows. A run on the floor is named by the entry's ``describe_floor_contact``
    (the floor's contact as run: MuJoCo's condim, the rolling model and its parameter), others by
    ``describe_contact`` (``describe_contact_in`` where the words depend on the Scene: MuJoCo's condim None)."""
    # Only entries with a floor mode have describe_floor_contact, only MuJoCo describe_contact_in; the base class
    # is left unchanged, and with it the code fingerprint (studies.physics) of every engine that imports it.
    floor = getattr(entry, "describe_floor_contact", None)
    words = floor(config) if floor is not None else ""
    if words:
        return words
    in_scene = getattr(entry, "describe_contact_in", None)
    return entry.describe_contact(config) if in_scene is None else in_scene(config, scene)


def floor_words_of(engine: str, configs: Iterable[Any] = ()) -> list[str]:
    """The floor contact of ``engine``'s rows run on the floor (``Engine.floor_words`` of each distinct config
    in ``configs``, JSON cells of a ``config`` column), each once; [] where none ran on a floor."""
    if engine not in engines.ENGINES:
        return []
    words = getattr(engines.get(engine), "floor_words", None)
    return [] if words is None else [w for w in dict.fromkeys(words(c) for c in _configs(engine, configs)) if w]


def _configs(engine: str, configs: Iterable[Any]) -> list[Any]:
    """The distinct configs of ``engine`` in ``configs`` (JSON cells of a ``config`` column), as config objects;
    cells that are empty or unreadable (a table from elsewhere) are skipped."""
    if engine not in engines.ENGINES:
        return []
    entry = engines.get(engine)
    out = []
    for text in dict.fromkeys(str(c) for c in configs if isinstance(c, str) and c.strip()):
        try:
            out.append(entry.config_from_dict(json.loads(text)))
        except (ValueError, TypeError):
            continue
    return out


def _configs_in(engine: str, configs: Iterable[Any], scenes: Scenes) -> list[tuple[Any, Scene | None]]:
    """The distinct (config object, Scene) pairs of ``engine``'s rows: ``configs`` (JSON cells of a ``config``
    column) with ``scenes`` (:data:`Scenes`); cells that are empty or unreadable are skipped, as in ``_configs``."""
    if engine not in engines.ENGINES:
        return []
    cells = list(configs)
    per = [scenes] * len(cells) if scenes is None or isinstance(scenes, Scene) else list(scenes)
    if len(per) != len(cells):
        raise ValueError(f"scenes: {len(per)} Scene(s) for {len(cells)} config cell(s); give one per row")
    entry, parsed, out = engines.get(engine), {}, {}
    for text, scene in zip(cells, per, strict=True):
        if not (isinstance(text, str) and text.strip()):
            continue
        if text not in parsed:
            try:
                parsed[text] = entry.config_from_dict(json.loads(text))
            except (ValueError, TypeError):
                parsed[text] = None
        if parsed[text] is not None:
            where = None if scene is None else json.dumps(scene.to_dict(), sort_keys=True, default=str)
            out.setdefault((text, where), (parsed[text], scene))
    return list(out.values())


def run_settings(engine: str, configs: Iterable[Any], scenes: Scenes = None) -> dict[str, Any]:
    """The settings of ``engine``'s rows that are not its defaults (field -> value as run), from their
    ``config`` cells, each compared on the row's Scene (``scenes``, :data:`Scenes`; None: not known, every field
    as stored: ``Engine.changed_settings_in``); a field whose value differs between rows maps to the tuple of
    its values."""
    entry = engines.get(engine) if engine in engines.ENGINES else None
    if entry is None:
        return {}
    changed = [entry.changed_settings_in(c, s) for c, s in _configs_in(engine, configs, scenes)]
    out: dict[str, Any] = {}
    for key in dict.fromkeys(k for c in changed for k in c):
        default = getattr(entry.default_config(), key, None)
        values = list(dict.fromkeys(json.dumps(c.get(key, default), sort_keys=True) for c in changed))
        decoded = [json.loads(v) for v in values]
        out[key] = decoded[0] if len(decoded) == 1 else tuple(decoded)
    return out


def run_label(engine: str, configs: Iterable[Any] = (), *, sep: str = " ", scenes: Scenes = None) -> str:
    """The engine's registry label and, when its rows ran with settings that are not its defaults (on their
    Scenes ``scenes``: :func:`run_settings`), those settings: "soft disks, Cundall-Strack spring [not the
    defaults: tangential_stiffness_ratio = 1]"."""
    configs = list(configs)
    label = engines.get(engine).label if engine in engines.ENGINES else engine
    changed = run_settings(engine, configs, scenes)
    floor = floor_words_of(engine, configs)  # the floor's contact (condim, rolling model): other floors, other rows
    return (label + (f"{sep}[not the defaults: {settings_text(changed)}]" if changed else "")
            + (f"{sep}[{'; or '.join(floor)}]" if floor else ""))


def contact_of(engine: str, configs: Iterable[Any] = (), scenes: Scenes = None) -> str:
    """The contact law of ``engine``'s rows in words, as run (``Engine.describe_contact`` of their config, on
    their Scenes ``scenes`` where the words depend on it: :func:`contact_words_of`; several configs: each law
    once, joined by "; or ")."""
    if engine not in engines.ENGINES:
        return ""
    entry = engines.get(engine)
    words = list(dict.fromkeys(contact_words_of(entry, c, s) for c, s in _configs_in(engine, configs, scenes)))
    return "; or ".join(words) if words else entry.contact_model


def _same_tag(value: Any, tag: Any) -> bool:
    """Whether a row's cell ``value`` (as read: text or number) is a cell's tag ``tag`` (from settings.json)."""
    if isinstance(tag, (int, float)) and not isinstance(tag, bool):
        try:
            return math.isclose(float(value), float(tag), rel_tol=1e-12, abs_tol=0.0)
        except (TypeError, ValueError):
            return False
    return str(value) == str(tag)


def row_scenes(folder: Path | str | None, rows: Any) -> list[Scene | None]:
    """The Scene each of ``rows`` (a table of ``folder/runs.csv``: a DataFrame, or a list of row dicts) ran on, as
    its folder's ``settings.json`` records it: its ``scene`` (a study's ``--scene``) over the paper's, and the
    ``scene`` of the row's cell in a grid study (``cells``, matched by their tags), with the row's N. None for a
    row where that is not recorded (no or an unreadable settings.json, a row in no recorded cell)."""
    records = rows.to_dict("records") if hasattr(rows, "to_dict") else list(rows)
    try:
        stored = json.loads((Path(folder) / "settings.json").read_text()) if folder is not None else None
    except (OSError, UnicodeDecodeError, ValueError):
        stored = None
    if not isinstance(stored, dict):
        return [None] * len(records)
    base = stored.get("scene") if isinstance(stored.get("scene"), dict) else {}
    cells = stored.get("cells") if isinstance(stored.get("cells"), list) else None
    out: list[Scene | None] = []
    for row in records:
        fields = dict(base)
        if cells is not None:
            found = {json.dumps(c.get("scene") or {}, sort_keys=True) for c in cells
                     if isinstance(c, dict) and isinstance(c.get("tags"), dict)
                     and all(_same_tag(row.get(k), v) for k, v in c["tags"].items())}
            if len(found) != 1:
                out.append(None)
                continue
            fields.update(json.loads(found.pop()))
        try:
            n = row.get("n")
            out.append(Scene(**{**fields, **({"n": int(n)} if n is not None and n == n else {})}))
        except (TypeError, ValueError, OverflowError):
            out.append(None)
    return out

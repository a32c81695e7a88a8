"""Labels that follow the physics that ran: an engine's name, its contact law and every setting that is not
its default, read from the rows of a results table (their ``config`` column, the config as run), for
``swirl show``, ``swirl report`` and the figures. A study of ``dem-spring`` at ``tangential_stiffness_ratio = 1``
is labelled with it everywhere, never as the default's."""

from __future__ import annotations

import json
from collections.abc import Iterable
from typing import Any

from . import engines
from .engines.defaults import settings_text

__all__ = ["contact_of", "contact_words_of", "floor_words_of", "run_label", "run_settings", "settings_text"]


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


def run_settings(engine: str, configs: Iterable[Any]) -> dict[str, Any]:
    """The settings of ``engine``'s rows that are not its defaults (field -> value as run), from their
    ``config`` cells; a field whose value differs between rows maps to the tuple of its values."""
    entry = engines.get(engine) if engine in engines.ENGINES else None
    if entry is None:
        return {}
    changed = [entry.changed_settings(c) for c in _configs(engine, configs)]
    out: dict[str, Any] = {}
    for key in dict.fromkeys(k for c in changed for k in c):
        default = getattr(entry.default_config(), key, None)
        values = list(dict.fromkeys(json.dumps(c.get(key, default), sort_keys=True) for c in changed))
        decoded = [json.loads(v) for v in values]
        out[key] = decoded[0] if len(decoded) == 1 else tuple(decoded)
    return out


def run_label(engine: str, configs: Iterable[Any] = (), *, sep: str = " ") -> str:
    """The engine's registry label and, when its rows ran with settings that are not its defaults, those
    settings: "soft disks, Cundall-Strack spring [not the defaults: tangential_stiffness_ratio = 1]"."""
    configs = list(configs)
    label = engines.get(engine).label if engine in engines.ENGINES else engine
    changed = run_settings(engine, configs)
    floor = floor_words_of(engine, configs)  # the floor's contact (condim, rolling model): other floors, other rows
    return (label + (f"{sep}[not the defaults: {settings_text(changed)}]" if changed else "")
            + (f"{sep}[{'; or '.join(floor)}]" if floor else ""))


def contact_of(engine: str, configs: Iterable[Any] = ()) -> str:
    """The contact law of ``engine``'s rows in words, as run (``Engine.describe_contact`` of their config;
    several configs: each law once, joined by "; or ")."""
    if engine not in engines.ENGINES:
        return ""
    entry = engines.get(engine)
    words = list(dict.fromkeys(contact_words_of(entry, c) for c in _configs(engine, configs)))
    return "; or ".join(words) if words else entry.contact_model

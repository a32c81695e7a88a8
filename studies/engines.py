"""One way to run either engine: a name registry, config construction from strings, and batching. CGS units."""

from __future__ import annotations

import dataclasses
import importlib
import typing
from collections.abc import Callable, Sequence
from typing import Any

from reference_dem import Scene, Trajectory

#: engine name -> (module with ``simulate``, config class path)
ENGINES: dict[str, tuple[str, str]] = {
    "dem": ("reference_dem.dem.engine", "reference_dem.dem.config:DemConfig"),
    "pymunk": ("swirl_pymunk.engine", "swirl_pymunk.config:PymunkConfig"),
}


def _check_name(name: str) -> None:
    if name not in ENGINES:
        raise ValueError(f"unknown engine {name!r}; choose from {sorted(ENGINES)}")


def config_class(name: str) -> type:
    _check_name(name)
    module, cls = ENGINES[name][1].split(":")
    return getattr(importlib.import_module(module), cls)


def _convert(value: str, annotation: Any, default: Any) -> Any:
    kind = type(default) if default is not None else str
    if isinstance(annotation, str):
        kind = {"int": int, "float": float, "bool": bool, "str": str}.get(annotation.split("|")[0].strip(), kind)
    elif annotation in (int, float, bool, str):
        kind = annotation
    if kind is bool:
        low = value.strip().lower()
        if low in ("1", "true", "yes", "on"):
            return True
        if low in ("0", "false", "no", "off"):
            return False
        raise ValueError(f"expected a boolean (true/false), got {value!r}")
    return kind(value)


def make_config(name: str, settings: dict[str, str] | None = None, **typed: Any) -> Any:
    """The engine's frozen config with ``settings`` (strings, from the command line) and typed overrides."""
    cls = config_class(name)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    try:
        hints = typing.get_type_hints(cls)
    except Exception:
        hints = {}
    base = cls()
    changes: dict[str, Any] = {}
    for key, raw in (settings or {}).items():
        if key not in fields:
            raise ValueError(f"{cls.__name__} has no setting {key!r}; settings: {sorted(fields)}")
        try:
            changes[key] = _convert(raw, hints.get(key, fields[key].type), getattr(base, key))
        except ValueError as exc:
            raise ValueError(f"{cls.__name__}.{key}: {exc}") from None
    changes.update({k: v for k, v in typed.items() if v is not None})
    return dataclasses.replace(base, **changes) if changes else base


def simulate(
    name: str,
    scenes: Sequence[Scene],
    config: Any,
    *,
    periods: float,
    settle: float,
    seeds: Sequence[int],
    sample_every: int | None = None,
    fields: tuple[str, ...] = ("vel", "angle", "spin"),
    progress: Callable[[float], None] | None = None,
) -> list[Trajectory]:
    """Run ``scenes`` (one seed each) on engine ``name``; the numpy engine integrates them as one batch."""
    _check_name(name)
    engine = importlib.import_module(ENGINES[name][0])
    kw = dict(periods=periods, settle=settle, sample_every=sample_every, fields=fields)
    if name == "dem":
        out = engine.simulate(list(scenes), config, seed=list(seeds), progress=progress, **kw)
        return list(out)
    trajs = []
    for k, (scene, seed) in enumerate(zip(scenes, seeds, strict=True)):
        sub = None if progress is None else (lambda x, k=k: progress((k + x) / len(scenes)))
        trajs.append(engine.simulate(scene, config, seed=seed, progress=sub, **kw))
    return trajs


def config_from_dict(name: str, values: dict[str, Any]) -> Any:
    """Rebuild an engine config from its ``to_dict()`` (e.g. read back from a table or settings file)."""
    return config_class(name).from_dict(values)

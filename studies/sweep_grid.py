"""A sweep's grid: its :class:`Cell` s (a Scene and per-engine config overrides, tagged by table columns) and the
settings a folder stored, read forward to today's shape (:func:`upgrade_cells`) so that older folders resume.
The runner that plans and runs the grid is ``studies.sweep`` (these names are importable from there too).
CGS units."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from reference_dem import Scene

from . import engines
from .study_options import scene_changes

__all__ = ["Cell", "upgrade_cells"]


@dataclass(frozen=True)
class Cell:
    """One point of a study's parameter grid.

    ``tags`` are table columns naming the cell; ``scene`` overrides Scene fields; ``config`` maps an engine
    name to overrides of its config fields (e.g. ``{"dem": {"clip_attraction": True}}``); ``engines``, if
    given, limits the cell to those engines (otherwise it runs on every engine chosen for the sweep); ``start``,
    if given, is the cell's own start protocol (an engine-free one; otherwise the sweep's) and ``n`` limits it
    to those of the sweep's N (e.g. the floor study's start locked to the drive, at N = 1 only).
    """

    tags: Mapping[str, Any] = field(default_factory=dict)
    scene: Mapping[str, Any] = field(default_factory=dict)
    config: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    engines: tuple[str, ...] | None = None
    start: str | None = None
    n: tuple[int, ...] | None = None

    def runs_on(self, engine: str) -> bool:
        return self.engines is None or engine in self.engines

    def ns(self, sweep_n: Sequence[int]) -> tuple[int, ...]:
        """The sweep's N values this cell runs."""
        return tuple(n for n in sweep_n if self.n is None or n in self.n)

    def to_json(self) -> dict[str, Any]:
        """The cell as recorded in ``settings.json`` (``start`` and ``n`` only when set, so the folders written
        before them compare equal)."""
        return {"tags": dict(self.tags), "scene": dict(self.scene),
                "config": {e: dict(v) for e, v in self.config.items() if v},
                "engines": None if self.engines is None else list(self.engines),
                **({} if self.start is None else {"start": self.start}),
                **({} if self.n is None else {"n": list(self.n)})}  # fmt: skip


def upgrade_cells(stored: dict[str, Any]) -> dict[str, Any]:
    """Stored settings with cells in the pre-registry shape (the config overrides under an engine-name key,
    always listing the then default engines) read as :meth:`Cell.to_json` writes them, so the committed
    ablation and phase folders resume; each engine's stored config through its config class's
    ``upgrade_dict`` (a field added since gets the value the stored rows were made with, e.g. the spring's
    Coulomb rule), so a resume with another value is refused rather than relabelled."""
    stored = _upgrade_configs(stored)
    if isinstance(stored.get("scene"), dict):  # a --scene field at the paper's value is no scene change
        try:
            stored = {**stored, "scene": scene_changes(stored["scene"])}
        except (TypeError, ValueError):
            pass  # a hand-edited scene: compared as stored
    cells = stored.get("cells")
    if not isinstance(cells, list):
        return stored
    new = []
    for c in cells:
        if isinstance(c, dict) and "config" not in c:
            listed = c.get("engines")
            c = {"tags": c.get("tags", {}), "scene": c.get("scene", {}),
                 "config": {k: v for k, v in c.items() if k not in ("tags", "scene", "engines") and v},
                 "engines": None if sorted(listed or []) == sorted(engines.DEFAULT_STUDY_ENGINES) else listed}
        new.append(c)
    return {**stored, "cells": new}


def _upgrade_configs(stored: dict[str, Any]) -> dict[str, Any]:
    out = dict(stored)
    scenes = _stored_scenes(stored)
    for key in ("engines", "configs"):  # the reversal study's and the grids' name for the engine configs
        block = stored.get(key)
        if isinstance(block, dict):
            out[key] = {name: _upgrade_config(engines.get(name).config_class, cfg, scenes)
                        if name in engines.ENGINES and isinstance(cfg, dict) else cfg
                        for name, cfg in block.items()}
    return out


def _upgrade_config(cls: type, cfg: dict[str, Any], scenes: list[Scene] | None) -> dict[str, Any]:
    # A class whose old default differs from today's only on some Scenes (MuJoCo's condim at mu = 0) reads the
    # request with the sweep's Scenes (upgrade_request), so a resume is refused only where the physics differ.
    if scenes is not None and hasattr(cls, "upgrade_request"):
        return cls.upgrade_request(cfg, scenes)
    return cls.upgrade_dict(cfg) if hasattr(cls, "upgrade_dict") else cfg


def _stored_scenes(stored: dict[str, Any]) -> list[Scene] | None:
    """The Scenes of a stored sweep's cells (its --scene over each cell's scene), None where one cannot be
    built (a hand-edited file: the configs are then upgraded as rows are)."""
    base = stored.get("scene") if isinstance(stored.get("scene"), dict) else {}
    cells = stored.get("cells") if isinstance(stored.get("cells"), list) else [{}]
    try:
        return [Scene(**{**base, **(c.get("scene") or {})}) for c in cells]
    except (AttributeError, TypeError, ValueError):
        return None

"""The file round-trip shared by the frozen dataclasses that studies write down (Scene, the engine configs).

``to_dict`` gives the public fields as a plain JSON-ready dict; ``from_dict`` is its inverse and refuses
unknown keys (a foreign or newer file), naming them and the known ones; ``replace`` returns a copy, validated
again by the class's ``__post_init__``. Engine-neutral: the core, both engines and the studies use it.
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

R = TypeVar("R", bound="Record")


class Record:
    """Mixin for a frozen dataclass written to results files (fields starting with ``_`` are private)."""

    def to_dict(self) -> dict[str, Any]:
        """The public fields as a plain dict (JSON-ready)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if not f.name.startswith("_")}

    @classmethod
    def upgrade_dict(cls, data: dict[str, Any]) -> dict[str, Any]:
        """A stored dict of an older version in today's shape (a field added since gets the value the old
        files were made with, where that differs from today's default). Identity unless overridden."""
        return dict(data)

    @classmethod
    def from_dict(cls: type[R], data: dict[str, Any]) -> R:
        """Inverse of :meth:`to_dict` (after :meth:`upgrade_dict`); unknown keys are an error (a foreign or
        newer file)."""
        data = cls.upgrade_dict(data)
        known = {f.name for f in dataclasses.fields(cls) if not f.name.startswith("_")}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"unknown {cls.__name__} field(s) {sorted(unknown)}; known: {sorted(known)}")
        return cls(**data)

    def replace(self: R, **changes: Any) -> R:
        """A copy with some fields changed, validated again."""
        return dataclasses.replace(self, **changes)

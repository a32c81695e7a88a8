"""Without the optional box2d package the package and its config still import, and running says in one line
how to install it."""

from __future__ import annotations

import sys

import pytest

from reference_dem import Scene


def test_missing_box2d_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "Box2D", None)  # import Box2D now raises ImportError
    from swirl_box2d import Box2DConfig, simulate

    Box2DConfig().validate(Scene(n=3))
    with pytest.raises(ImportError, match=r"^the box2d engine needs the optional package box2d: pip install") as info:
        simulate(Scene(n=3), periods=1)
    assert "\n" not in str(info.value)

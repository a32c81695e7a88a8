"""``swirl bench impulse-plain`` pairs every engine that has a bare library loop (issue 32 targets 4 and 7:
MuJoCo and Bullet beside pymunk and Box2D); it and ``swirl bench scaling --only engines`` refuse a ``--ns`` size
they have no settings for in one line."""

from __future__ import annotations

import importlib.util

import pytest

from studies.bench import impulse_plain as ip
from studies.bench import plain_loops


def test_every_engine_with_a_bare_loop_is_benchmarked():
    want = {"pymunk", "box2d"} | {name for name, lib in (("mujoco", "mujoco"), ("bullet", "pybullet"))
                                  if importlib.util.find_spec(lib)}
    assert want <= set(ip.engine_names())
    assert set(ip.engine_names()) == set(plain_loops.names())


def test_a_dearer_engine_runs_fewer_steps_within_the_caps():
    assert ip.steps_for("pymunk", 37) == ip.STEPS[37]
    for name in ip.engine_names():
        for n in ip.NS:
            assert ip.MIN_STEPS <= ip.steps_for(name, n) <= ip.STEPS[n]


@pytest.mark.parametrize(("argv", "sizes"), [(["impulse-plain", "--ns", "40"], "37,300,1000"),
                                            (["impulse-plain", "--ns", "x"], "37,300,1000"),
                                            (["scaling", "--only", "engines", "--ns", "500"],
                                             "42,100,300,1000,3000,10000")])
def test_a_size_without_settings_is_one_line_naming_the_option(argv, sizes, capsys):
    from studies.cli import main

    assert main(["bench", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("swirl: error:") and "--ns" in err and sizes in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1

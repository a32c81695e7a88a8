"""pymunk's state and contact reads with pymunk.batch's set-up made once (swirl_pymunk/space.py: _fast_reader)
give the public calls' numbers, and a pymunk without the internals it uses falls back to the public calls."""

from __future__ import annotations

import numpy as np
import pymunk.batch as pb

from reference_dem import Scene, initial_state
from swirl_pymunk import PymunkConfig, build_space, guard
from swirl_pymunk import space as sp
from swirl_pymunk.engine import run_steps


def _public_rows(system) -> np.ndarray:  # noqa: ANN001
    buf = pb.Buffer()
    pb.get_space_bodies(system.space, sp._FIELDS, buf)
    return np.frombuffer(buf.float_buf(), dtype=np.float64).reshape(-1, sp._LAYOUT.float_stride).copy()


def test_the_fast_reads_equal_the_public_calls():
    scene = Scene(n=37)
    pos, vel = initial_state(scene, 2)
    system = build_space(scene, PymunkConfig(), pos, vel)
    run_steps(system, 0, 50)
    assert system._fast is not None
    assert np.array_equal(system.read(), _public_rows(system))
    buf = pb.Buffer()
    pb.get_space_arbiters(system.space, pb.ArbiterFields.DISTANCE_1, buf)
    public = np.frombuffer(buf.float_buf(), dtype=np.float64)
    assert public.size and guard.deepest_contact(system) == public.min()


def test_without_pymunks_internals_the_public_calls_run(monkeypatch):
    scene = Scene(n=20)
    pos, vel = initial_state(scene, 1)
    system = build_space(scene, PymunkConfig(), pos, vel)
    # A name this pymunk does not have (as after a change of its internals): no fast reader, no exception.
    assert sp._fast_reader(system.space, pb.Buffer(), "cpSpaceEachBody", "noSuchCallback", sp._FIELDS, 6) is None
    fast = system._fast
    monkeypatch.setattr(sp, "_fast_reader", lambda *args: None)
    monkeypatch.setattr(guard, "_fast_reader", lambda *args: None)
    slow = build_space(scene, PymunkConfig(), pos, vel)
    assert slow._fast is None
    run_steps(system, 0, 30)
    run_steps(slow, 0, 30)
    assert np.array_equal(slow.read(), fast())  # the same state, read either way
    assert guard.deepest_contact(slow) == guard.deepest_contact(system)


def test_the_drive_steps_through_chipmunks_calls_and_the_public_ones_where_pymunk_has_work():
    # Drive calls cpSpaceStep & co. itself (pymunk's Python around them skipped); a space with a collision
    # handler keeps Space.step (which runs what the handlers queue). Both step the same numbers.
    import pymunk

    from swirl_pymunk.engine import Drive

    scene = Scene(n=20)
    pos, vel = initial_state(scene, 1)
    direct, public = (build_space(scene, PymunkConfig(), pos, vel) for _ in range(2))
    public.space.on_collision(None, None, post_solve=lambda arbiter, space, data: None)
    a, b = Drive(direct), Drive(public)
    assert a._step is pb.lib.cpSpaceStep and b._step is pymunk.Space.step
    a.run(0, 40)
    b.run(0, 40)
    assert np.array_equal(direct.read(), public.read())

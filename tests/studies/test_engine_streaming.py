"""Every registry engine streams: with ``keep_frames`` its observables accumulate while the run goes (memory
independent of the run's length, as ``swirl run`` and the studies use it) and equal those computed from every
stored frame; a new engine gets this test by registering (and fails it until it streams)."""

from __future__ import annotations

import numpy as np
import pytest

from reference_dem import Scene, accumulate
from reference_dem import observables as obs
from studies import engines


@pytest.mark.parametrize("name", engines.names())
def test_streamed_summary_equals_the_one_from_stored_frames(name, monkeypatch):
    e = engines.get(name)
    assert e.streams, f"{name}: keeps every frame; memory would grow with the run's length"
    monkeypatch.setattr(accumulate, "CHUNK_BYTES", 8_000)  # several chunks in a short run
    kw = dict(periods=1.0, settle=0.25, seeds=[1])
    (framed,) = e.simulate([Scene(n=7)], None, **kw)
    (streamed,) = e.simulate([Scene(n=7)], None, keep_frames=3, **kw)
    want, got = obs.summary(framed), streamed.info["summary"]
    for key, value in want.items():
        if value is None or (isinstance(value, float) and not np.isfinite(value)):
            assert got[key] is None or not np.isfinite(got[key]), key
        else:
            assert got[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key
    assert streamed.n_frames == 3 and np.array_equal(streamed.pos, framed.pos[-3:])
    assert np.array_equal(streamed.dish_pos, framed.dish_pos[-3:])
    assert streamed.info["frames_recorded"] == framed.n_frames

"""studies.bench.common.interleaved, the one interleaved timer of the benchmarks (impulse-plain, pymunk-cost and
the Box2D frame bench each had their own copy): the order rotates by one each round, a gc.collect() before each
call, every time kept in the order taken."""

from studies.bench import common


def test_the_order_rotates_each_round_with_a_collection_before_each_call(monkeypatch):
    calls: list[str] = []
    monkeypatch.setattr(common.gc, "collect", lambda: calls.append("gc"))

    def timed(name: str, seconds: float):
        return lambda: calls.append(name) or seconds

    t = common.interleaved({"a": timed("a", 1.0), "b": timed("b", 2.0), "c": timed("c", 3.0)}, repeats=4)
    order = [c for c in calls if c != "gc"]
    assert order == list("abc" "bca" "cab" "abc")
    assert calls == [x for c in order for x in ("gc", c)]
    assert t == {"a": [1.0] * 4, "b": [2.0] * 4, "c": [3.0] * 4}


def test_two_variants_alternate_which_goes_first():
    # The Box2D frame bench's lab/dish pairs as it timed them: lab first in even repeats, dish first in odd ones.
    order: list[str] = []
    common.interleaved({"lab": lambda: order.append("lab") or 0.0, "dish": lambda: order.append("dish") or 0.0}, 3)
    assert order == ["lab", "dish", "dish", "lab", "lab", "dish"]

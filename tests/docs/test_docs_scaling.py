"""The performance page's cost-against-N numbers, recomputed from
studies/results/bench/scaling/bench_scaling_engines.csv (``swirl bench scaling --only engines``)."""

from __future__ import annotations

import pytest

from tests.docs.readme_tables import csv, num, user_text


def _table():
    return csv("bench/scaling/bench_scaling_engines.csv")


def _setup() -> dict:
    df = _table()
    worst = df.loc[df.setup_share.idxmax()]
    top = df.groupby("engine", sort=False).n.max()
    short = "".join(f"; {name} to N = {int(n)}" for name, n in top.items() if n < df.n.max())
    return {"share": num(100 * df.setup_share.max(), ".2g"), "engine": worst.engine, "n": int(worst.n),
            "nmax": int(df.n.max()), "engines": ", ".join(dict.fromkeys(df.engine)), "short": short}


def _backends() -> dict:
    """What the soft-disk rows ran on (the backend column, issue 32 target 7)."""
    g = _table().query("engine.str.startswith('dem')")
    words = {"numba": "the compiled kernel", "numpy": "the reference numpy path"}
    used = sorted(set(g.backend))
    return {"backends": " and ".join(used), "what": ", ".join(words.get(b, b) for b in used)}


def _plain() -> dict:
    g = _table().query("engine == 'pymunk'").sort_values("n")
    return {"ratios": ", ".join(num(x, ".2f") for x in g.vs_plain), "ns": ", ".join(str(int(n)) for n in g.n)}


def _plain_box2d() -> dict:
    g = _table().query("engine == 'box2d'").sort_values("n")
    return {"ratios": ", ".join(num(x, ".2f") for x in g.vs_plain), "ns": ", ".join(str(int(n)) for n in g.n)}


def _dem() -> dict:
    g = _table().query("engine == 'dem'").set_index("n")["ns_per_disk_step"]
    return {"lo": num(g.min(), ".0f"), "hi": num(g.max(), ".0f")}


def _exponent() -> dict:
    from studies.bench.scaling_engines import exponent

    return {"b": num(exponent(_table(), "pymunk"), ".2f")}


CLAIMS = [
    ("the pymunk engine's cost per disk-step grows as N^{b} for N ≥ 1000 in this table", _exponent),
    ("measured for {engines} from N = 42 to {nmax}{short}", _setup),
    ("soft-disk rows ran on the {backends} backend ({what})", _backends),
    ("set-up (placement and building the engine's state) is at most {share} % of a 65-period run "
     "({engine}, N = {n})", _setup),
    ("the pymunk engine costs {ratios} times a plain pymunk loop of the same space at N = {ns}", _plain),
    ("the soft-disk engine {lo}–{hi} ns per disk-step", _dem),
    ("The Box2D engine costs {ratios} times a plain Box2D loop (`dish.linearVelocity = u; world.Step`) at N = {ns}",
     _plain_box2d),
]


@pytest.mark.parametrize("phrase, compute", CLAIMS, ids=[p[:30] for p, _ in CLAIMS])
def test_performance_page_quotes_the_scaling_table(phrase, compute):
    expected = " ".join(phrase.format(**compute()).split())
    assert expected in " ".join(user_text().split()), f"docs should say: {expected!r}"

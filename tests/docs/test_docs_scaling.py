"""The performance page's cost-against-N numbers, recomputed from
studies/results/bench/scaling/bench_scaling_engines.csv (``swirl bench scaling --only engines``; process CPU
time, the wall columns where the page quotes them as such)."""

from __future__ import annotations

import pytest

from tests.docs.readme_tables import csv, num, user_text


def _table():
    return csv("bench/scaling/bench_scaling_engines.csv")


def _setup() -> dict:
    df = _table()
    worst = df.loc[df.setup_share_cpu.idxmax()]
    top = df.groupby("engine", sort=False).n.max()
    short = "".join(f"; {name} to N = {int(n)}" for name, n in top.items() if n < df.n.max())
    return {"share": num(100 * df.setup_share_cpu.max(), ".2g"), "engine": worst.engine, "n": int(worst.n),
            "nmax": int(df.n.max()), "engines": ", ".join(dict.fromkeys(df.engine)), "short": short}


def _backends() -> dict:
    """What the soft-disk rows ran on (the backend column, issue 32 target 7)."""
    g = _table().query("engine.str.startswith('dem')")
    words = {"numba": "the compiled kernel", "numpy": "the reference numpy path"}
    used = sorted(set(g.backend))
    return {"backends": " and ".join(used), "what": ", ".join(words.get(b, b) for b in used)}


def _plain_of(engine: str):  # noqa: ANN202
    """The CPU ratios of ``engine``'s rows to its bare library loop, and their N."""
    def compute() -> dict:
        df = _table()
        g = df[df.engine == engine].sort_values("n")
        return {"ratios": ", ".join(num(x, ".2f") for x in g.vs_plain_cpu),
                "ns": ", ".join(str(int(n)) for n in g.n)}
    return compute


def _dem() -> dict:
    g = _table().query("engine == 'dem'").set_index("n")
    return {"lo": num(g.cpu_ns_per_disk_step.min(), ".0f"), "hi": num(g.cpu_ns_per_disk_step.max(), ".0f"),
            "wlo": num(g.ns_per_disk_step.min(), ".0f"), "whi": num(g.ns_per_disk_step.max(), ".0f")}


def _bullet_jump() -> dict:
    """Bullet's CPU cost per disk-step at its largest N against N = 300 (the wall time once read as a 16x jump)."""
    df = _table()
    g = df[df.engine == "bullet"].set_index("n").cpu_ns_per_disk_step
    top = int(g.index.max())
    return {"us": num(g[top] / 1e3, ".1f"), "top": top, "x": num(g[top] / g[300], ".1f")}


def _exponent() -> dict:
    from studies.bench.scaling_engines import exponent

    return {"b": num(exponent(_table(), "pymunk", column="cpu_ns_per_disk_step"), ".2f")}


CLAIMS = [
    ("the pymunk engine's CPU cost per disk-step grows as N^{b} for N ≥ 1000 in this table", _exponent),
    ("measured for {engines} from N = 42 to {nmax}{short}", _setup),
    ("soft-disk rows ran on the {backends} backend ({what})", _backends),
    ("set-up (placement and building the engine's state) is at most {share} % of a 65-period run in CPU time "
     "({engine}, N = {n})", _setup),
    ("the pymunk engine costs {ratios} times a plain pymunk loop of the same space at N = {ns}", _plain_of("pymunk")),
    ("the soft-disk engine {lo}–{hi} ns per disk-step in CPU time ({wlo}–{whi} ns wall)", _dem),
    ("the Box2D engine {ratios} times a plain Box2D loop (`dish.linearVelocity = u; world.Step`) at N = {ns}",
     _plain_of("box2d")),
    ("the MuJoCo engine {ratios} times a bare `mj_step` loop of the same model at N = {ns}", _plain_of("mujoco")),
    ("the Bullet engine {ratios} times a bare pybullet loop of the same world at N = {ns}", _plain_of("bullet")),
    ("In CPU time Bullet costs {us} µs per disk-step at N = {top}, {x}× its cost at N = 300", _bullet_jump),
]


@pytest.mark.parametrize("phrase, compute", CLAIMS, ids=[p[:30] for p, _ in CLAIMS])
def test_performance_page_quotes_the_scaling_table(phrase, compute):
    expected = " ".join(phrase.format(**compute()).split())
    assert expected in " ".join(user_text().split()), f"docs should say: {expected!r}"

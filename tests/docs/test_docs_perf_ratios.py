"""The performance page's one table of issue 32's ratios (target 7), every row recomputed from the committed
table it cites: every engine with a bare library loop against it (``swirl bench impulse-plain``, CPU time,
paired rounds; and ``swirl bench scaling --only engines``, CPU time of short runs), the soft kernel against its
minimal loop and the arithmetic floor (``swirl bench kernel``). The page's table must hold exactly these rows,
so a row typed by hand, or left behind when a table is regenerated, fails here."""

from __future__ import annotations

import math

from tests.docs.readme_tables import ROOT, csv, num

PAGE = ROOT / "docs" / "results" / "performance.md"
HEADER = "| engine, part | against | N | ratio | target | met | table |"


def _join(values, spec: str = ".2f") -> str:  # noqa: ANN001
    return ", ".join(num(float(x), spec) for x in values)


def _row(what: str, against: str, ns, ratios, targets, table: str) -> str:  # noqa: ANN001
    """One Markdown row; ``targets`` one per N (a ratio at most its target is met), None where the issue names
    no target (measured, not judged)."""
    if targets is None:
        target, met = "none", "—"
    else:
        words = [num(t, "g") for t in targets]
        target = "≤ " + (words[0] if len(set(words)) == 1 else ", ".join(words))
        met = "yes" if all(r <= t * (1 + 1e-12) for r, t in zip(ratios, targets, strict=True)) else "no"
    return (f"| {what} | {against} | {', '.join(str(int(n)) for n in ns)} | {_join(ratios)} | {target} | "
            f"{met} | `{table}` |")


#: (engine, the row's words, what its bare loop is) in the table's order.
PLAIN = (("pymunk", "pymunk engine", "its plain loop"), ("box2d", "Box2D engine", "its plain loop"),
         ("mujoco", "MuJoCo engine", "a bare `mj_step` loop"), ("bullet", "Bullet engine", "a bare pybullet loop"))


def _plain(engine: str, label: str, against: str) -> list[str]:
    g = csv(f"bench/{engine}/bench_{engine}_plain.csv").sort_values("n")
    target = g.target.iloc[0]
    targets = None if target is None or math.isnan(target) else [float(target)] * len(g)
    s = csv("bench/scaling/bench_scaling_engines.csv").query("engine == @engine and n in (42, 300, 1000)")
    s = s.sort_values("n")
    return [_row(label, f"{against} (CPU, {int(g.repeats.iloc[0])} paired rounds)", g.n, g.vs_plain, targets,
                 f"bench_{engine}_plain.md"),
            _row(label, f"{against} (CPU, short runs, {int(s.repeats.iloc[0])} repeats)", s.n, s.vs_plain_cpu,
                 None if targets is None else [targets[0]] * len(s), "bench_scaling_engines.md")]


def _kernel(name: str, law: str, part: str, over: str) -> str:
    g = csv(f"bench/dem/{name}.csv").query("impl == 'project' and law == @law and part == @part").sort_values("n")
    if over == "floor":
        targets = [3.0 if n >= 10_000 else 2.0 for n in g.n]
        return _row(f"soft kernel ({law}), {part}", "the 10 ns floor", g.n, g.over_floor, targets, f"{name}.md")
    return _row(f"soft kernel ({law}), {part}", "its minimal numba loop", g.n, g.project_over_minimal,
                [1.3] * len(g), f"{name}.md")


def expected_rows() -> list[str]:
    return [*(row for args in PLAIN for row in _plain(*args)),
            _kernel("bench_kernel", "viscous", "force evaluation", "minimal"),
            _kernel("bench_kernel", "viscous", "whole step", "minimal"),
            _kernel("bench_kernel", "viscous", "whole step", "floor"),
            _kernel("bench_kernel_spring", "spring", "force evaluation", "minimal"),
            _kernel("bench_kernel_spring", "spring", "whole step", "minimal"),
            _kernel("bench_kernel_spring", "spring", "whole step", "floor")]


def page_rows() -> list[str]:
    """The data rows of the page's ratio table (the lines after HEADER and its rule, up to a non-row)."""
    lines = PAGE.read_text().splitlines()
    start = lines.index(HEADER) + 2
    rows = []
    for line in lines[start:]:
        if not line.startswith("|"):
            break
        rows.append(line)
    return rows


def test_every_ratio_row_is_recomputed_from_its_table():
    assert page_rows() == expected_rows()


def _ratios(engine: str, column: str = "vs_plain") -> str:
    return _join(csv(f"bench/{engine}/bench_{engine}_plain.csv").sort_values("n")[column])


def _span(engine: str, column: str) -> str:
    g = csv(f"bench/{engine}/bench_{engine}_plain.csv")[column]
    return f"{num(g.min(), '.2f')}–{num(g.max(), '.2f')}"


#: The engines page's sentences on the paired-round tables (docs/engines.md), each recomputed.
PROSE = (
    lambda: f"costs {_ratios('pymunk')} times a\n  plain pymunk loop",
    lambda: f"μ_disk = μ_wall = 0 costs {_span('pymunk', 'mu0_vs_default')} of the default",
    lambda: f"{_ratios('box2d')} times a plain Box2D loop",
    lambda: f"the plain loop at μ = 0 costs\n  {_span('box2d', 'mu0_vs_default')} of the default",
    lambda: f"costs {_ratios('mujoco')} times one bare\n  `mj_step(model, data, steps)` call",
    lambda: f"At μ = 0 (condim 1) the bare loop costs {_span('mujoco', 'mu0_vs_default')} of the default",
    lambda: f"costs {_ratios('bullet')} times a bare pybullet loop",
)


def test_the_engines_page_quotes_the_paired_tables():
    text = " ".join((ROOT / "docs" / "engines.md").read_text().split())
    for phrase in PROSE:
        want = " ".join(phrase().split())
        assert want in text, f"docs/engines.md should say: {want!r}"

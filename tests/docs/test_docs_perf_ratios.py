"""The performance page's one table of issue 32's ratios (target 7), every row recomputed from the committed
table it cites: the impulse engines against their plain loops (``swirl bench impulse-plain``, CPU time, and
``swirl bench scaling --only engines``, wall time of short runs), the soft kernel against its minimal loop and
the arithmetic floor (``swirl bench kernel``). The page's table must hold exactly these rows, so a row typed by
hand, or left behind when a table is regenerated, fails here."""

from __future__ import annotations

from tests.docs.readme_tables import ROOT, csv, num

PAGE = ROOT / "docs" / "results" / "performance.md"
HEADER = "| engine, part | against | N | ratio | target | met | table |"


def _join(values, spec: str = ".2f") -> str:  # noqa: ANN001
    return ", ".join(num(float(x), spec) for x in values)


def _row(what: str, against: str, ns, ratios, targets, table: str) -> str:  # noqa: ANN001
    """One Markdown row; ``targets`` one per N (a ratio at most its target is met)."""
    met = all(r <= t * (1 + 1e-12) for r, t in zip(ratios, targets, strict=True))
    words = [num(t, "g") for t in targets]
    target = "≤ " + (words[0] if len(set(words)) == 1 else ", ".join(words))
    return (f"| {what} | {against} | {', '.join(str(int(n)) for n in ns)} | {_join(ratios)} | {target} | "
            f"{'yes' if met else 'no'} | `{table}` |")


def _plain(engine: str, label: str, target: float) -> list[str]:
    g = csv(f"bench/{engine}/bench_{engine}_plain.csv").sort_values("n")
    s = csv("bench/scaling/bench_scaling_engines.csv").query("engine == @engine and n in (42, 300, 1000)")
    s = s.sort_values("n")
    return [_row(label, f"its plain loop (CPU, {int(g.repeats.iloc[0])} paired rounds)", g.n, g.vs_plain,
                 [target] * len(g), f"bench_{engine}_plain.md"),
            _row(label, "its plain loop (wall, short runs, 3 repeats)", s.n, s.vs_plain, [target] * len(s),
                 "bench_scaling_engines.md")]


def _kernel(name: str, law: str, part: str, over: str) -> str:
    g = csv(f"bench/dem/{name}.csv").query("impl == 'project' and law == @law and part == @part").sort_values("n")
    if over == "floor":
        targets = [3.0 if n >= 10_000 else 2.0 for n in g.n]
        return _row(f"soft kernel ({law}), {part}", "the 10 ns floor", g.n, g.over_floor, targets, f"{name}.md")
    return _row(f"soft kernel ({law}), {part}", "its minimal numba loop", g.n, g.project_over_minimal,
                [1.3] * len(g), f"{name}.md")


def expected_rows() -> list[str]:
    return [*_plain("pymunk", "pymunk engine", 1.15), *_plain("box2d", "Box2D engine", 1.2),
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
    rows = [r for r in page_rows() if "not measured" not in r]
    assert rows == expected_rows()


def test_the_rows_without_a_measurement_say_so():
    """MuJoCo against a bare mj_step loop has no paired measurement committed: its row says that, no number."""
    rest = [r for r in page_rows() if "not measured" in r]
    assert len(rest) == 1 and "MuJoCo" in rest[0]
    assert not any(ch.isdigit() for ch in rest[0].split("|")[4])

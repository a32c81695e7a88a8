"""The performance page's soft-kernel numbers, recomputed from studies/results/bench/dem/bench_kernel.csv,
bench_kernel_before.csv, bench_kernel_spring.csv and bench_kernel_spring_before.csv (``swirl bench kernel``;
issue 32, target 3): the compiled step and force evaluation against a minimal hand-written numba loop, and against
the arithmetic floor."""

from __future__ import annotations

import pytest

from tests.docs.readme_tables import csv, num, user_text


def _ratios(name: str, part: str, law: str = "viscous") -> str:
    g = csv(f"bench/dem/{name}.csv").query("impl == 'project' and law == @law and part == @part")
    return ", ".join(num(x, ".2f") for x in g.sort_values("n").project_over_minimal)


def _floor(name: str, impl: str) -> str:
    g = csv(f"bench/dem/{name}.csv").query("impl == @impl and law == 'viscous' and part == 'whole step'")
    return ", ".join(num(x, ".1f") for x in g.sort_values("n").over_floor)


def _ns(name: str) -> str:
    g = csv(f"bench/dem/{name}.csv").query("impl == 'project' and part == 'whole step'")
    return ", ".join(str(int(n)) for n in sorted(g.n))


def _same() -> dict:
    g = csv("bench/dem/bench_kernel.csv")
    return {"rel": format(g.force_rel_diff.max(), ".1e")}  # an exponent's hyphen, not the README's minus


CLAIMS = [
    ("force evaluation costs {after} times the minimal loop at N = {ns} (before: {before})",
     lambda: {"after": _ratios("bench_kernel", "force evaluation"), "ns": _ns("bench_kernel"),
              "before": _ratios("bench_kernel_before", "force evaluation")}),
    ("the whole step {after} times the minimal loop's (before: {before};",
     lambda: {"after": _ratios("bench_kernel", "whole step"), "before": _ratios("bench_kernel_before", "whole step")}),
    ("the whole step is {after} times the floor (the minimal loop {mini})",
     lambda: {"after": _floor("bench_kernel", "project"), "mini": _floor("bench_kernel", "minimal")}),
    ("its forces equal the engine's to {rel} relative", _same),
    ("the force evaluation costs {force} times its minimal loop and the whole step {step} (before: {bforce} and "
     "{bstep};",
     lambda: {"force": _ratios("bench_kernel_spring", "force evaluation", "spring"),
              "step": _ratios("bench_kernel_spring", "whole step", "spring"),
              "bforce": _ratios("bench_kernel_spring_before", "force evaluation", "spring"),
              "bstep": _ratios("bench_kernel_spring_before", "whole step", "spring")}),
]


@pytest.mark.parametrize("phrase, compute", CLAIMS, ids=[p[:30] for p, _ in CLAIMS])
def test_performance_page_quotes_the_kernel_table(phrase, compute):
    expected = " ".join(phrase.format(**compute()).split())
    assert expected in " ".join(user_text().split()), f"docs should say: {expected!r}"

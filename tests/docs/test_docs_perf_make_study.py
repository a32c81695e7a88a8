"""The performance page's ``make study`` timing (issue 32, target 2) is recomputed from the committed table that
``studies/tools/time_make_study.py`` writes, so a regenerated table with other numbers fails here until the page
follows it, and the page's verdict ("met") must be what the numbers say."""

from __future__ import annotations

from tests.docs.readme_tables import ROOT, csv, num, span

PAGE = ROOT / "docs" / "results" / "performance.md"
#: Issue 32's aims for ``make study``'s study + figures (install excluded), wall seconds on 2 cores.
AIMS = {"cold": 180.0, "warm": 90.0}


def test_the_performance_page_quotes_make_study_timing_from_its_table() -> None:
    t = csv("bench/timing/make_study_timing.csv").set_index("case")
    met = all(t.loc[case, "total_s"] <= aim for case, aim in AIMS.items())
    expected = (
        f"issue 32, target 2; wall seconds on 2 cores at load {span(t['load_1min'].round(0), '.0f')}): install "
        f"{num(t.loc['cold', 'install_s'], '.0f')} s, then the study and its figures "
        f"{num(t.loc['cold', 'total_s'], '.0f')} s from a\n  cold cache (study "
        f"{num(t.loc['cold', 'study_s'], '.0f')} s, "
        f"figures {num(t.loc['cold', 'plot_s'], '.0f')} s) and {num(t.loc['warm', 'total_s'], '.0f')} s warm (study "
        f"{num(t.loc['warm', 'study_s'], '.0f')} s, figures {num(t.loc['warm', 'plot_s'], '.0f')} s): the 180 s cold "
        f"and 90 s warm\n  aimed at (install excluded) are {'met' if met else 'not met'}.")
    assert expected in PAGE.read_text(), f"docs/results/performance.md should say: {expected!r}"

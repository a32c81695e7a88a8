"""fig_floor.png, drawn from the committed floor rows, says each thing once and draws no trend it did not
measure: its N_c panel listed "no crossing: f ≤ 0 from N = 10" three times in one key, and joined the
mu_roll = 0.01 points at mu_floor 0.1 and 0.5 by a line over 0.2, a cell that series did not run."""

from pathlib import Path

import numpy as np

from studies.floor import plot_floor
from tests.helpers import keep_figures_unrendered

FLOOR = Path(__file__).resolve().parents[2] / "studies" / "results" / "floor"


def test_the_floor_figure_keys_say_each_entry_once_and_join_no_cells_not_run(tmp_path, monkeypatch):
    figures = keep_figures_unrendered(monkeypatch)
    plot_floor(FLOOR, out=tmp_path)
    axes = [ax for fig in figures for ax in fig.axes]  # fig_floor.png and fig_floor_plane.png
    panels = [ax for ax in axes if ax.get_title().startswith("N_c with") or " against floor friction" in
              ax.get_title() or "f at the paper's N" in ax.get_title()]
    assert len(figures) == 2 and panels
    for ax in axes:
        if ax.get_legend() is not None:
            texts = [t.get_text() for t in ax.get_legend().get_texts()]
            assert len(texts) == len(set(texts)), texts
    for ax in panels:
        cells = sorted(ax.get_xticks())  # the mu_floor values of the engine's cells
        for line in ax.get_lines():
            x, y = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
            if line.get_linestyle() in ("None", "") or len(x) < 2 or np.ptp(y) == 0:
                continue  # points only, or a horizontal reference line
            # A line may only join neighbouring cells (offsets of side-by-side series aside).
            at = [int(np.argmin(np.abs(np.subtract(cells, v)))) for v in x]
            assert all(b - a == 1 for a, b in zip(at, at[1:], strict=False)), (line.get_label(), x)

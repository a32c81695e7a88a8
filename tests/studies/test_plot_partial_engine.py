"""The reversal figure shows an engine that ran only some of the study's N as partial: every label of it says
which N it ran, and its curves break at the N it did not run (the committed full study holds Bullet at N = 32,
33 only; a line across missing N reads as measured there)."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pandas as pd

from studies import plots
from tests.helpers import keep_figures_unrendered

FULL = Path(__file__).resolve().parents[2] / "studies" / "results" / "full"


def _folder(tmp_path: Path) -> Path:
    """The full study's folder with pymunk's rows at N = 30, 31, 33 only (no trajectories: not drawn here)."""
    out = tmp_path / "full"
    out.mkdir()
    for name in ("settings.json", "provenance.json"):
        shutil.copy(FULL / name, out / name)
    df = pd.read_csv(FULL / "runs.csv")
    keep = (df.engine == "dem") | ((df.engine == "pymunk") & df.n.isin([30, 31, 33]))
    df[keep].to_csv(out / "runs.csv", index=False)
    return out


def _texts(fig) -> list[str]:  # noqa: ANN001
    return [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]


def test_a_partial_engine_is_labelled_and_not_drawn_across_missing_n(tmp_path, monkeypatch):
    figures = keep_figures_unrendered(monkeypatch)
    plots.plot_reversal(_folder(tmp_path), out=tmp_path / "fig")
    (fig,) = figures
    texts = _texts(fig)
    partial = [t for t in texts if "pymunk" in t]
    assert partial and all("partial: only N = 30–31, 33" in t for t in partial), partial
    assert not any("partial" in t for t in texts if "pymunk" not in t)  # the engine run at every N is not
    # Panel (a): pymunk's f curve has a NaN at N = 32 (the line breaks there), dem's none.
    ax = fig.axes[0]
    lines = {line.get_label(): line for line in ax.get_lines()}
    curve = [line for label, line in lines.items() if "pymunk" in label and label.endswith(": f")]
    f_line = curve[0] if curve else next(c for c in ax.containers if "pymunk" in c.get_label())[0]
    x, y = np.asarray(f_line.get_xdata(), float), np.asarray(f_line.get_ydata(), float)
    assert list(x) == [30, 31, 32, 33] and np.isnan(y[2]) and np.isfinite(y[[0, 1, 3]]).all()


def test_the_committed_full_study_marks_no_engine_partial(tmp_path, monkeypatch):
    """Every engine of the committed study ran every N (Bullet's last rows landed in issue 30): its figure names
    all six and calls none partial; an engine missing an N would be marked (the test above)."""
    figures = keep_figures_unrendered(monkeypatch)
    plots.plot_reversal(FULL, out=tmp_path / "fig")
    (fig,) = figures
    texts = _texts(fig)
    runs = pd.read_csv(FULL / "runs.csv")
    assert all(set(g.n) == set(runs.n) for _, g in runs.groupby("engine"))
    assert any("Bullet" in t for t in texts)
    assert not any("partial" in t for t in texts), [t for t in texts if "partial" in t]

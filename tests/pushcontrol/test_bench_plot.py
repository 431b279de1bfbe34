"""The benchmark figure: one panel per task, ours beside the paper's, drawn into a caller's figure."""

from __future__ import annotations

import math
import sys
from pathlib import Path

from matplotlib.figure import Figure

from pushcontrol.bench_plot import plot_bench
from pushcontrol.reproduce import CellSummary, RunRecord, summarize


def _record(task: str, shape: str, model: str, run: int, steps: int, success: bool = True) -> RunRecord:
    return RunRecord(task, shape, model, run, run, success, "success" if success else "budget", steps, 0, 0,
                     0.01, 0.01, 0.01, 20.0, 1.0)


def test_plot_bench_draws_ours_and_the_papers_per_task(tmp_path: Path) -> None:
    records = [_record(t, s, m, r, 3 + r) for t in ("forward", "rotate") for s in "UL" for m in ("baseline", "deep")
               for r in range(2)]
    records.append(_record("forward", "M", "deep", 0, 30, success=False))  # a cell without a success
    cells = summarize(records)
    figure = plot_bench(cells)
    assert isinstance(figure, Figure) and len(figure.axes) == 2
    forward = figure.axes[0]
    heights = sorted(round(bar.get_height(), 2) for bar in forward.patches)
    assert 3.5 in heights and 8.2 in heights and 9.2 not in heights  # ours (mean 3.5), the paper's L baseline
    assert any(t.get_text() == "0/1" for t in forward.texts) and any(t.get_text() == "2/2" for t in forward.texts)
    figure.savefig(tmp_path / "bench.png")
    assert (tmp_path / "bench.png").read_bytes()[:4] == b"\x89PNG"
    assert "matplotlib.pyplot" not in sys.modules or not _pyplot_figures()


def test_plot_bench_uses_the_given_figure_and_tolerates_unknown_cells() -> None:
    own = Figure()
    cell = CellSummary("my_task", "my_shape", "geo", 3, 0, math.nan, math.nan, math.nan, math.nan)
    assert plot_bench([cell], fig=own, title="t") is own
    assert own.axes[0].get_title() == "task 'my_task'"


def _pyplot_figures() -> list[int]:
    import matplotlib.pyplot as plt

    return list(plt.get_fignums())

"""The figure of a benchmark (``pushctl control bench``): steps per cell beside the paper's numbers.

:func:`plot_bench` draws one panel per task (the paper's Tables I-III): for every shape, one bar per model
with our mean steps over the successful runs, its standard deviation as an error bar and the success count
``k/N`` above it, and next to it the paper's number for the same cell as a hatched bar. It returns a
:class:`matplotlib.figure.Figure` and touches no global matplotlib state (no pyplot, no backend change),
so it can draw into a figure of the caller's.

Example::

    result = reproduce(config, "out")
    plot_bench(result.cells).savefig("bench.png", dpi=130)
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, Protocol

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["plot_bench", "BenchCell"]


class BenchCell(Protocol):
    """What the plot reads of a benchmark cell (:class:`pushcontrol.reproduce.CellSummary` is one)."""

    @property
    def task(self) -> str: ...

    @property
    def shape(self) -> str: ...

    @property
    def model(self) -> str: ...

    @property
    def runs(self) -> int: ...

    @property
    def successes(self) -> int: ...

    @property
    def mean_steps(self) -> float: ...

    @property
    def std_steps(self) -> float: ...

    @property
    def paper_steps(self) -> float: ...

    @property
    def success_text(self) -> str: ...

_MODEL_COLOURS = ("#1f4e9c", "#c0392b", "#16a085", "#8e44ad", "#d35400")
_SHAPE_ROWS = {"U": "U shape", "L": "L shape", "M": "Block M"}


def plot_bench(cells: Sequence[BenchCell], *, fig: Figure | None = None, title: str | None = None,
               model_names: Mapping[str, str] | None = None) -> Figure:
    """Steps taken per task, shape and model, ours beside the paper's (see the module docstring).

    Args:
        cells: the cells of a benchmark (:attr:`pushcontrol.reproduce.ReproduceResult.cells`, or
            :func:`pushcontrol.reproduce.summarize` of its records).
        fig: a figure to draw into (it gets one axes per task); default: a new one.
        title: the figure's title (default: the success count over all runs).
        model_names: legend names of the models (the benchmark passes the paper's,
            :data:`pushcontrol.reproduce.MODEL_COLUMNS`); default: the registry names.

    Returns:
        The figure.
    """
    from matplotlib.figure import Figure

    names = dict(model_names or {})
    cells = list(cells)
    tasks = list(dict.fromkeys(c.task for c in cells))
    if fig is None:
        fig = Figure(figsize=(4.2 * max(len(tasks), 1), 4.0), layout="constrained")
    axes = fig.subplots(1, max(len(tasks), 1), squeeze=False)[0]
    by_key = {(c.task, c.shape, c.model): c for c in cells}
    models = list(dict.fromkeys(c.model for c in cells))
    for ax, task in zip(axes, tasks):
        shapes = list(dict.fromkeys(c.shape for c in cells if c.task == task))
        slot = 0.8 / max(2 * len(models), 1)
        for m, model in enumerate(models):
            colour = _MODEL_COLOURS[m % len(_MODEL_COLOURS)]
            label = names.get(model, model)
            for s, shape in enumerate(shapes):
                cell = by_key.get((task, shape, model))
                if cell is None:
                    continue
                ours_x = s - 0.4 + slot * (2 * m + 0.5)
                paper_x = ours_x + slot
                if math.isfinite(cell.mean_steps):
                    ax.bar(ours_x, cell.mean_steps, width=slot, color=colour,
                           yerr=cell.std_steps if math.isfinite(cell.std_steps) else None, capsize=2,
                           error_kw={"lw": 0.8}, label=f"{label}: ours")
                top = cell.mean_steps if math.isfinite(cell.mean_steps) else 0.0
                top += cell.std_steps if math.isfinite(cell.std_steps) else 0.0
                ax.annotate(cell.success_text, (ours_x, top), xytext=(0, 3), textcoords="offset points",
                            ha="center", va="bottom", fontsize=6.5)
                if math.isfinite(cell.paper_steps):
                    ax.bar(paper_x, cell.paper_steps, width=slot, facecolor="white", edgecolor=colour,
                           hatch="///", lw=0.8, label=f"{label}: paper")
        ax.set_xticks(range(len(shapes)), [_SHAPE_ROWS.get(s, s) for s in shapes])
        ax.set_title(f"task {task!r}", fontsize=10)
        ax.set_ylabel("steps to the goal (mean over successful runs)", fontsize=8)
        ax.grid(True, axis="y", lw=0.3, alpha=0.6)
        ax.set_axisbelow(True)
        ax.margins(y=0.12)
    if tasks:
        handles, labels = _legend_entries(axes)
        fig.legend(handles, labels, loc="outside lower center", ncol=max(len(labels), 1), fontsize=8, frameon=False)
    runs = sum(c.runs for c in cells)
    successes = sum(c.successes for c in cells)
    fig.suptitle(title if title is not None else
                 f"closed-loop MPPI beside the paper: {successes}/{runs} runs reached the goal "
                 "(k/N above each bar)", fontsize=10)
    return fig


def _legend_entries(axes: Any) -> tuple[list[Any], list[str]]:
    """One legend entry per label over all panels, in the order they first appear."""
    seen: dict[str, Any] = {}
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels()):
            seen.setdefault(label, handle)
    return list(seen.values()), list(seen)

"""Matplotlib helpers shared by the plot functions of every package (matplotlib is imported on first use).

The convention they serve: a plot function takes an optional ``ax=`` (or ``fig=`` when it needs several
axes), draws there or on a new :class:`matplotlib.figure.Figure` made without pyplot, returns the figure,
and never touches matplotlib's backend or other global state, so it works the same in a script, a
headless job and a notebook. Saving is the caller's job (``fig.savefig``) or an optional ``out=``.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["FIGURE_SUFFIXES", "new_axes", "root_figure", "save_figure"]

FIGURE_SUFFIXES = (".png", ".pdf", ".svg")
"""File types the project's figures are written as (matplotlib picks the format by the suffix)."""


def new_axes(ax: Axes | None, figsize: tuple[float, float], **figure_options: Any) -> tuple[Figure | None, Axes]:
    """``(None, ax)`` for the caller's axes, else ``(figure, axes)`` of a new pyplot-free figure of ``figsize`` in."""
    if ax is not None:
        return None, ax
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, **figure_options)
    return fig, fig.subplots()


def root_figure(ax: Axes) -> Figure:
    """The top-level figure that ``ax`` is drawn in (through any subfigures)."""
    from matplotlib.figure import Figure

    figure: Any = ax.figure
    while not isinstance(figure, Figure):
        figure = figure.figure
    return figure


def save_figure(fig: Figure, out: str | Path, *, dpi: float | str = "figure") -> Path:
    """Write ``fig`` to ``out`` (the format follows the suffix), creating its folder; returns ``out`` as a Path."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    return out

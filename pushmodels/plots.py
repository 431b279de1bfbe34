"""Figures of training and evaluation (matplotlib, imported on first use).

:func:`plot_loss_curve` and :func:`plot_comparison` draw on the caller's axes or figure (``ax=``, ``fig=``)
or on a new pyplot-free figure, return the figure and touch no global matplotlib state (see
:mod:`pushdata.figures`); :func:`loss_curve_png` and :func:`comparison_png` render them to PNG bytes for
the checkpoint folder and ``compare``.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import TYPE_CHECKING

from pushdata.figures import new_axes, root_figure

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure, SubFigure

__all__ = ["plot_loss_curve", "plot_comparison", "loss_curve_png", "comparison_png"]

_DPI = 120


def _png(figure: Figure) -> bytes:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png")
    return buffer.getvalue()


def plot_loss_curve(
    train_loss_m: Sequence[float],
    val_loss_m: Sequence[float],
    *,
    title: str = "",
    mm: bool = False,
    ax: Axes | None = None,
) -> Figure:
    """Training and validation loss per epoch (m per point, or mm with ``mm``), log scale, like Figs. 1-6.

    Args:
        train_loss_m, val_loss_m: the losses per epoch, in metres per point.
        title: the axes' title.
        mm: plot in millimetres.
        ax: axes to draw on; default: a new 6 x 4 in figure, laid out tightly.

    Returns:
        The figure drawn on.
    """
    fig, ax = new_axes(ax, (6.0, 4.0), dpi=_DPI)
    scale, unit = (1e3, "mm") if mm else (1.0, "m")
    epochs = range(1, len(train_loss_m) + 1)
    ax.plot(epochs, [v * scale for v in train_loss_m], label="training")
    ax.plot(epochs, [v * scale for v in val_loss_m], label="validation")
    ax.set_yscale("log")
    ax.set_xlabel("epoch")
    ax.set_ylabel(f"loss (mean point distance, {unit})")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    if fig is not None:
        fig.tight_layout()
    return root_figure(ax)


def loss_curve_png(
    train_loss_m: Sequence[float], val_loss_m: Sequence[float], *, title: str = ""
) -> bytes:
    """:func:`plot_loss_curve` on a new figure, as PNG bytes (the checkpoint's ``loss.png``)."""
    return _png(plot_loss_curve(train_loss_m, val_loss_m, title=title))


def plot_comparison(
    names: Sequence[str],
    one_step_mm: Sequence[float],
    one_step_p95_mm: Sequence[float],
    horizon_mm: Sequence[Sequence[float]],
    *,
    reference_mm: float | None = None,
    reference_horizon_mm: Sequence[float] | None = None,
    fig: Figure | SubFigure | None = None,
) -> Figure:
    """Left: one-step mean and 95th-percentile point error per model; right: rollout error per horizon step.

    Args:
        names: one label per model.
        one_step_mm: mean one-step point error (mm) per model.
        one_step_p95_mm: 95th percentile (mm) per model.
        horizon_mm: per model, the mean point error (mm) after 1, 2, ... steps of an open-loop rollout.
        reference_mm: the "no motion" one-step error, drawn as a line for scale.
        reference_horizon_mm: the "no motion" error after 1, 2, ... steps, drawn dashed.
        fig: a figure (or subfigure) to draw into (it gets two axes side by side); default: a new 10 x 4 in
            figure, laid out tightly.

    Returns:
        The figure drawn on (the root figure of ``fig``).
    """
    new: Figure | None = None
    if fig is None:
        from matplotlib.figure import Figure

        fig = new = Figure(figsize=(10.0, 4.0), dpi=_DPI)
    left, right = fig.subplots(1, 2)
    positions = range(len(names))
    left.bar([i - 0.2 for i in positions], one_step_mm, width=0.4, label="mean")
    left.bar([i + 0.2 for i in positions], one_step_p95_mm, width=0.4, label="95th percentile")
    if reference_mm is not None:
        left.axhline(reference_mm, color="grey", linestyle="--", label="no motion (mean)")
    left.set_xticks(list(positions), list(names), rotation=20)
    left.set_ylabel("one-step point error (mm)")
    left.legend()
    for name, curve in zip(names, horizon_mm):
        right.plot(range(1, len(curve) + 1), curve, marker="o", label=name)
    if reference_horizon_mm is not None:
        right.plot(range(1, len(reference_horizon_mm) + 1), reference_horizon_mm, color="grey", linestyle="--",
                   label="no motion")
    right.set_xlabel("steps rolled out from the first state")
    right.set_ylabel("mean point error (mm)")
    right.set_yscale("log")
    right.grid(True, which="both", alpha=0.3)
    right.legend()
    if new is not None:
        new.tight_layout()
    return root_figure(left)


def comparison_png(
    names: Sequence[str],
    one_step_mm: Sequence[float],
    one_step_p95_mm: Sequence[float],
    horizon_mm: Sequence[Sequence[float]],
    *,
    reference_mm: float | None = None,
    reference_horizon_mm: Sequence[float] | None = None,
) -> bytes:
    """:func:`plot_comparison` on a new figure, as PNG bytes."""
    return _png(plot_comparison(names, one_step_mm, one_step_p95_mm, horizon_mm, reference_mm=reference_mm,
                                reference_horizon_mm=reference_horizon_mm))

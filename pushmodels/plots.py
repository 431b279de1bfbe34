"""Figures as PNG bytes, drawn with matplotlib's Agg canvas (no pyplot, no display, no global state)."""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import Any

__all__ = ["loss_curve_png", "comparison_png"]


def _figure(width: float, height: float) -> tuple[Any, Any]:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(width, height), dpi=120)
    FigureCanvasAgg(figure)
    return figure, figure.subplots


def _png(figure: Any) -> bytes:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png")
    return buffer.getvalue()


def loss_curve_png(
    train_loss_m: Sequence[float], val_loss_m: Sequence[float], *, title: str = ""
) -> bytes:
    """Training and validation loss per epoch (m per point), log scale, like the paper's Figs. 1-6."""
    figure, subplots = _figure(6.0, 4.0)
    ax = subplots()
    epochs = range(1, len(train_loss_m) + 1)
    ax.plot(epochs, train_loss_m, label="training")
    ax.plot(epochs, val_loss_m, label="validation")
    ax.set_yscale("log")
    ax.set_xlabel("epoch")
    ax.set_ylabel("loss (mean point distance, m)")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    figure.tight_layout()
    return _png(figure)


def comparison_png(
    names: Sequence[str],
    one_step_mm: Sequence[float],
    one_step_p95_mm: Sequence[float],
    horizon_mm: Sequence[Sequence[float]],
    *,
    reference_mm: float | None = None,
    reference_horizon_mm: Sequence[float] | None = None,
) -> bytes:
    """Left: one-step mean and 95th-percentile point error per model; right: rollout error per horizon step.

    Args:
        names: one label per model.
        one_step_mm: mean one-step point error (mm) per model.
        one_step_p95_mm: 95th percentile (mm) per model.
        horizon_mm: per model, the mean point error (mm) after 1, 2, ... steps of an open-loop rollout.
        reference_mm: the "no motion" one-step error, drawn as a line for scale.
        reference_horizon_mm: the "no motion" error after 1, 2, ... steps, drawn dashed.
    """
    figure, subplots = _figure(10.0, 4.0)
    left, right = subplots(1, 2)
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
    figure.tight_layout()
    return _png(figure)

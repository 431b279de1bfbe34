"""Predicted against simulated poses: the figure of ``pushctl zoo eval --plot``.

:func:`plot_rollouts` draws one top-down panel per :class:`~pushmodels.evaluate.Rollout` (world frame, cm):
the start footprint (grey), the footprint after the last push as the simulator recorded it (filled, blue)
and as the model predicted it open loop from the same start with the same pushes (dashed, red), the poses
in between faintly, the two centroid paths (a dot per push), and the error after the last push in the
panel's title. It returns a
:class:`matplotlib.figure.Figure`, draws into the caller's figure when given one, and touches no global
matplotlib state (no pyplot, no backend change).

Example::

    import pushmodels
    from pushmodels.evaluate import rollouts
    from pushmodels.rollout_plot import plot_rollouts

    checkpoint = pushmodels.resolve_checkpoint("deep-U")
    plot_rollouts(rollouts(checkpoint), checkpoint.shape).savefig("rollouts.png")
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from pushdata.planar import body_to_world

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from pushdata.shapes import Shape
    from pushmodels.evaluate import Rollout

__all__ = ["plot_rollouts"]

_CM = 100.0
_SIMULATED = "#1f4e9c"
_PREDICTED = "#c0392b"


def _footprint(polygon_body: np.ndarray, state: np.ndarray) -> np.ndarray:
    """The body-frame polygon moved to ``state = [x, y, theta]``, in cm."""
    return body_to_world(polygon_body, np.asarray(state, dtype=float)) * _CM


def plot_rollouts(
    rollouts: Sequence[Rollout], shape: Shape, *, fig: Figure | None = None, title: str | None = None
) -> Figure:
    """One panel per rollout: simulated footprints beside the model's open-loop prediction (module docstring).

    Args:
        rollouts: from :func:`pushmodels.evaluate.rollouts`.
        shape: the shape of the model (its polygon gives the footprints).
        fig: a figure to draw into (it gets one axes per rollout); default: a new one.
        title: the figure's title.

    Returns:
        The figure.
    """
    from matplotlib.figure import Figure
    from matplotlib.patches import Polygon as PolygonPatch

    rollouts = list(rollouts)
    columns = min(max(len(rollouts), 1), 4)
    rows = math.ceil(max(len(rollouts), 1) / columns)
    if fig is None:
        fig = Figure(figsize=(3.6 * columns, 3.8 * rows + 0.6), layout="constrained")
    axes = fig.subplots(rows, columns, squeeze=False).ravel()
    polygon = np.asarray(shape.polygon_body, dtype=float)
    for ax, rollout in zip(axes, rollouts):
        n = len(rollout.simulated)
        ax.add_patch(PolygonPatch(_footprint(polygon, rollout.simulated[0]), closed=True, fc="0.75", ec="0.35",
                                  lw=0.8, label="start"))
        for j in range(1, n - 1):  # the poses in between, faint
            ax.add_patch(PolygonPatch(_footprint(polygon, rollout.simulated[j]), closed=True, fill=False,
                                      ec=_SIMULATED, lw=0.5, alpha=0.25))
            ax.add_patch(PolygonPatch(_footprint(polygon, rollout.predicted[j]), closed=True, fill=False,
                                      ec=_PREDICTED, lw=0.5, ls="--", alpha=0.25))
        if n > 1:
            ax.add_patch(PolygonPatch(_footprint(polygon, rollout.simulated[-1]), closed=True, fc=_SIMULATED,
                                      ec=_SIMULATED, alpha=0.45, lw=1.0, label="simulated"))
            ax.add_patch(PolygonPatch(_footprint(polygon, rollout.predicted[-1]), closed=True, fill=False,
                                      ec=_PREDICTED, ls="--", lw=1.6, label="predicted"))
        ax.plot(*(rollout.simulated[:, :2] * _CM).T, "-o", color=_SIMULATED, ms=2.5, lw=1.0)
        ax.plot(*(rollout.predicted[:, :2] * _CM).T, "--o", color=_PREDICTED, ms=2.5, lw=1.0)
        end = float(rollout.point_error_mm[-1]) if len(rollout.point_error_mm) else 0.0
        ax.set_title(f"trajectory {rollout.trajectory}: {n - 1} pushes,\nerror after the last {end:.1f} mm",
                     fontsize=8.5)
        ax.set_aspect("equal")
        ax.autoscale_view()
        ax.margins(0.08)
        ax.grid(True, lw=0.3, alpha=0.5)
        ax.tick_params(labelsize=7)
        ax.set_xlabel("x world [cm]", fontsize=8)
        ax.set_ylabel("y world [cm]", fontsize=8)
    for ax in axes[len(rollouts):]:
        ax.set_visible(False)
    if rollouts:
        handles, labels = axes[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncol=3, fontsize=8, frameon=False)
    fig.suptitle(title if title is not None else
                 f"{shape.name}: open-loop prediction from the start pose with the recorded pushes", fontsize=10)
    return fig

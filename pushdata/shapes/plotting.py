"""Pictures of shapes (matplotlib, imported on first use).

The plot functions draw on the caller's axes or on a new :class:`matplotlib.figure.Figure` made without
pyplot, return the figure, and never change matplotlib's backend or other global state, so they work the
same in a script, a headless job and a notebook.

Example::

    fig = plot_shape(get_shape("U"))          # a new figure; fig.savefig("U.png") or plot_shape(..., out=...)
    fig, ax = plt.subplots(); plot_shape(get_shape("L"), ax=ax)   # on axes of your own (e.g. a notebook)
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pushdata.figures import new_axes, root_figure, save_figure
from pushdata.shapes.shape import Shape

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["plot_shape"]


def plot_shape(
    shape: Shape,
    out: str | Path | None = None,
    *,
    ax: Axes | None = None,
    label_every: int = 1,
    dpi: int = 150,
) -> Figure:
    """Draw the polygon (body frame, mm), its clockwise-numbered perimeter points and outward normals.

    Unreachable points are drawn as red crosses; the body cloud as grey dots.

    Args:
        shape: the shape to draw.
        out: also save the figure to this image file (its folder is created); the format follows the suffix.
        ax: axes to draw on; default: a new figure (7 x 6.5 in), laid out tightly.
        label_every: number every ``label_every``-th perimeter point.
        dpi: resolution of the saved file.

    Returns:
        The figure drawn on (``ax``'s when given).
    """
    fig, ax = new_axes(ax, (7, 6.5))
    mm = 1000.0
    closed = np.vstack([shape.polygon_body, shape.polygon_body[:1]]) * mm
    ax.fill(closed[:, 0], closed[:, 1], color="#c9d7ea", zorder=0)
    ax.plot(closed[:, 0], closed[:, 1], color="#1f3b63", lw=1.5)
    cloud = shape.cloud_body * mm
    ax.scatter(cloud[:, 0], cloud[:, 1], s=4, color="grey", label="body cloud", zorder=1)
    points, normals = shape.perimeter_points_body * mm, shape.perimeter_normals_body
    reach = shape.reachable
    arrow = 0.06 * float(shape.extent.max()) * mm
    ax.quiver(points[reach, 0], points[reach, 1], normals[reach, 0], normals[reach, 1], color="#2a7f3f",
              angles="xy", scale_units="xy", scale=1 / arrow, width=0.003, label="outward normal")
    ax.scatter(points[reach, 0], points[reach, 1], s=12, color="#2a7f3f", zorder=3, label="reachable point")
    if (~reach).any():
        ax.scatter(points[~reach, 0], points[~reach, 1], s=30, marker="x", color="red", zorder=3,
                   label="unreachable point")
    for index in range(0, len(points), max(1, label_every)):
        offset = normals[index] * arrow * 1.5
        ax.annotate(str(index), points[index] + offset, fontsize=6, ha="center", va="center")
    ax.plot(0, 0, "k+", ms=10, label="centroid (body origin)")
    ax.set_aspect("equal")
    ax.margins(0.12)
    ax.set_xlabel("x body [mm]")
    ax.set_ylabel("y body [mm]")
    ax.set_title(f"shape {shape.name}: {shape.n_perimeter} perimeter points, numbered clockwise")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=3, fontsize=7)
    if fig is not None:
        fig.tight_layout()
    figure = root_figure(ax)
    if out is not None:
        save_figure(figure, out, dpi=dpi)
    return figure

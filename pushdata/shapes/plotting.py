"""Pictures of shapes and datasets (matplotlib, Agg backend; no screen needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pushdata.shapes.shape import Shape

__all__ = ["plot_shape"]


def plot_shape(shape: Shape, out: str | Path, *, label_every: int = 1, dpi: int = 150) -> Path:
    """Draw the polygon (body frame, mm), its clockwise-numbered perimeter points and outward normals.

    Unreachable points are drawn as red crosses; the body cloud as grey dots.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    mm = 1000.0
    fig, ax = plt.subplots(figsize=(7, 6.5))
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
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out

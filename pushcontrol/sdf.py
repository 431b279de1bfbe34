"""A sampled signed distance field of a shape's polygon, looked up in batches with torch.

``ShapeSDF(polygon_body)(points_body (..., 2)) -> (...)``: the distance (m) from each body-frame point to the
polygon outline, positive inside, negative outside, interpolated bilinearly from a grid (``resolution`` m)
that covers the polygon plus a margin; points beyond the grid read the (negative) value at its border.
The interpolation error is below ``resolution`` near the outline, so the sign is exact away from a band of
that width around it. One lookup of ``K * P`` points costs one ``grid_sample`` call, whatever the number of
polygon edges, which is what makes the obstacle cost of MPPI cheap.
"""

from __future__ import annotations

import numpy as np
import shapely
import torch
from shapely.geometry import Polygon

__all__ = ["ShapeSDF", "signed_distance"]


def signed_distance(polygon: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Exact signed distance (m) of points ``(N, 2)`` to a polygon ``(V, 2)``: positive inside (shapely)."""
    poly = Polygon(np.asarray(polygon, dtype=float))
    pts = shapely.points(np.asarray(points, dtype=float))
    distance = shapely.distance(poly.exterior, pts)
    inside = shapely.contains_xy(poly, points[:, 0], points[:, 1])
    return np.where(inside, distance, -distance)


class ShapeSDF:
    """Gridded signed distance field of a body-frame polygon.

    Args:
        polygon_body: ``(V, 2)`` vertices (m), body frame.
        resolution: grid spacing (m).
        margin: how far (m) the grid extends beyond the polygon's bounding box.
        device: torch device of the grid.
        dtype: torch dtype of the grid.
    """

    def __init__(
        self,
        polygon_body: np.ndarray,
        resolution: float = 0.002,
        margin: float = 0.01,
        device: str | torch.device = "cpu",
        dtype: torch.dtype = torch.float32,
    ) -> None:
        polygon = np.asarray(polygon_body, dtype=float)
        low = polygon.min(axis=0) - margin
        high = polygon.max(axis=0) + margin
        counts = np.maximum(2, np.ceil((high - low) / resolution).astype(int) + 1)
        high = low + (counts - 1) * resolution
        xs = np.linspace(low[0], high[0], counts[0])
        ys = np.linspace(low[1], high[1], counts[1])
        gx, gy = np.meshgrid(xs, ys)  # (H, W): rows are y, columns are x
        values = signed_distance(polygon, np.stack([gx.ravel(), gy.ravel()], axis=1)).reshape(gx.shape)
        self.resolution = float(resolution)
        self.low = low
        self.high = high
        self._grid = torch.tensor(values, dtype=dtype, device=device)[None, None]  # (1, 1, H, W)
        self._offset = torch.tensor(low, dtype=dtype, device=device)
        self._scale = torch.tensor(2.0 / (high - low), dtype=dtype, device=device)

    def __call__(self, points_body: torch.Tensor) -> torch.Tensor:
        """Signed distance ``(...)`` (m, positive inside) of body-frame points ``(..., 2)``."""
        lead = points_body.shape[:-1]
        normalised = (points_body.reshape(1, -1, 1, 2) - self._offset) * self._scale - 1.0
        values = torch.nn.functional.grid_sample(
            self._grid, normalised, mode="bilinear", padding_mode="border", align_corners=True
        )
        return values.reshape(lead)

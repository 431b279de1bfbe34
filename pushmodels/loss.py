"""The paper's pose loss (eq. 3): how far the shape's points land from where they should.

For two poses ``a = [x_a, y_a, theta_a]`` and ``b`` of the same body, the error of body-frame point ``p_i`` is
``|R(theta_a) p_i + t_a - (R(theta_b) p_i + t_b)|_2``. The paper sums it over the points; we take the
**mean over the points**, so the loss reads directly as "metres per point" and does not change with the
size of the cloud. It is zero for identical poses, depends on ``theta`` only through ``cos``/``sin`` (hence
invariant to ``theta`` vs ``theta + 2 pi``), and is invariant to moving both poses by the same rigid motion:
that is why the trainer may compare poses in the body frame of ``x_t`` instead of the world frame.
The distance itself is :func:`pushmodels.planar.mean_point_distance`.
"""

from __future__ import annotations

import torch

from pushmodels.planar import mean_point_distance

__all__ = ["point_errors", "pose_loss"]


def point_errors(pose_a: torch.Tensor, pose_b: torch.Tensor, points_body: torch.Tensor) -> torch.Tensor:
    """Mean point distance (m) between two poses of the body, per row.

    Args:
        pose_a: ``(B, 3)`` poses ``[x, y, theta]`` (m, m, rad) in some frame.
        pose_b: ``(B, 3)`` poses in the same frame.
        points_body: ``(N, 2)`` body-frame points (the shape's cloud), m.

    Returns:
        ``(B,)`` mean over the ``N`` points of ``|R_a p_i + t_a - (R_b p_i + t_b)|``, m
        (:func:`~pushmodels.planar.mean_point_distance`; its gradient is 0, not NaN, at distance 0).
    """
    return mean_point_distance(points_body, pose_a, pose_b)


def pose_loss(pose_pred: torch.Tensor, pose_true: torch.Tensor, points_body: torch.Tensor) -> torch.Tensor:
    """Scalar loss (3): :func:`point_errors` averaged over the batch, in metres per point."""
    return point_errors(pose_pred, pose_true, points_body).mean()

"""The paper's pose loss (eq. 3): how far the shape's points land from where they should.

For two poses ``a = [x_a, y_a, theta_a]`` and ``b`` of the same body, the error of body-frame point ``p_i`` is
``|R(theta_a) p_i + t_a - (R(theta_b) p_i + t_b)|_2``. The paper sums it over the points; we take the
**mean over the points**, so the loss reads directly as "metres per point" and does not change with the
size of the cloud. It is zero for identical poses, depends on ``theta`` only through ``cos``/``sin`` (hence
invariant to ``theta`` vs ``theta + 2 pi``), and is invariant to moving both poses by the same rigid motion:
that is why the trainer may compare poses in the body frame of ``x_t`` instead of the world frame.
"""

from __future__ import annotations

import torch

__all__ = ["point_errors", "pose_loss"]


def point_errors(pose_a: torch.Tensor, pose_b: torch.Tensor, points_body: torch.Tensor) -> torch.Tensor:
    """Mean point distance (m) between two poses of the body, per row.

    Args:
        pose_a: ``(B, 3)`` poses ``[x, y, theta]`` (m, m, rad) in some frame.
        pose_b: ``(B, 3)`` poses in the same frame.
        points_body: ``(N, 2)`` body-frame points (the shape's cloud), m.

    Returns:
        ``(B,)`` mean over the ``N`` points of ``|R_a p_i + t_a - (R_b p_i + t_b)|``, m.
    """
    d_cos = torch.cos(pose_a[:, 2]) - torch.cos(pose_b[:, 2])
    d_sin = torch.sin(pose_a[:, 2]) - torch.sin(pose_b[:, 2])
    d_x = (pose_a[:, 0] - pose_b[:, 0])[:, None]
    d_y = (pose_a[:, 1] - pose_b[:, 1])[:, None]
    px, py = points_body[None, :, 0], points_body[None, :, 1]
    diff_x = d_cos[:, None] * px - d_sin[:, None] * py + d_x
    diff_y = d_sin[:, None] * px + d_cos[:, None] * py + d_y
    # vector_norm's backward is 0 (not NaN) where the distance is exactly 0.
    distance = torch.linalg.vector_norm(torch.stack([diff_x, diff_y], dim=-1), dim=-1)
    return distance.mean(dim=1)


def pose_loss(pose_pred: torch.Tensor, pose_true: torch.Tensor, points_body: torch.Tensor) -> torch.Tensor:
    """Scalar loss (3): :func:`point_errors` averaged over the batch, in metres per point."""
    return point_errors(pose_pred, pose_true, points_body).mean()

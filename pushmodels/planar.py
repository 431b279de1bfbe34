"""Planar poses and points in torch: the twin of :mod:`pushdata.planar`, with the same names and semantics.

Conventions (see :mod:`pushdata.planar`): a pose ``[x, y, theta]`` (m, m, rad) places the body frame in the
world frame, ``theta`` wrapped to ``(-pi, pi]``; ``R(theta)`` takes body-frame vectors to the world frame; a
body-frame displacement ``[dx_body, dy_body, dtheta]`` is a pose written in the body frame of another.
Points are ``(..., 2)`` and poses ``(..., 3)`` tensors whose leading dimensions broadcast.

Every function is batched, differentiable and runs on any device and float dtype, and performs the same
operations in the same order as its numpy twin, so the two agree to rounding (a test checks it); they may
differ in the last bits where torch's and the C library's ``atan2`` or ``hypot`` do.
"""

from __future__ import annotations

import math

import torch

__all__ = [
    "wrap_angle",
    "rotation_matrix",
    "rotate",
    "compose",
    "invert",
    "relative_pose",
    "body_to_world",
    "world_to_body",
    "clouds_world",
    "yaw_from_quaternion",
    "mean_point_distance",
]


def wrap_angle(angle: torch.Tensor) -> torch.Tensor:
    """Wrap angles (rad) to ``(-pi, pi]``: ``pi - remainder(pi - angle, 2 pi)``; any shape."""
    return math.pi - torch.remainder(math.pi - angle, 2.0 * math.pi)


def rotation_matrix(theta: torch.Tensor) -> torch.Tensor:
    """Rotation matrices ``R(theta)`` ``(..., 2, 2)`` (body-frame vectors to world) for angles ``(...)`` (rad)."""
    c, s = torch.cos(theta), torch.sin(theta)
    return torch.stack([torch.stack([c, -s], dim=-1), torch.stack([s, c], dim=-1)], dim=-2)


def rotate(vectors: torch.Tensor, theta: torch.Tensor) -> torch.Tensor:
    """Rotate vectors ``(..., 2)`` by ``theta`` ``(...)`` (rad): ``R(theta) v``."""
    c, s = torch.cos(theta), torch.sin(theta)
    return torch.stack([c * vectors[..., 0] - s * vectors[..., 1], s * vectors[..., 0] + c * vectors[..., 1]], dim=-1)


def compose(pose: torch.Tensor, delta_body: torch.Tensor) -> torch.Tensor:
    """Apply body-frame displacements ``(..., 3)`` to world poses ``(..., 3)``: ``[t + R(theta) d, wrap(theta + dt)]``.

    Returns ``(..., 3)`` world poses, ``theta`` wrapped; the inverse of :func:`relative_pose`.
    """
    c, s = torch.cos(pose[..., 2]), torch.sin(pose[..., 2])
    x = pose[..., 0] + c * delta_body[..., 0] - s * delta_body[..., 1]
    y = pose[..., 1] + s * delta_body[..., 0] + c * delta_body[..., 1]
    return torch.stack([x, y, wrap_angle(pose[..., 2] + delta_body[..., 2])], dim=-1)


def relative_pose(pose: torch.Tensor, other: torch.Tensor) -> torch.Tensor:
    """The body-frame displacement ``(..., 3)`` taking ``pose`` to ``other`` (both ``(..., 3)``, world frame).

    ``[R(-theta) (t' - t), wrap(theta' - theta)]``, so ``compose(pose, relative_pose(pose, other)) == other``.
    """
    c, s = torch.cos(pose[..., 2]), torch.sin(pose[..., 2])
    dx, dy = other[..., 0] - pose[..., 0], other[..., 1] - pose[..., 1]
    return torch.stack([c * dx + s * dy, -s * dx + c * dy, wrap_angle(other[..., 2] - pose[..., 2])], dim=-1)


def invert(pose: torch.Tensor) -> torch.Tensor:
    """The pose ``(..., 3)`` of the world frame in the body frame of ``pose``: ``[-R(-theta) t, wrap(-theta)]``."""
    c, s = torch.cos(pose[..., 2]), torch.sin(pose[..., 2])
    x, y = pose[..., 0], pose[..., 1]
    return torch.stack([-(c * x + s * y), s * x - c * y, wrap_angle(-pose[..., 2])], dim=-1)


def body_to_world(points_body: torch.Tensor, pose: torch.Tensor) -> torch.Tensor:
    """Body-frame points ``(..., 2)`` to the world frame of poses ``(..., 3)``: ``R(theta) p + t`` (m)."""
    c, s = torch.cos(pose[..., 2]), torch.sin(pose[..., 2])
    x = points_body[..., 0] * c - points_body[..., 1] * s + pose[..., 0]
    y = points_body[..., 0] * s + points_body[..., 1] * c + pose[..., 1]
    return torch.stack([x, y], dim=-1)


def world_to_body(points_world: torch.Tensor, pose: torch.Tensor) -> torch.Tensor:
    """World-frame points ``(..., 2)`` to the body frame of poses ``(..., 3)``: ``R(-theta) (q - t)`` (m)."""
    c, s = torch.cos(pose[..., 2]), torch.sin(pose[..., 2])
    dx, dy = points_world[..., 0] - pose[..., 0], points_world[..., 1] - pose[..., 1]
    return torch.stack([c * dx + s * dy, -s * dx + c * dy], dim=-1)


def clouds_world(cloud_body: torch.Tensor, poses: torch.Tensor) -> torch.Tensor:
    """Every point of a body cloud ``(N, 2)`` at every pose ``(M, 3)``: world points ``(M, N, 2)`` (m)."""
    return body_to_world(cloud_body[None], poses[:, None])


def yaw_from_quaternion(quaternion: torch.Tensor, *, assume_unit: bool = False) -> torch.Tensor:
    """Rotation about ``z`` (rad, in ``[-pi, pi]``) of quaternions ``(..., 4)`` ``[x, y, z, w]``; see the numpy twin.

    ``assume_unit`` takes ``|q| = 1`` instead of dividing by ``|q|^2``.
    """
    x, y, z, w = quaternion.unbind(dim=-1)
    s = 2.0 if assume_unit else 2.0 / (x * x + y * y + z * z + w * w)
    ys, zs = y * s, z * s
    return torch.atan2(x * ys + w * zs, 1.0 - (y * ys + z * zs))


def mean_point_distance(cloud_body: torch.Tensor, pose_a: torch.Tensor, pose_b: torch.Tensor) -> torch.Tensor:
    """Mean distance (m) between the body points placed at ``pose_a`` and at ``pose_b``: the paper's loss (3).

    For every body point ``p_i``: ``|R(theta_a) p_i + t_a - (R(theta_b) p_i + t_b)|``, averaged over the
    points; zero for identical poses, invariant to ``theta + 2 pi`` and to moving both poses rigidly.

    Args:
        cloud_body: ``(N, 2)`` body-frame points (m), or one cloud per pose ``(..., N, 2)``.
        pose_a: ``(..., 3)`` poses ``[x, y, theta]`` (m, m, rad).
        pose_b: ``(..., 3)`` poses in the same frame, broadcastable against ``pose_a``.

    Returns:
        ``(...)`` mean point distance (m). Its gradient is 0, not NaN, where a distance is exactly 0.
    """
    d_cos = (torch.cos(pose_a[..., 2]) - torch.cos(pose_b[..., 2]))[..., None]
    d_sin = (torch.sin(pose_a[..., 2]) - torch.sin(pose_b[..., 2]))[..., None]
    d_x = (pose_a[..., 0] - pose_b[..., 0])[..., None]
    d_y = (pose_a[..., 1] - pose_b[..., 1])[..., None]
    px, py = cloud_body[..., 0], cloud_body[..., 1]
    diff_x = d_cos * px - d_sin * py + d_x
    diff_y = d_sin * px + d_cos * py + d_y
    # vector_norm's backward is 0 (not NaN) where the distance is exactly 0.
    return torch.linalg.vector_norm(torch.stack([diff_x, diff_y], dim=-1), dim=-1).mean(dim=-1)

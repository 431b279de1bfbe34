"""Planar poses and points in numpy: the project's one home for 2D rigid-body maths.

Conventions (the same in :mod:`pushmodels.planar`, the torch twin with the same names and semantics):

- A *pose* ``[x, y, theta]`` (m, m, rad) places a body frame in the world frame; ``theta`` is wrapped to
  ``(-pi, pi]``. ``R(theta) = [[cos, -sin], [sin, cos]]`` takes body-frame vectors to the world frame.
- A *body-frame displacement* ``delta = [dx_body, dy_body, dtheta]`` is a pose written in the body frame of
  another: :func:`compose` applies it, :func:`relative_pose` recovers it, :func:`invert` is the pose of the
  world frame seen from the body.
- Points are ``(..., 2)`` arrays. Leading dimensions broadcast with NumPy's rules: points ``(N, 2)`` with a
  pose ``(3,)`` give ``(N, 2)``; points ``(B, 2)`` with poses ``(B, 3)`` pair row by row; use
  :func:`clouds_world` (or ``points[None]`` with ``poses[:, None]``) for every point at every pose.

Every function keeps one fixed order of floating-point operations, the one the simulator, the collector and
the dataset files were built with, so results are bit-for-bit those of the code it replaced; the torch twin
performs the same operations in the same order.
"""

from __future__ import annotations

import math
from typing import Any, overload

import numpy as np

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


def _floats(value: Any) -> np.ndarray:
    """``value`` as an array of its own float dtype (integers and Python numbers become float64)."""
    array = np.asarray(value)
    return array if np.issubdtype(array.dtype, np.floating) else array.astype(np.float64)


@overload
def wrap_angle(angle: float) -> float: ...
@overload
def wrap_angle(angle: np.ndarray) -> np.ndarray: ...
def wrap_angle(angle: Any) -> Any:
    """Wrap angles (rad) to ``(-pi, pi]``: ``pi - mod(pi - angle, 2 pi)``.

    Args:
        angle: a number or an array of any shape (rad).

    Returns:
        A float for a 0-d input, else an array of the input's shape (float dtype kept, integers -> float64).
    """
    wrapped = np.pi - np.mod(np.pi - _floats(angle), 2.0 * np.pi)
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped


def rotation_matrix(theta: Any) -> np.ndarray:
    """Rotation matrices ``R(theta)`` ``(..., 2, 2)`` taking body-frame vectors to the world frame.

    Args:
        theta: ``(...)`` angles (rad); a number gives one ``(2, 2)`` matrix.
    """
    theta = _floats(theta)
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([np.stack([c, -s], axis=-1), np.stack([s, c], axis=-1)], axis=-2)


def rotate(vectors: Any, theta: Any) -> np.ndarray:
    """Rotate vectors ``(..., 2)`` by ``theta`` ``(...)`` (rad): ``R(theta) v``, e.g. a body-frame normal to world.

    Leading dimensions of ``vectors[..., 0]`` and ``theta`` broadcast.
    """
    v, theta = _floats(vectors), _floats(theta)
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)


def compose(pose: Any, delta_body: Any) -> np.ndarray:
    """Apply body-frame displacements to poses: ``[t + R(theta) d, wrap(theta + dtheta)]``.

    Args:
        pose: ``(..., 3)`` world poses ``[x, y, theta]`` (m, m, rad).
        delta_body: ``(..., 3)`` displacements ``[dx_body, dy_body, dtheta]`` in the body frame of ``pose``.

    Returns:
        ``(..., 3)`` world poses, ``theta`` wrapped; the inverse of :func:`relative_pose`.
    """
    pose, delta = _floats(pose), _floats(delta_body)
    c, s = np.cos(pose[..., 2]), np.sin(pose[..., 2])
    x = pose[..., 0] + c * delta[..., 0] - s * delta[..., 1]
    y = pose[..., 1] + s * delta[..., 0] + c * delta[..., 1]
    return np.stack([x, y, wrap_angle(pose[..., 2] + delta[..., 2])], axis=-1)


def relative_pose(pose: Any, other: Any) -> np.ndarray:
    """The body-frame displacement taking ``pose`` to ``other``: ``[R(-theta) (t' - t), wrap(theta' - theta)]``.

    Args:
        pose: ``(..., 3)`` world poses (m, m, rad).
        other: ``(..., 3)`` world poses.

    Returns:
        ``(..., 3)`` ``[dx_body, dy_body, dtheta]`` in the body frame of ``pose``, so that
        ``compose(pose, relative_pose(pose, other)) == other`` up to rounding.
    """
    pose, other = _floats(pose), _floats(other)
    c, s = np.cos(pose[..., 2]), np.sin(pose[..., 2])
    dx, dy = other[..., 0] - pose[..., 0], other[..., 1] - pose[..., 1]
    return np.stack([c * dx + s * dy, -s * dx + c * dy, wrap_angle(other[..., 2] - pose[..., 2])], axis=-1)


def invert(pose: Any) -> np.ndarray:
    """The pose of the world frame in the body frame: ``[-R(-theta) t, wrap(-theta)]``.

    ``compose(pose, invert(pose))`` is the identity pose ``[0, 0, 0]`` and ``invert(invert(pose)) == pose``
    (up to rounding); ``invert(pose) == relative_pose(pose, 0)``.

    Args:
        pose: ``(..., 3)`` world poses (m, m, rad).
    """
    pose = _floats(pose)
    c, s = np.cos(pose[..., 2]), np.sin(pose[..., 2])
    x, y = pose[..., 0], pose[..., 1]
    return np.stack([-(c * x + s * y), s * x - c * y, wrap_angle(-pose[..., 2])], axis=-1)


def body_to_world(points_body: Any, pose: Any) -> np.ndarray:
    """Body-frame points to the world frame: ``R(theta) p + t``.

    Args:
        points_body: ``(..., 2)`` points in the body frame (m).
        pose: ``(..., 3)`` poses of the body frame ``[x, y, theta]`` (m, m, rad); leading dimensions
            broadcast with those of the points (``(N, 2)`` with ``(3,)`` gives ``(N, 2)``).

    Returns:
        ``(..., 2)`` world-frame points (m).
    """
    p, pose = _floats(points_body), _floats(pose)
    c, s = np.cos(pose[..., 2]), np.sin(pose[..., 2])
    x = p[..., 0] * c - p[..., 1] * s + pose[..., 0]
    y = p[..., 0] * s + p[..., 1] * c + pose[..., 1]
    return np.stack([x, y], axis=-1)


def world_to_body(points_world: Any, pose: Any) -> np.ndarray:
    """World-frame points to the body frame of ``pose``: ``R(-theta) (q - t)``; inverse of :func:`body_to_world`.

    Args:
        points_world: ``(..., 2)`` world-frame points (m).
        pose: ``(..., 3)`` poses ``[x, y, theta]`` (m, m, rad), broadcast as in :func:`body_to_world`.

    Returns:
        ``(..., 2)`` body-frame points (m).
    """
    q, pose = _floats(points_world), _floats(pose)
    c, s = np.cos(pose[..., 2]), np.sin(pose[..., 2])
    dx, dy = q[..., 0] - pose[..., 0], q[..., 1] - pose[..., 1]
    return np.stack([c * dx + s * dy, -s * dx + c * dy], axis=-1)


def clouds_world(cloud_body: Any, poses: Any) -> np.ndarray:
    """Every point of a body cloud ``(N, 2)`` at every pose ``(M, 3)``: world points ``(M, N, 2)`` (m).

    The same numbers as ``body_to_world(cloud_body[None], poses[:, None])``.
    """
    return body_to_world(_floats(cloud_body)[None], _floats(poses)[:, None])


def yaw_from_quaternion(quaternion: Any, *, assume_unit: bool = False) -> Any:
    """Rotation about ``z`` (rad, in ``[-pi, pi]``) of quaternions ``[x, y, z, w]`` (PyBullet's order).

    ``yaw = atan2(m_10, m_00)`` of the rotation matrix of ``q``, ``m_10 = s (x y + w z)`` and
    ``m_00 = 1 - s (y^2 + z^2)`` with ``s = 2 / |q|^2``: the heading of the body's ``x`` axis projected on the
    table, for any tilt, and the same numbers as PyBullet's ``getMatrixFromQuaternion`` followed by ``atan2``.
    Pass the result through :func:`wrap_angle` for ``(-pi, pi]``. The angle is computed with Python's
    ``math.atan2`` (the C library's), also for arrays, so one quaternion and a batch give the same bits.

    Args:
        quaternion: ``(..., 4)`` quaternions ``[x, y, z, w]``.
        assume_unit: take ``|q| = 1`` (``s = 2``) instead of dividing by ``|q|^2``: a little faster, and
            equal up to rounding for the unit quaternions PyBullet returns.

    Returns:
        A float for one quaternion ``(4,)``, else ``(...)`` yaw angles (float64).
    """
    q = np.asarray(quaternion, dtype=np.float64)
    if q.shape[-1:] != (4,):
        raise ValueError(f"quaternions must have shape (..., 4) [x, y, z, w], got {q.shape}.")
    if q.ndim == 1:
        x, y, z, w = (float(v) for v in q)
        return _yaw(x, y, z, w, assume_unit, math.atan2)
    return _yaw(q[..., 0], q[..., 1], q[..., 2], q[..., 3], assume_unit, _atan2_libm)


_atan2_libm = np.vectorize(math.atan2, otypes=[np.float64])
"""``math.atan2`` element-wise: NumPy's own ``arctan2`` can differ from the C library's in the last bit."""


def _yaw(x: Any, y: Any, z: Any, w: Any, assume_unit: bool, atan2: Any) -> Any:
    # Bullet's btMatrix3x3::setRotation, operation for operation.
    s = 2.0 if assume_unit else 2.0 / (x * x + y * y + z * z + w * w)
    ys, zs = y * s, z * s
    return atan2(x * ys + w * zs, 1.0 - (y * ys + z * zs))


def mean_point_distance(cloud_body: Any, pose_a: Any, pose_b: Any) -> Any:
    """Mean distance (m) between the body points placed at ``pose_a`` and at ``pose_b``: the paper's loss (3).

    For every body point ``p_i``: ``|R(theta_a) p_i + t_a - (R(theta_b) p_i + t_b)|``, averaged over the
    points. Zero for identical poses, invariant to ``theta`` vs ``theta + 2 pi`` and to moving both poses by
    the same rigid motion (so poses may be given in any common frame).

    Args:
        cloud_body: ``(N, 2)`` body-frame points (m), e.g. ``Shape.cloud_body``, or one cloud per pose
            ``(..., N, 2)`` (leading dimensions broadcast with the poses').
        pose_a: ``(..., 3)`` poses ``[x, y, theta]`` (m, m, rad).
        pose_b: ``(..., 3)`` poses in the same frame, broadcastable against ``pose_a`` (e.g. one goal ``(3,)``).

    Returns:
        ``(...)`` mean point distance (m); a float for single poses.
    """
    points, a, b = _floats(cloud_body), _floats(pose_a), _floats(pose_b)
    d_cos = (np.cos(a[..., 2]) - np.cos(b[..., 2]))[..., None]
    d_sin = (np.sin(a[..., 2]) - np.sin(b[..., 2]))[..., None]
    d_x = (a[..., 0] - b[..., 0])[..., None]
    d_y = (a[..., 1] - b[..., 1])[..., None]
    px, py = points[..., 0], points[..., 1]
    diff_x = d_cos * px - d_sin * py + d_x
    diff_y = d_sin * px + d_cos * py + d_y
    distance = np.hypot(diff_x, diff_y).mean(axis=-1)
    return float(distance) if np.ndim(distance) == 0 else distance

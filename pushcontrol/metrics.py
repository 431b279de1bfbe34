"""How far a pose is from a goal pose: the shape-aware point metric of the paper, plus position and angle errors.

The success test of a task is ``pose_distance(shape.cloud_body, state, goal) <= task.tolerance`` (0.05 m in
the paper): the mean distance between the body cloud points placed at the current pose and at the goal pose.
Unlike a plain centre distance it counts the angle, weighted by how far the points are from the centroid.
Every function accepts numpy arrays or torch tensors and returns the same kind.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

__all__ = ["pose_distance", "position_error", "angle_error", "PoseError", "pose_error"]

ArrayT = TypeVar("ArrayT")


def _is_torch(value: Any) -> bool:
    return type(value).__module__.startswith("torch")


def pose_distance(points_body: ArrayT, state: ArrayT, goal: ArrayT) -> ArrayT:
    """Mean distance (m) between ``points_body`` placed at ``state`` and at ``goal``.

    Args:
        points_body: ``(N, 2)`` points in the body frame (m), e.g. ``Shape.cloud_body``.
        state: ``(..., 3)`` poses ``[x, y, theta]`` of the body frame in the world frame (m, m, rad).
        goal: ``(3,)`` goal pose in the world frame, or ``(..., 3)`` broadcastable against ``state``.

    Returns:
        ``(...)`` mean point distance in metres (numpy in, numpy out; torch in, torch out).
    """
    if _is_torch(state) or _is_torch(points_body) or _is_torch(goal):
        import torch

        ref = next(v for v in (state, points_body, goal) if isinstance(v, torch.Tensor))
        xp: Any = torch
        as_array: Callable[[Any], Any] = lambda v: torch.as_tensor(v, dtype=ref.dtype, device=ref.device)  # noqa: E731
        hypot: Any = torch.hypot
    else:
        xp = np
        as_array = lambda v: np.asarray(v, dtype=float)  # noqa: E731
        hypot = np.hypot
    points, x, g = as_array(points_body), as_array(state), as_array(goal)
    # R(a) p - R(b) p + (t_a - t_b), per point; points (N,) broadcast against poses (..., 1).
    c, s = xp.cos(x[..., 2:3]), xp.sin(x[..., 2:3])
    cg, sg = xp.cos(g[..., 2:3]), xp.sin(g[..., 2:3])
    px, py = points[:, 0], points[:, 1]
    dx = (c - cg) * px - (s - sg) * py + (x[..., 0:1] - g[..., 0:1])
    dy = (s - sg) * px + (c - cg) * py + (x[..., 1:2] - g[..., 1:2])
    return hypot(dx, dy).mean(-1)


def position_error(state: ArrayT, goal: ArrayT) -> ArrayT:
    """Distance (m) between the centroid positions of ``state`` ``(..., 3)`` and ``goal`` ``(3,)``."""
    if _is_torch(state) or _is_torch(goal):
        import torch

        diff = torch.as_tensor(state)[..., :2] - torch.as_tensor(goal).to(torch.as_tensor(state))[..., :2]
        return torch.linalg.vector_norm(diff, dim=-1)  # type: ignore[return-value]
    return np.linalg.norm(np.asarray(state, dtype=float)[..., :2] - np.asarray(goal, dtype=float)[..., :2],
                          axis=-1)  # type: ignore[return-value]


def angle_error(state: ArrayT, goal: ArrayT) -> ArrayT:
    """Absolute wrapped heading difference (rad, in ``[0, pi]``) between ``state`` and ``goal``."""
    if _is_torch(state) or _is_torch(goal):
        import torch

        x = torch.as_tensor(state)
        d = x[..., 2] - torch.as_tensor(goal).to(x)[..., 2]
        return torch.atan2(torch.sin(d), torch.cos(d)).abs()  # type: ignore[return-value]
    d = np.asarray(state, dtype=float)[..., 2] - np.asarray(goal, dtype=float)[..., 2]
    return np.abs(np.arctan2(np.sin(d), np.cos(d)))  # type: ignore[return-value]


@dataclass(frozen=True)
class PoseError:
    """Errors of one pose against a goal.

    Attributes:
        distance: mean cloud-point distance (m), the success metric.
        position: centroid distance (m).
        angle: absolute heading difference (rad).
    """

    distance: float
    position: float
    angle: float

    def to_dict(self) -> dict[str, float]:
        """``{"distance": ..., "position": ..., "angle": ...}``."""
        return {"distance": self.distance, "position": self.position, "angle": self.angle}


def pose_error(points_body: Any, state: Any, goal: Any) -> PoseError:
    """All three errors of a single pose ``state`` ``(3,)`` against ``goal`` ``(3,)`` as floats."""
    x = np.asarray(state, dtype=float).reshape(3)
    g = np.asarray(goal, dtype=float).reshape(3)
    return PoseError(
        distance=float(pose_distance(np.asarray(points_body, dtype=float), x, g)),
        position=float(position_error(x, g)),
        angle=float(angle_error(x, g)),
    )

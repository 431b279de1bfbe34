"""How far a pose is from a goal pose: the shape-aware point metric of the paper, plus position and angle errors.

The success test of a task is ``pose_distance(shape.cloud_body, state, goal) <= task.tolerance`` (0.05 m in
the paper): the mean distance between the body cloud points placed at the current pose and at the goal pose.
Unlike a plain centre distance it counts the angle, weighted by how far the points are from the centroid.
Every function accepts numpy arrays or torch tensors and returns the same kind; the maths is the planar
kernel's (:mod:`pushdata.planar` for numpy, its twin :mod:`pushmodels.planar` for torch).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

from pushdata import planar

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

        from pushmodels.planar import mean_point_distance

        ref = next(v for v in (state, points_body, goal) if isinstance(v, torch.Tensor))
        as_tensor = lambda v: torch.as_tensor(v, dtype=ref.dtype, device=ref.device)  # noqa: E731
        return mean_point_distance(as_tensor(points_body), as_tensor(state), as_tensor(goal))  # type: ignore[return-value]
    distance = planar.mean_point_distance(points_body, np.asarray(state, dtype=float), np.asarray(goal, dtype=float))
    return np.float64(distance) if isinstance(distance, float) else distance  # type: ignore[return-value]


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

        from pushmodels.planar import wrap_angle

        x = torch.as_tensor(state)
        return wrap_angle(x[..., 2] - torch.as_tensor(goal).to(x)[..., 2]).abs()  # type: ignore[return-value]
    d = np.asarray(state, dtype=float)[..., 2] - np.asarray(goal, dtype=float)[..., 2]
    return np.abs(planar.wrap_angle(d))  # type: ignore[return-value]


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

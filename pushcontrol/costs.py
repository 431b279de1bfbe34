"""Batched torch costs of a pushing task: goal distance, obstacle penetration and leaving the workspace.

Every function takes ``K`` predicted poses ``state (K, 3)`` = ``[x, y, theta]`` of the body frame in the world
frame (m, m, rad) and returns ``(K,)``. :class:`TaskCost` combines them for a :class:`~pushcontrol.tasks.Task`
and a :class:`~pushdata.shapes.Shape` into the running and terminal costs :class:`~pushcontrol.mppi.MPPI`
expects.

Obstacle overlap is decided exactly, not on sample points. A polygon and a box overlap when an edge of the
polygon crosses or lies in the box, or when the box lies wholly inside the polygon. The first is a
separating-axis test of each polygon edge against each box (axes: the box's two axes and the edge normal);
its *depth* is the smallest overlap along those axes (m), positive exactly when the edge and the box share
interior points. The second is the depth of the box corners inside the polygon, read from the shape's signed
distance field (:class:`~pushcontrol.sdf.ShapeSDF`). The penetration is the sum of both: positive exactly
when the footprints overlap (touching is not overlapping), and growing with the overlap, which guides MPPI
out of it. Only the predicted poses are tested, not the sweep of the object between two poses; keep pushes
short compared with the obstacles.

The hot paths are written as batched ``(K, 2, 3) @ (3, M)`` products of pose matrices with homogeneous
points and as element-wise passes over ``(K, B, V)``, because on a CPU the number of large element-wise
passes is what the planning time is made of.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import torch

from pushcontrol.sdf import ShapeSDF
from pushdata.config import check_config_keys
from pushdata.errors import ConfigError
from pushdata.shapes import Shape
from pushdata.sim.scene import Box, Workspace
from pushdata.tasks import DEFAULT_WORKSPACE, Task
from pushmodels.planar import invert, rotation_matrix, world_to_body

__all__ = [
    "CostWeights",
    "TaskCost",
    "obstacle_corner_points",
    "goal_distance",
    "edges_in_boxes_depth",
    "corners_in_shape_depth",
    "obstacle_penetration",
    "workspace_violation",
]


@dataclass(frozen=True)
class CostWeights:
    """Weights of the terms of :class:`TaskCost` (all ``>= 0``).

    Args:
        goal: per metre of mean cloud-point distance to the goal, at every horizon step.
        terminal_goal: per metre of that distance at the last horizon step (added once).
        collision: added at every step in which the footprint overlaps an obstacle.
        penetration: per metre of penetration depth (see :func:`obstacle_penetration`).
        workspace: per metre the object centre lies outside the workspace box.
        out_of_workspace: added at every step in which the centre is outside the workspace box.
        obstacle_margin: the boxes are inflated by this much (m) on every side for the cost, a safety margin
            for model errors (the penetration is then positive within this distance of a box).
    """

    goal: float = 1.0
    terminal_goal: float = 2.0
    collision: float = 100.0
    penetration: float = 1000.0
    workspace: float = 100.0
    out_of_workspace: float = 10.0
    obstacle_margin: float = 0.0

    def __post_init__(self) -> None:
        for key, value in asdict(self).items():
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                np.isfinite(value) and value >= 0.0
            ):
                raise ConfigError(f"CostWeights.{key}={value!r} must be a finite number >= 0.")

    def to_dict(self) -> dict[str, float]:
        """Plain-JSON dict."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> CostWeights:
        """Inverse of :meth:`to_dict`."""
        check_config_keys(cls, data)
        return cls(**data)


def obstacle_corner_points(obstacles: tuple[Box, ...] | list[Box]) -> np.ndarray:
    """``(4 B, 2)`` world-frame corners of the box obstacles (m)."""
    return np.concatenate([o.corners() for o in obstacles]) if obstacles else np.zeros((0, 2))


# ---------------------------------------------------------------------- batched torch terms
def _homogeneous(points: np.ndarray, like: torch.Tensor, w: float = 1.0) -> torch.Tensor:
    """``(M, 2)`` points -> ``(3, M)`` columns ``[x; y; w]`` (``w = 0`` for direction vectors)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    cols = np.concatenate([pts.T, np.full((1, len(pts)), w)], axis=0)
    return torch.tensor(cols, dtype=like.dtype, device=like.device)


def _affine(angle: torch.Tensor, tx: torch.Tensor, ty: torch.Tensor) -> torch.Tensor:
    """``(...)`` rotation angles (rad) and translations (m) -> ``(..., 2, 3)`` matrices ``[R(angle) | t]``."""
    return torch.cat([rotation_matrix(angle), torch.stack([tx, ty], -1)[..., None]], -1)


def goal_distance(points_h: torch.Tensor, state: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
    """Mean distance (m) between body points placed at ``state`` and at ``goal``: the planner's fast form.

    The same quantity as :func:`pushmodels.planar.mean_point_distance` (equal to rounding; a test checks it),
    written for the MPPI hot path as one batched ``(K, 2, 3) @ (3, N)`` product and a square root: 2x faster
    on a CPU (1.3 against 2.6 ms for K = 3000 and U's 64 points, one thread, 2026-12-15) than the kernel's
    differentiable form (``vector_norm``, whose gradient is 0 at 0), which
    the training loss needs bit for bit. The closed-loop results depend on these exact numbers.

    Args:
        points_h: ``(3, N)`` homogeneous body-frame points (``[x; y; 1]``).
        state: ``(K, 3)`` poses.
        goal: ``(3,)`` goal pose.

    Returns:
        ``(K,)`` mean point distance (m).
    """
    c, s = torch.cos(state[:, 2]) - torch.cos(goal[2]), torch.sin(state[:, 2]) - torch.sin(goal[2])
    rows = torch.stack([torch.stack([c, -s, state[:, 0] - goal[0]], -1),
                        torch.stack([s, c, state[:, 1] - goal[1]], -1)], -2)  # (K, 2, 3)
    diff = rows @ points_h  # (K, 2, N)
    dx, dy = diff[:, 0], diff[:, 1]
    return (dx * dx + dy * dy).sqrt_().mean(dim=1)  # 2x faster than hypot, 100x than vector_norm(dim=1) on CPU


def edges_in_boxes_depth(
    edges_h: torch.Tensor, inv_length: torch.Tensor, state: torch.Tensor, boxes: torch.Tensor
) -> torch.Tensor:
    """Separating-axis overlap (m) of the polygon's edges, placed at ``state``, with box obstacles.

    Args:
        edges_h: ``(3, 2 V)``: the ``V`` polygon vertices ``[x; y; 1]`` followed by the ``V`` edge vectors
            ``[dx; dy; 0]`` (edge ``i`` runs from vertex ``i`` to vertex ``i + 1``), body frame.
        inv_length: ``(V,)`` inverse edge lengths (1/m).
        state: ``(K, 3)`` poses.
        boxes: ``(B, 5)`` rows ``[cx, cy, sx, sy, yaw]`` (m, m, m, m, rad).

    Returns:
        ``(K,)`` sum over edges and boxes of ``max(0, min(o_x, o_y, o_n))``, the overlaps of edge and box
        along the box's x and y axes and the edge normal; positive exactly when some edge shares interior
        points with some box.
    """
    n_vertices = edges_h.shape[1] // 2
    box_pose = boxes[:, (0, 1, 4)]  # (B, 3) [cx, cy, yaw]
    # body -> box frame: R(theta - yaw) p + R(-yaw) (t - c), the body origin t seen from each box
    origin = world_to_body(state[:, None, :2], box_pose[None])  # (K, B, 2)
    to_box = _affine(state[:, None, 2] - box_pose[:, 2], origin[..., 0], origin[..., 1])  # (K, B, 2, 3)
    local = to_box @ edges_h  # (K, B, 2, 2V)
    ax, ay = local[:, :, 0, :n_vertices], local[:, :, 1, :n_vertices]  # edge starts (K, B, V)
    ex, ey = local[:, :, 0, n_vertices:], local[:, :, 1, n_vertices:]  # edge vectors
    hx, hy = boxes[None, :, 2, None] / 2, boxes[None, :, 3, None] / 2  # (1, B, 1)
    bx, by = ax + ex, ay + ey
    over_x = torch.minimum(hx - torch.minimum(ax, bx), torch.maximum(ax, bx) + hx)
    over_y = torch.minimum(hy - torch.minimum(ay, by), torch.maximum(ay, by) + hy)
    # Edge normal (-ey, ex): box radius along it minus the distance of the box centre from the edge line.
    over_n = (hx * ey.abs() + hy * ex.abs() - (ey * ax - ex * ay).abs()) * inv_length
    depth = torch.minimum(torch.minimum(over_x, over_y), over_n)
    return torch.relu(depth).sum(dim=(1, 2))


def corners_in_shape_depth(corners_h: torch.Tensor, state: torch.Tensor, sdf: ShapeSDF) -> torch.Tensor:
    """Summed depth (m) of obstacle corners inside the shape placed at ``state``.

    Args:
        corners_h: ``(3, P)`` homogeneous world-frame corner points (:func:`obstacle_corner_points`).
        state: ``(K, 3)`` poses.
        sdf: signed distance field of the shape polygon (body frame).

    Returns:
        ``(K,)`` sum over corners of their distance inside the shape outline.
    """
    # world -> body: R(-theta) (q - t) = R(-theta) q + t', with [t', -theta] the inverse pose
    world_origin = invert(state)
    to_body = _affine(-state[:, 2], world_origin[:, 0], world_origin[:, 1])
    body = (to_body @ corners_h).transpose(1, 2)  # (K, P, 2)
    return torch.relu(sdf(body)).sum(dim=1)


def obstacle_penetration(
    edges_h: torch.Tensor,
    inv_length: torch.Tensor,
    corners_h: torch.Tensor,
    boxes: torch.Tensor,
    sdf: ShapeSDF,
    state: torch.Tensor,
) -> torch.Tensor:
    """Penetration (m) of the shape at poses ``state`` into box obstacles.

    Args:
        edges_h: ``(3, 2 V)`` polygon vertices and edge vectors, body frame (see :func:`edges_in_boxes_depth`).
        inv_length: ``(V,)`` inverse edge lengths (1/m).
        corners_h: ``(3, 4 B)`` homogeneous box corners, world frame (:func:`obstacle_corner_points`).
        boxes: ``(B, 5)`` rows ``[cx, cy, sx, sy, yaw]``.
        sdf: signed distance field of the shape polygon.
        state: ``(K, 3)`` poses.

    Returns:
        ``(K,)`` edge-box overlaps plus the depth of box corners inside the shape; positive exactly when the
        footprints overlap (the corner term only matters for a box wholly inside the shape).
    """
    return edges_in_boxes_depth(edges_h, inv_length, state, boxes) + corners_in_shape_depth(corners_h, state, sdf)


def workspace_violation(state: torch.Tensor, low: torch.Tensor, high: torch.Tensor) -> torch.Tensor:
    """``(K,)`` distance (m, L1) by which the centres of ``state`` ``(K, 3)`` lie outside the box ``low..high``."""
    xy = state[:, :2]
    return (torch.relu(low - xy) + torch.relu(xy - high)).sum(dim=1)


# ---------------------------------------------------------------------- the combined cost
class TaskCost:
    """Running and terminal cost of pushing ``shape`` through ``task``.

    ``cost(state (K, 3), action (K, A), t) -> (K,)``:
    ``goal * d + collision * [pen > 0] + penetration * pen + workspace * out + out_of_workspace * [out > 0]``
    with ``d`` the mean cloud-point distance to the goal (m), ``pen`` the obstacle penetration (m) and ``out``
    the distance of the centre outside the workspace (m). ``terminal(state) = terminal_goal * d``.

    Args:
        task: start/goal/obstacles.
        shape: the pushed shape (its cloud, polygon).
        weights: term weights.
        device: torch device of the tensors it will be called with.
        dtype: torch dtype of those tensors.
        workspace: the allowed centre region, a :class:`~pushdata.sim.scene.Workspace` (or its ``(low, high)``
            corners, m); the simulator's default workspace by default.
    """

    def __init__(
        self,
        task: Task,
        shape: Shape,
        weights: CostWeights | None = None,
        device: str | torch.device = "cpu",
        dtype: torch.dtype = torch.float32,
        workspace: Workspace | tuple[tuple[float, float], tuple[float, float]] | None = None,
    ) -> None:
        self.task, self.shape = task, shape
        self.weights = weights if weights is not None else CostWeights()
        self.device, self.dtype = torch.device(device), dtype
        region = workspace if isinstance(workspace, Workspace) else (
            DEFAULT_WORKSPACE if workspace is None else Workspace(*workspace))
        low, high = region.low, region.high
        as_tensor = lambda v: torch.tensor(np.asarray(v, dtype=float), dtype=dtype, device=device)  # noqa: E731
        like = as_tensor(0.0)
        self._cloud_h = _homogeneous(shape.cloud_body, like)
        self._goal = as_tensor(task.goal)
        self._low, self._high = as_tensor(low), as_tensor(high)
        polygon = shape.polygon_body
        edges = np.roll(polygon, -1, axis=0) - polygon
        self._edges_h = torch.cat([_homogeneous(polygon, like), _homogeneous(edges, like, w=0.0)], dim=1)
        self._inv_length = as_tensor(1.0 / np.linalg.norm(edges, axis=1))
        margin = self.weights.obstacle_margin
        boxes = tuple(box.inflated(margin) for box in task.obstacles)
        self._boxes = as_tensor([[*o.centre, *o.size, o.yaw] for o in boxes]).reshape(-1, 5)
        self._corners_h = _homogeneous(obstacle_corner_points(boxes), like)
        self._sdf = ShapeSDF(polygon, device=device, dtype=dtype)
        w = self.weights
        self._w_goal, self._w_terminal = w.goal, w.terminal_goal
        self._w_collision, self._w_penetration = w.collision, w.penetration
        self._w_workspace, self._w_out = w.workspace, w.out_of_workspace
        # Decided once: a task without obstacles skips the penetration term entirely.
        self._obstacle_term = self._obstacle_cost if task.obstacles else self._zero

    def goal_distance(self, state: torch.Tensor) -> torch.Tensor:
        """``(K,)`` mean cloud-point distance (m) of ``state`` ``(K, 3)`` to the task goal."""
        return goal_distance(self._cloud_h, state, self._goal)

    def penetration(self, state: torch.Tensor) -> torch.Tensor:
        """``(K,)`` penetration (m) of the shape at ``state`` into the (inflated) obstacles (0 without any)."""
        return obstacle_penetration(self._edges_h, self._inv_length, self._corners_h, self._boxes, self._sdf,
                                    state)

    def workspace_violation(self, state: torch.Tensor) -> torch.Tensor:
        """``(K,)`` distance (m) of the centre outside the workspace."""
        return workspace_violation(state, self._low, self._high)

    def __call__(self, state: torch.Tensor, action: torch.Tensor | None = None, t: int = 0) -> torch.Tensor:
        """Running cost ``(K,)`` of the predicted poses ``state`` ``(K, 3)`` (``action`` and ``t`` unused)."""
        out = self.workspace_violation(state)
        return (self._w_goal * self.goal_distance(state) + self._obstacle_term(state)
                + self._w_workspace * out + self._w_out * (out > 0).to(state.dtype))

    def terminal(self, state: torch.Tensor) -> torch.Tensor:
        """Terminal cost ``(K,)`` of the last predicted poses ``state`` ``(K, 3)``."""
        return self._w_terminal * self.goal_distance(state)

    def _obstacle_cost(self, state: torch.Tensor) -> torch.Tensor:
        pen = self.penetration(state)
        return self._w_collision * (pen > 0).to(state.dtype) + self._w_penetration * pen

    def _zero(self, state: torch.Tensor) -> torch.Tensor:
        return torch.zeros(state.shape[0], dtype=state.dtype, device=state.device)

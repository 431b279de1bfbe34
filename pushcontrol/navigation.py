"""Planner parts that find the way round obstacles, notice when the object is stuck, and skip null pushes.

Three parts, each usable alone, put together by :func:`pushcontrol.run.run_task` from
:class:`NavigationConfig` (``RunConfig.navigation``):

- :class:`PlannerCost`: the task cost (:class:`~pushcontrol.costs.TaskCost`) plus, for a task with obstacles,
  the detour of its cost-to-go field (:mod:`pushcontrol.field`) at every horizon step and at the end (weighed
  like the goal distance it corrects), plus ``short_push_penalty`` for a first push shorter than
  ``min_push_length``, plus ``reach_penalty`` for every planned push whose rod line leaves the arm's reach
  (:data:`pushdata.sim.simulator.REACH_M`, shrunk by ``reach_margin``; the line is estimated from the pose
  *after* the push, where the rod ends at the contact point, and the push's direction and length): the
  simulator would refuse such a push with ``ik_failed``. Without obstacles and without the two penalties it
  *is* the task cost, number for number.
- :class:`NullPushes`: a Gymnasium wrapper that marks a push after which the object moved less than
  ``null_push_distance`` (m) and ``null_push_angle`` (rad): ``info["null_push"] = True`` and
  ``info["outcome"] = "null_push"`` (the run log shows it, :attr:`RunResult.null_pushes
  <pushcontrol.run.RunResult.null_pushes>` counts it). The MPPI policy treats such a push like a refused one:
  it penalises that push point as a first action until the object moves and plans afresh.
- :class:`ProgressRecovery`: a policy wrapper that follows the field's value of the measured pose. When it
  has not fallen by ``min_progress`` (m) over ``stall_steps`` pushes, the object is stuck (pressed against a
  box, or in a dip the short horizon cannot see out of): the planner's goal becomes a **waypoint** on the
  field's own shortest path, ``waypoint_ahead`` (m of cost-to-go) further along, for at most
  ``waypoint_steps`` pushes or until the object is within ``waypoint_reach`` of it; then the task goal again.
  Each switch resets the MPPI plan. :attr:`ProgressRecovery.recoveries` counts the waypoints.

Fields are built once per (task, shape, field settings, workspace) and kept (:func:`task_field`, the last
:data:`_CACHE_SIZE` of them), so a series of runs builds one. If the start is not connected to the goal with
the field's margins (boxes and workspace edge), both are halved (then quartered, then dropped) until it is:
a way that only exists closer to a box than the planner's margin is still a way, just a tight one.
"""

from __future__ import annotations

import dataclasses
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np
import torch

from pushcontrol.costs import TaskCost
from pushcontrol.field import CostToGo, FieldConfig, build_field
from pushdata.config import check_config_keys
from pushdata.errors import ConfigError
from pushdata.planar import mean_point_distance, wrap_angle
from pushdata.shapes import Shape
from pushdata.sim.scene import Workspace
from pushdata.tasks import Task

__all__ = ["NavigationConfig", "PlannerCost", "NullPushes", "ProgressRecovery", "task_field"]

_CACHE_SIZE = 8
_FIELDS: OrderedDict[tuple[Any, ...], CostToGo] = OrderedDict()


@dataclass(frozen=True)
class NavigationConfig:
    """Settings of the field, the recovery and the null-push rules (see the module docstring).

    Args:
        field: the cost-to-go grid for tasks with obstacles; ``None``: no field (the greedy cost of before).
        min_push_length: first pushes shorter than this (m) cost ``short_push_penalty`` extra.
        short_push_penalty: that extra cost (m of goal distance); 0 turns the rule off.
        reach_penalty: extra cost (m of goal distance) of a planned push the arm cannot reach; 0: off.
        reach_margin: the reach annulus is shrunk by this much (m) on both sides for that test.
        null_push_distance: a push that moved the centroid less than this (m) ...
        null_push_angle: ... and turned the object less than this (rad) moved nothing: a null push.
        stall_steps: pushes without ``min_progress`` along the field before a waypoint is set; 0: never.
        min_progress: fall (m) of the field's value that counts as progress.
        waypoint_ahead: how far (m of cost-to-go) along the field's path the waypoint lies.
        waypoint_steps: pushes the planner may spend on one waypoint.
        waypoint_reach: mean cloud-point distance (m) at which a waypoint counts as reached.
    """

    field: FieldConfig | None = dataclasses.field(default_factory=FieldConfig)
    min_push_length: float = 0.005
    short_push_penalty: float = 0.05
    reach_penalty: float = 1.0
    reach_margin: float = 0.01
    null_push_distance: float = 0.001
    null_push_angle: float = 0.005
    stall_steps: int = 3
    min_progress: float = 0.01
    waypoint_ahead: float = 0.15
    waypoint_steps: int = 4
    waypoint_reach: float = 0.03

    def __post_init__(self) -> None:
        for key in ("min_push_length", "short_push_penalty", "reach_penalty", "reach_margin", "null_push_distance",
                    "null_push_angle", "min_progress", "waypoint_ahead", "waypoint_reach"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (np.isfinite(value)
                                                                                      and value >= 0.0):
                raise ConfigError(f"NavigationConfig.{key}={value!r} must be a finite number >= 0.")
        for key in ("stall_steps", "waypoint_steps"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 1000:
                raise ConfigError(f"NavigationConfig.{key}={value!r} must be an integer in [0, 1000].")

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON dict (the field settings nested, or None)."""
        data = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        data["field"] = None if self.field is None else self.field.to_dict()
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> NavigationConfig:
        """Inverse of :meth:`to_dict`."""
        check_config_keys(cls, data)
        kwargs = dict(data)
        if kwargs.get("field") is not None:
            kwargs["field"] = FieldConfig.from_dict(kwargs["field"])
        return cls(**kwargs)


def task_field(task: Task, shape: Shape, config: FieldConfig, workspace: Workspace) -> CostToGo:
    """The (cached) cost-to-go of ``task`` for ``shape``; the margin shrinks until the start is connected.

    Returns the field with the largest of the margins (``config.margin`` and ``config.workspace_margin``
    together) times 1, 1/2, 1/4 and 0 that connects the start to the goal (the last one tried if none does:
    :meth:`CostToGo.reachable` then says so).
    """
    key = (task.goal, task.start, task.obstacles, shape.name, shape.polygon_body.tobytes(), config,
           workspace.low, workspace.high)
    cached = _FIELDS.get(key)
    if cached is not None:
        _FIELDS.move_to_end(key)
        return cached
    built = None
    for scale in (1.0, 0.5, 0.25, 0.0):
        tried = dataclasses.replace(config, margin=config.margin * scale,
                                    workspace_margin=config.workspace_margin * scale)
        built = build_field(task, shape, tried, workspace=workspace)
        if built.reachable(task.start):
            break
    assert built is not None  # margins is never empty
    _FIELDS[key] = built
    while len(_FIELDS) > _CACHE_SIZE:
        _FIELDS.popitem(last=False)
    return built


class PlannerCost:
    """The planner's running and terminal cost: the task cost, the field's detour, the short-push penalty.

    Args:
        cost: the task cost.
        field: the task's cost-to-go (``None`` for a task without obstacles).
        min_push_length: first pushes shorter than this (m) cost ``short_push_penalty`` extra.
        short_push_penalty: that extra cost (goal-distance metres); 0 for none.
        workspace: the workspace of ``cost`` (the waypoint's cost keeps the centre in it too).
        reach: ``(inner, outer)`` radii (m) from the arm's base axis between which the rod line must lie;
            ``None``: no reach test.
        reach_penalty: extra cost of a planned push outside ``reach``.
        standoff: how far (m) before the contact point the rod starts (``SimConfig.standoff`` plus the rod
            radius, roughly).
    """

    def __init__(self, cost: TaskCost, field: CostToGo | None = None, *, min_push_length: float = 0.0,
                 short_push_penalty: float = 0.0, workspace: Workspace | None = None,
                 reach: tuple[float, float] | None = None, reach_penalty: float = 0.0,
                 standoff: float = 0.015) -> None:
        self.base, self.field = cost, field
        self.dtype, self.device = cost.dtype, cost.device
        self._w_goal, self._w_terminal = cost.weights.goal, cost.weights.terminal_goal
        self._min_length, self._short = float(min_push_length), float(short_push_penalty)
        self._penalise_short = self._short > 0.0 and self._min_length > 0.0
        self._workspace = workspace
        self._reach = None
        if reach is not None and reach_penalty > 0.0:
            as_tensor = lambda v: torch.tensor(np.asarray(v, dtype=float), dtype=cost.dtype,  # noqa: E731
                                               device=cost.device)
            normals = cost.shape.perimeter_normals_body
            self._points = as_tensor(cost.shape.perimeter_points_body)  # (P, 2)
            self._psi = as_tensor(np.arctan2(normals[:, 1], normals[:, 0]))  # (P,)
            self._reach = (float(reach[0]) ** 2, float(reach[1]) ** 2)
            self._reach_penalty, self._standoff = float(reach_penalty), float(standoff)
        self._waypoint: TaskCost | None = None
        self.waypoint: np.ndarray | None = None
        """The recovery waypoint the cost leads to now (``None``: the task goal)."""

    def set_waypoint(self, pose: Any | None) -> None:
        """Lead to ``pose`` ``(3,)`` instead of the goal (straight-line goal distance), or back with ``None``."""
        if pose is None:
            self._waypoint, self.waypoint = None, None
            return
        target = np.asarray(pose, dtype=float).reshape(3)
        base = self.base
        task = dataclasses.replace(base.task, goal=(float(target[0]), float(target[1]), float(wrap_angle(target[2]))))
        self._waypoint = TaskCost(task, base.shape, base.weights, device=base.device, dtype=base.dtype,
                                  workspace=self._workspace)
        self.waypoint = target

    def __call__(self, state: torch.Tensor, action: torch.Tensor, t: int) -> torch.Tensor:
        """Running cost ``(K,)`` of the poses ``state`` ``(K, 3)`` reached by ``action`` ``(K, 3)`` at step ``t``."""
        if self._waypoint is not None:
            total = self._waypoint(state, action, t)
        else:
            total = self.base(state, action, t)
            if self.field is not None:
                total = total + self._w_goal * self.field.detour_torch(state)
        if t == 0 and self._penalise_short:
            total = total + self._short * (action[:, 2] < self._min_length).to(total.dtype)
        if self._reach is not None:
            total = total + self._reach_penalty * self.out_of_reach(state, action).to(total.dtype)
        return total

    def out_of_reach(self, state: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """``(K,)`` bool: the push ``action`` ``(K, 3)`` that ended at ``state`` ``(K, 3)`` left the arm's reach.

        The rod ends at the contact point of the pose after the push and started ``l + standoff`` before it
        along the push direction (eq. (1)-(2) of the paper); both ends must lie in the reach annulus.
        """
        if self._reach is None:
            return torch.zeros(state.shape[0], dtype=torch.bool, device=state.device)
        index = action[:, 0].long()
        point, phi_b = self._points[index], self._psi[index] + action[:, 1]  # (K, 2), (K,)
        cos, sin = torch.cos(state[:, 2]), torch.sin(state[:, 2])
        end_x = state[:, 0] + cos * point[:, 0] - sin * point[:, 1]
        end_y = state[:, 1] + sin * point[:, 0] + cos * point[:, 1]
        # push direction -(cos phi_B, sin phi_B) in the body frame, turned into the world frame
        dx, dy = -torch.cos(phi_b), -torch.sin(phi_b)
        back = action[:, 2] + self._standoff
        start_x = end_x - back * (cos * dx - sin * dy)
        start_y = end_y - back * (sin * dx + cos * dy)
        inner, outer = self._reach
        ends = torch.stack([end_x * end_x + end_y * end_y, start_x * start_x + start_y * start_y], dim=-1)
        return ((ends < inner) | (ends > outer)).any(dim=-1)

    def terminal(self, state: torch.Tensor) -> torch.Tensor:
        """Terminal cost ``(K,)`` of the last predicted poses ``state`` ``(K, 3)``."""
        if self._waypoint is not None:
            return self._waypoint.terminal(state)
        total = self.base.terminal(state)
        if self.field is not None:
            total = total + self._w_terminal * self.field.detour_torch(state)
        return total


class NullPushes(gymnasium.Wrapper[np.ndarray, Any, np.ndarray, Any]):
    """Marks pushes that moved nothing: ``info["null_push"]`` and ``info["outcome"] = "null_push"``.

    A push counts as null when it was executed (outcome ``"pushed"``) and the object's centroid moved less
    than ``distance`` (m) and its heading less than ``angle`` (rad). The episode goes on.
    """

    def __init__(self, env: gymnasium.Env[np.ndarray, Any], *, distance: float = 0.001,
                 angle: float = 0.005) -> None:
        super().__init__(env)
        self.distance, self.angle = float(distance), float(angle)
        self._last: np.ndarray | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        observation, info = self.env.reset(seed=seed, options=options)
        self._last = np.asarray(info["state"], dtype=float).copy()
        info["null_push"] = False
        return observation, info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        observation, reward, terminated, truncated, info = self.env.step(action)
        state = np.asarray(info["state"], dtype=float)
        null = False
        if info["outcome"] == "pushed" and self._last is not None:
            moved = float(np.hypot(*(state[:2] - self._last[:2])))
            turned = abs(float(wrap_angle(state[2] - self._last[2])))
            null = moved < self.distance and turned < self.angle
        if null:
            info["outcome"] = "null_push"
        info["null_push"] = null
        self._last = state.copy()
        return observation, float(reward), bool(terminated), bool(truncated), info


class ProgressRecovery:
    """A policy wrapper: a waypoint from the field's path when the object makes no progress (module docstring).

    Args:
        policy: the MPPI policy (its ``controller`` is reset at every switch).
        cost: the :class:`PlannerCost` the policy plans with.
        field: the task's cost-to-go.
        shape: the pushed shape (waypoint distances use its cloud).
        config: the thresholds.
    """

    def __init__(self, policy: Any, cost: PlannerCost, field: CostToGo, shape: Shape,
                 config: NavigationConfig) -> None:
        self.policy, self.cost, self.field, self.config = policy, cost, field, config
        self._cloud = shape.cloud_body
        self._history: list[float] = []
        self._left = 0
        self.recoveries = 0
        """Waypoints set so far."""

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> Any:
        """The wrapped policy's action, after updating the progress record (and the waypoint)."""
        state = np.asarray(info.get("state", observation[:3]), dtype=float)
        value = self.field.value(state)
        config = self.config
        if self.cost.waypoint is not None:
            self._left -= 1
            reached = float(mean_point_distance(self._cloud, state, self.cost.waypoint)) <= config.waypoint_reach
            if reached or self._left <= 0:
                self.cost.set_waypoint(None)
                self.policy.controller.reset()
                self._history = [value]
        else:
            self._history.append(value)
            window = config.stall_steps
            if window and len(self._history) > window and \
                    min(self._history[-window:]) > self._history[-window - 1] - config.min_progress:
                self.cost.set_waypoint(self.field.waypoint(state, config.waypoint_ahead))
                self.policy.controller.reset()
                self._left = config.waypoint_steps
                self.recoveries += 1
                self._history = []
        return self.policy.act(observation, info)

"""Planner parts that find the way round obstacles, notice when the object is stuck, and skip null pushes.

Three parts, each usable alone, put together by :func:`pushcontrol.run.run_task` from
:class:`NavigationConfig` (``RunConfig.navigation``):

- :class:`PlannerCost`: the task cost (:class:`~pushcontrol.costs.TaskCost`) plus, for a task with obstacles,
  the detour of its cost-to-go field (:mod:`pushcontrol.field`) at every horizon step and at the end (weighed
  like the goal distance it corrects), plus ``short_push_penalty`` for a first push shorter than
  ``min_push_length``. Without obstacles and without the penalty it *is* the task cost, number for number.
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
the field's margin, the margin is halved (then 1 cm, then none) until it is: a way that only exists closer to
a box than the planner's margin is still a way, just a tight one.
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
    null_push_distance: float = 0.001
    null_push_angle: float = 0.005
    stall_steps: int = 3
    min_progress: float = 0.01
    waypoint_ahead: float = 0.15
    waypoint_steps: int = 4
    waypoint_reach: float = 0.03

    def __post_init__(self) -> None:
        for key in ("min_push_length", "short_push_penalty", "null_push_distance", "null_push_angle",
                    "min_progress", "waypoint_ahead", "waypoint_reach"):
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

    Returns the field at the largest margin of ``config.margin``, half of it, 1 cm and 0 that connects the
    start to the goal (the last one tried if none does: :meth:`CostToGo.reachable` then says so).
    """
    key = (task.goal, task.start, task.obstacles, shape.name, shape.polygon_body.tobytes(), config,
           workspace.low, workspace.high)
    cached = _FIELDS.get(key)
    if cached is not None:
        _FIELDS.move_to_end(key)
        return cached
    margins = sorted({config.margin, config.margin / 2, min(config.margin, 0.01), 0.0}, reverse=True)
    built = None
    for margin in margins:
        built = build_field(task, shape, dataclasses.replace(config, margin=margin), workspace=workspace)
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
    """

    def __init__(self, cost: TaskCost, field: CostToGo | None = None, *, min_push_length: float = 0.0,
                 short_push_penalty: float = 0.0, workspace: Workspace | None = None) -> None:
        self.base, self.field = cost, field
        self.dtype, self.device = cost.dtype, cost.device
        self._w_goal, self._w_terminal = cost.weights.goal, cost.weights.terminal_goal
        self._min_length, self._short = float(min_push_length), float(short_push_penalty)
        self._penalise_short = self._short > 0.0 and self._min_length > 0.0
        self._workspace = workspace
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
        return total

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

"""The closed loop: plan a push with MPPI from the measured state, execute it in PyBullet, measure, repeat.

:func:`run_task` places the object at the task's start pose, then until success or the step budget:

1. if the measured pose is within ``task.tolerance`` of the goal (mean cloud-point distance), stop: success;
2. plan with :class:`~pushcontrol.mppi.MPPI` over the dynamics model and the task cost
   (:class:`~pushcontrol.costs.TaskCost`) from the measured state; take the first action;
3. execute it with :meth:`pushdata.sim.PushSim.push` and read the new state.

One step is one push attempt; the paper's tables count these. Pushes the simulator refuses without moving
the object (``ik_failed``, ``approach_collision``) use up a step, and the plan is reset so that the next one
explores afresh. Pushes that lose the object (``off_table``, ``out_of_workspace``, ``tipped``) end the run.

Obstacles are *virtual*: the simulator has no obstacle bodies, so after every push the measured footprint is
tested against the task's boxes (exactly, :meth:`TaskCost.penetration`); an overlap ends the run with reason
``"collision"`` (or is counted and ignored with ``RunConfig.stop_on_collision=False``). The rod and the arm
are not tested against them. The planner's cost inflates the boxes by ``CostWeights.obstacle_margin``
(2 cm by default here) so that model errors do not carry the object into them.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import torch

from pushcontrol.action_space import push_action_space
from pushcontrol.costs import CostWeights, TaskCost
from pushcontrol.errors import TaskError
from pushcontrol.metrics import PoseError, pose_distance, pose_error
from pushcontrol.mppi import MPPI, MPPIConfig
from pushcontrol.tasks import Task
from pushdata.config import ActionBounds
from pushdata.errors import ConfigError, SimulationError

__all__ = ["RunConfig", "RunResult", "run_task", "default_mppi_config", "RUN_REASONS"]

RUN_REASONS = ("success", "budget", "collision", "off_table", "out_of_workspace", "tipped")
"""Values of :attr:`RunResult.reason`."""
_RETRY_REASONS = ("ik_failed", "approach_collision")  # the simulator refused the push; the state is unchanged


def default_mppi_config(**changes: Any) -> MPPIConfig:
    """MPPI settings for ``u = [p, phi, l]``: K=1000, T=10, sigma (4 indices, 0.3 rad, 0.02 m), lambda 0.05."""
    options: dict[str, Any] = dict(noise_sigma=(4.0, 0.3, 0.02), num_samples=1000, horizon=10, lambda_=0.05,
                                   discrete_strategy="categorical")
    options.update(changes)
    return MPPIConfig(**options)


@dataclass(frozen=True)
class RunConfig:
    """Settings of :func:`run_task`.

    Args:
        mppi: controller settings (``noise_sigma`` per ``[p, phi, l]``); its ``device`` must be the model's.
        weights: cost weights; by default with a 2 cm safety margin around obstacles.
        max_phi: largest ``|phi|`` (rad) the planner may choose; ``None``: the simulator's bound.
        max_push_length: longest push (m) the planner may choose; ``None``: the simulator's bound. Short
            pushes keep the object away from obstacles between two measured poses.
        stop_on_collision: end the run when the measured footprint overlaps an obstacle.
    """

    mppi: MPPIConfig = field(default_factory=default_mppi_config)
    weights: CostWeights = field(default_factory=lambda: CostWeights(obstacle_margin=0.02))
    max_phi: float | None = math.pi / 3
    max_push_length: float | None = 0.05
    stop_on_collision: bool = True

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON dict (nested configs as dicts)."""
        return {"mppi": self.mppi.to_dict(), "weights": self.weights.to_dict(), "max_phi": self.max_phi,
                "max_push_length": self.max_push_length, "stop_on_collision": self.stop_on_collision}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RunConfig:
        """Inverse of :meth:`to_dict`."""
        unknown = set(data) - set(cls.__dataclass_fields__)
        if unknown:
            raise ConfigError(f"RunConfig: unknown keys {sorted(unknown)}; valid: {sorted(cls.__dataclass_fields__)}.")
        kwargs = dict(data)
        if "mppi" in kwargs:
            kwargs["mppi"] = MPPIConfig.from_dict(kwargs["mppi"])
        if "weights" in kwargs:
            kwargs["weights"] = CostWeights.from_dict(kwargs["weights"])
        return cls(**kwargs)


@dataclass(frozen=True)
class RunResult:
    """What happened in one closed-loop run.

    Attributes:
        task: task name. shape: shape name.
        success: the goal was reached within the tolerance and the budget.
        reason: one of :data:`RUN_REASONS`.
        steps: push attempts made (the paper's "steps taken").
        states: ``(n + 1, 3)`` measured poses, the start first (m, m, rad).
        actions: ``(n, 3)`` actions ``[p, phi, l]`` attempted (float64, ``p`` integer-valued).
        distances: ``(n + 1,)`` mean cloud-point distance to the goal after each attempt (m).
        refused: attempts the simulator refused without moving the object (``ik_failed``, ...).
        collisions: measured poses that overlapped an obstacle.
        final_error: distance / position / angle errors of the last pose.
        planning_seconds: wall time spent in MPPI. sim_seconds: wall time spent in the simulator.
    """

    task: str
    shape: str
    success: bool
    reason: str
    steps: int
    states: np.ndarray
    actions: np.ndarray
    distances: np.ndarray
    refused: int
    collisions: int
    final_error: PoseError
    planning_seconds: float
    sim_seconds: float

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON dict (arrays as nested lists)."""
        data = asdict(self)
        data.update(states=self.states.tolist(), actions=self.actions.tolist(), distances=self.distances.tolist(),
                    final_error=self.final_error.to_dict())
        return data


def run_task(
    task: Task,
    model: Callable[[torch.Tensor, torch.Tensor], torch.Tensor],
    sim: Any,
    config: RunConfig | None = None,
) -> RunResult:
    """Push ``sim.shape`` from ``task.start`` to ``task.goal`` with MPPI over ``model`` (see the module docstring).

    Args:
        task: the task (start, goal, obstacles, budget, tolerance).
        model: dynamics ``(state (K, 3), action (K, 3)) -> next_state (K, 3)``, e.g. a
            :class:`pushmodels.DynamicsModel` (put it in eval mode) or
            :class:`~pushcontrol.analytic.KinematicPushModel`; on ``config.mppi.device``.
        sim: a :class:`pushdata.sim.PushSim` for the shape the model was built for.
        config: controller and loop settings.

    Returns:
        The :class:`RunResult`.

    Raises:
        TaskError: the shape overlaps an obstacle at the start or goal, or the model is for another shape.
    """
    config = config if config is not None else RunConfig()
    shape = sim.shape
    model_shape = getattr(model, "shape", None)
    if model_shape is not None and not model_shape.same_geometry(shape):
        raise TaskError(f"the model was built for shape {model_shape.name!r}, the simulator pushes {shape.name!r}.")
    task.check_shape(shape)
    sim_bounds: ActionBounds = sim.action_bounds
    bounds = ActionBounds(
        max_phi=min(sim_bounds.max_phi, config.max_phi if config.max_phi is not None else math.inf),
        max_push_length=min(sim_bounds.max_push_length,
                            config.max_push_length if config.max_push_length is not None else math.inf),
        min_push_length=sim_bounds.min_push_length,
    )
    space = push_action_space(shape, bounds)
    workspace = (tuple(sim.config.workspace_low), tuple(sim.config.workspace_high))
    cost = TaskCost(task, shape, config.weights, device=config.mppi.device,
                    dtype=torch.float64 if config.mppi.dtype == "float64" else torch.float32, workspace=workspace)
    controller = MPPI(model, cost, space, config.mppi, terminal_cost=cost.terminal)
    exact = TaskCost(task, shape, CostWeights(), dtype=torch.float64)  # true boxes, for the collision test
    goal = np.asarray(task.goal)

    state, _ = sim.reset(options={"state": list(task.start)})
    states: list[np.ndarray] = [np.asarray(state, dtype=float)]
    actions: list[np.ndarray] = []
    refused = collisions = 0
    planning = simulating = 0.0
    reason = "budget"
    for _ in range(task.max_steps + 1):
        if float(pose_distance(shape.cloud_body, states[-1], goal)) <= task.tolerance:
            reason = "success"
            break
        if len(actions) == task.max_steps:
            break
        start = time.perf_counter()
        action = space.clip(controller.command(torch.as_tensor(states[-1])).cpu().numpy())
        planning += time.perf_counter() - start
        actions.append(action)
        start = time.perf_counter()
        try:
            state = sim.push(action).state_after
        except SimulationError as exc:
            simulating += time.perf_counter() - start
            if exc.reason in _RETRY_REASONS:
                refused += 1
                controller.reset()
                states.append(states[-1].copy())
                continue
            reason = exc.reason if exc.reason in RUN_REASONS else "out_of_workspace"
            states.append(np.asarray(sim.get_state(), dtype=float))
            break
        simulating += time.perf_counter() - start
        states.append(np.asarray(state, dtype=float))
        if task.obstacles and float(exact.penetration(torch.as_tensor(states[-1])[None])) > 0:
            collisions += 1
            if config.stop_on_collision:
                reason = "collision"
                break
    states_array = np.array(states)
    return RunResult(
        task=task.name,
        shape=shape.name,
        success=reason == "success",
        reason=reason,
        steps=len(actions),
        states=states_array,
        actions=np.array(actions).reshape(-1, 3),
        distances=np.asarray(pose_distance(shape.cloud_body, states_array, goal)),
        refused=refused,
        collisions=collisions,
        final_error=pose_error(shape.cloud_body, states_array[-1], goal),
        planning_seconds=planning,
        sim_seconds=simulating,
    )


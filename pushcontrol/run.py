"""The closed loop: plan a push with MPPI from the measured state, execute it in PyBullet, measure, repeat.

:func:`run_task` places the object at the task's start pose, then until success or the step budget:

1. if the measured pose is within ``task.tolerance`` of the goal (mean cloud-point distance), stop: success;
2. plan with :class:`~pushcontrol.mppi.MPPI` over the dynamics model and the task cost
   (:class:`~pushcontrol.costs.TaskCost`) from the measured state; take the first action;
3. execute it with :meth:`pushdata.sim.PushSim.push` and read the new state.

One step is one push attempt; the paper's tables count these. Pushes the simulator refuses without moving
the object (``ik_failed``, ``approach_collision``, ``obstacle_collision``: the rod's path would hit a box) use
up a step; the plan is reset so that the next one explores afresh, and until the object moves again the
refused push point ``p`` costs ``RunConfig.refusal_penalty`` extra as a first action (refusals are geometric:
the same pose and point would most likely be refused again). Pushes that lose the object (``off_table``,
``out_of_workspace``, ``tipped``) end the run.

**Obstacles** are physical by default (``RunConfig.physical_obstacles``): :func:`run_task` replaces the
simulator's obstacles by the task's boxes (:meth:`PushSim.add_obstacle`, ``RunConfig.obstacle_height`` tall),
so the object really collides with them and the rod may not touch them. On top of that, after every push the
measured footprint is tested against the task's boxes (exactly, :meth:`TaskCost.penetration`): a footprint
within :data:`CONTACT_TOLERANCE` of a box, i.e. touching it, ends the run with reason ``"collision"`` (or is
counted and ignored with ``RunConfig.stop_on_collision=False``): touching the obstacle fails the task. The
planner's cost inflates the boxes by ``CostWeights.obstacle_margin`` (4 cm by default here) so that model
errors do not carry the object into them (the 95th percentile of the zoo baseline models' centroid error on
held-out pushes longer than 8 cm is 2.4-3.3 cm; the deep models' 1.1-1.9 cm). Without
physical obstacles (``physical_obstacles=False``) the boxes are virtual: only this footprint test sees them.

**Runs of a series** (:func:`run_series`): run ``i`` uses the MPPI seed :func:`run_seed` ``(seed, i)``; with
``RunConfig.start_noise`` it also starts from the task's start pose perturbed by Gaussian noise drawn from
that seed. The simulator is deterministic, so without start noise the runs differ only by MPPI's sampling.
"""

from __future__ import annotations

import dataclasses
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
from pushdata.config import check_config_keys
from pushdata.errors import ConfigError, SimulationError
from pushdata.sim.config import ActionBounds

__all__ = ["RunConfig", "RunResult", "StepEvent", "run_task", "run_series", "run_seed", "default_mppi_config",
           "RUN_REASONS", "CONTACT_TOLERANCE"]

RUN_REASONS = ("success", "budget", "collision", "off_table", "out_of_workspace", "tipped")
"""Values of :attr:`RunResult.reason`."""
_RETRY_REASONS = ("ik_failed", "approach_collision", "obstacle_collision")  # refused; the state is unchanged
CONTACT_TOLERANCE = 1e-3
"""A measured footprint closer than this (m) to an obstacle touches it: a collision."""
_START_TRIES = 100  # perturbed start poses drawn before giving up on one clear of the obstacles


def default_mppi_config(**changes: Any) -> MPPIConfig:
    """MPPI settings for ``u = [p, phi, l]``: K=3000, T=4, sigma (4 indices, 0.3 rad, 0.05 m), lambda 0.01.

    One setting for every task, shape and model, picked by hand-run sweeps on the paper's grid (all tasks x
    shapes x both zoo models, seeds apart from the benchmark's; the sweeps are not committed). The reasoning:
    a short horizon makes each sample's cost reflect its *first* push (over long horizons the random later
    pushes weigh in; T=10 was better on some cells, e.g. obstacle-L, and worse on others); sigma_l = 0.05 m
    lets the first plan reach the 0.1 m pushes from the middle of the range; a
    low temperature concentrates the weights on the best samples. The categorical point strategy beats
    rounding on the obstacle task (rounding averages indices across the shape's corners).
    """
    options: dict[str, Any] = dict(noise_sigma=(4.0, 0.3, 0.05), num_samples=3000, horizon=4, lambda_=0.01,
                                   discrete_strategy="categorical")
    options.update(changes)
    return MPPIConfig(**options)


@dataclass(frozen=True)
class RunConfig:
    """Settings of :func:`run_task`.

    Args:
        mppi: controller settings (``noise_sigma`` per ``[p, phi, l]``); its ``device`` must be the model's.
        weights: cost weights; by default with a 4 cm safety margin around obstacles.
        max_phi: largest ``|phi|`` (rad) the planner may choose; ``None``: the simulator's bound.
        max_push_length: longest push (m) the planner may choose; ``None``: the simulator's bound (0.1 m,
            also the range the zoo models were trained on).
        stop_on_collision: end the run when the measured footprint overlaps an obstacle.
        physical_obstacles: put the task's boxes into the simulator (else they are only virtual).
        obstacle_height: height (m) of those boxes.
        start_noise: ``(position_std (m), angle_std (rad))`` of a Gaussian perturbation of the start pose,
            drawn from a generator seeded with ``mppi.seed``; ``(0, 0)`` starts exactly at ``task.start``.
        refusal_penalty: cost added to a first action at a push point the simulator refused from the
            current pose (cost units: metres of goal distance).
    """

    mppi: MPPIConfig = field(default_factory=default_mppi_config)
    weights: CostWeights = field(default_factory=lambda: CostWeights(obstacle_margin=0.04))
    max_phi: float | None = math.pi / 3
    max_push_length: float | None = None
    stop_on_collision: bool = True
    physical_obstacles: bool = True
    obstacle_height: float = 0.05
    start_noise: tuple[float, float] = (0.0, 0.0)
    refusal_penalty: float = 10.0

    def __post_init__(self) -> None:
        noise = tuple(float(v) for v in np.asarray(self.start_noise, dtype=float).reshape(-1))
        if len(noise) != 2 or not all(math.isfinite(v) and v >= 0.0 for v in noise):
            raise ConfigError(f"RunConfig.start_noise={self.start_noise!r} must be two numbers >= 0 "
                              "(position std in m, angle std in rad).")
        object.__setattr__(self, "start_noise", noise)
        if not (math.isfinite(self.obstacle_height) and self.obstacle_height > 0.0):
            raise ConfigError(f"RunConfig.obstacle_height={self.obstacle_height!r} must be a positive height in m.")
        if not (math.isfinite(self.refusal_penalty) and self.refusal_penalty >= 0.0):
            raise ConfigError(f"RunConfig.refusal_penalty={self.refusal_penalty!r} must be a finite number >= 0.")

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON dict (nested configs as dicts)."""
        return {"mppi": self.mppi.to_dict(), "weights": self.weights.to_dict(), "max_phi": self.max_phi,
                "max_push_length": self.max_push_length, "stop_on_collision": self.stop_on_collision,
                "physical_obstacles": self.physical_obstacles, "obstacle_height": self.obstacle_height,
                "start_noise": list(self.start_noise), "refusal_penalty": self.refusal_penalty}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RunConfig:
        """Inverse of :meth:`to_dict`."""
        check_config_keys(cls, data)
        kwargs = dict(data)
        if "mppi" in kwargs:
            kwargs["mppi"] = MPPIConfig.from_dict(kwargs["mppi"])
        if "weights" in kwargs:
            kwargs["weights"] = CostWeights.from_dict(kwargs["weights"])
        if "start_noise" in kwargs:
            kwargs["start_noise"] = tuple(kwargs["start_noise"])
        return cls(**kwargs)


@dataclass(frozen=True)
class StepEvent:
    """What :func:`run_task` passes to its ``callback``: once at the start (``step = 0``) and after every push.

    Attributes:
        step: pushes attempted so far.
        state: ``(3,)`` measured pose now (m, m, rad).
        distance: mean cloud-point distance to the goal (m).
        action: ``(3,)`` the push just attempted (``None`` at step 0).
        planning_seconds: wall time MPPI took to plan that push (0 at step 0).
        outcome: ``"start"``, ``"pushed"``, a refusal reason (``"ik_failed"``, ...), or the reason that ended
            the run (``"success"``, ``"collision"``, ``"off_table"``, ...).
    """

    step: int
    state: np.ndarray
    distance: float
    action: np.ndarray | None
    planning_seconds: float
    outcome: str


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
        seed: the MPPI seed of the run.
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
    seed: int = 0

    @property
    def mean_planning_ms(self) -> float:
        """Mean MPPI wall time per step (ms); NaN for a run without steps."""
        return 1e3 * self.planning_seconds / self.steps if self.steps else math.nan

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON dict (arrays as nested lists)."""
        data = asdict(self)
        data.update(states=self.states.tolist(), actions=self.actions.tolist(), distances=self.distances.tolist(),
                    final_error=self.final_error.to_dict())
        return data


def run_seed(seed: int, index: int) -> int:
    """The seed of run ``index`` of a series started with ``seed`` (independent streams per run)."""
    return int(np.random.SeedSequence([int(seed), int(index)]).generate_state(1, dtype=np.uint32)[0])


def run_task(
    task: Task,
    model: Callable[[torch.Tensor, torch.Tensor], torch.Tensor],
    sim: Any,
    config: RunConfig | None = None,
    *,
    callback: Callable[[StepEvent], None] | None = None,
) -> RunResult:
    """Push ``sim.shape`` from ``task.start`` to ``task.goal`` with MPPI over ``model`` (see the module docstring).

    Args:
        task: the task (start, goal, obstacles, budget, tolerance).
        model: dynamics ``(state (K, 3), action (K, 3)) -> next_state (K, 3)``, e.g. a
            :class:`pushmodels.DynamicsModel` (put it in eval mode) or
            :class:`~pushcontrol.analytic.KinematicPushModel`; on ``config.mppi.device``.
        sim: a :class:`pushdata.sim.PushSim` for the shape the model was built for. Its obstacles are
            replaced by the task's (removed when ``config.physical_obstacles`` is off).
        config: controller and loop settings.
        callback: called with a :class:`StepEvent` at the start and after every push (progress, rendering).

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
    refusals = _RefusalPenalty(cost, config.refusal_penalty)
    controller = MPPI(model, refusals, space, config.mppi, terminal_cost=cost.terminal)
    # the true boxes grown by the contact tolerance: a footprint touching a box counts as a collision
    exact = TaskCost(task, shape, CostWeights(obstacle_margin=CONTACT_TOLERANCE), dtype=torch.float64)
    goal = np.asarray(task.goal)
    notify: Callable[[StepEvent], None] = callback if callback is not None else _ignore

    start = _start_pose(task, shape, workspace, config)
    sim.clear_obstacles()
    state, _ = sim.reset(options={"state": list(start)})
    if config.physical_obstacles:
        for obstacle in task.obstacles:
            sim.add_obstacle(obstacle.centre, obstacle.size, obstacle.yaw, height=config.obstacle_height)
    states: list[np.ndarray] = [np.asarray(state, dtype=float)]
    actions: list[np.ndarray] = []
    refused = collisions = 0
    planning = simulating = 0.0
    reason = "budget"
    distance = float(pose_distance(shape.cloud_body, states[-1], goal))
    notify(StepEvent(0, states[-1].copy(), distance, None, 0.0, "start"))
    for _ in range(task.max_steps + 1):
        if distance <= task.tolerance:
            reason = "success"
            break
        if len(actions) == task.max_steps:
            break
        started = time.perf_counter()
        action = space.clip(controller.command(torch.as_tensor(states[-1])).cpu().numpy())
        plan_seconds = time.perf_counter() - started
        planning += plan_seconds
        actions.append(action)
        started = time.perf_counter()
        outcome = "pushed"
        try:
            state = sim.push(action).state_after
        except SimulationError as exc:
            if exc.reason not in _RETRY_REASONS:
                simulating += time.perf_counter() - started
                reason = exc.reason if exc.reason in RUN_REASONS else "out_of_workspace"
                states.append(np.asarray(sim.get_state(), dtype=float))
                notify(_event(len(actions), states[-1], shape, goal, action, plan_seconds, reason))
                break
            refused += 1
            refusals.add(int(action[0]))
            controller.reset()
            state, outcome = states[-1].copy(), exc.reason
        else:
            refusals.clear()
        simulating += time.perf_counter() - started
        states.append(np.asarray(state, dtype=float))
        distance = float(pose_distance(shape.cloud_body, states[-1], goal))
        if task.obstacles and float(exact.penetration(torch.as_tensor(states[-1])[None])) > 0:
            collisions += 1
            if config.stop_on_collision:
                reason = "collision"
                notify(_event(len(actions), states[-1], shape, goal, action, plan_seconds, reason))
                break
        if distance <= task.tolerance:
            outcome = "success"
        notify(StepEvent(len(actions), states[-1].copy(), distance, action.copy(), plan_seconds, outcome))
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
        seed=int(config.mppi.seed),
    )


def run_series(
    task: Task,
    model: Callable[[torch.Tensor, torch.Tensor], torch.Tensor],
    sim: Any,
    config: RunConfig | None = None,
    *,
    runs: int = 5,
    seed: int = 0,
    callback: Callable[[int, StepEvent], None] | None = None,
) -> list[RunResult]:
    """``runs`` closed-loop runs of ``task``; run ``i`` uses the MPPI seed ``run_seed(seed, i)``.

    Args:
        task, model, sim, config: as for :func:`run_task` (``config.mppi.seed`` is replaced per run).
        runs: number of runs (>= 1).
        seed: seed of the series.
        callback: called with ``(run_index, event)`` for every :class:`StepEvent`.

    Returns:
        One :class:`RunResult` per run, in order.
    """
    if isinstance(runs, bool) or not isinstance(runs, (int, np.integer)) or runs < 1:
        raise ConfigError(f"runs={runs!r} must be a positive integer.")
    config = config if config is not None else RunConfig()
    results = []
    for index in range(int(runs)):
        run_config = dataclasses.replace(config, mppi=dataclasses.replace(config.mppi, seed=run_seed(seed, index)))
        hook = None if callback is None else _bind(callback, index)
        results.append(run_task(task, model, sim, run_config, callback=hook))
    return results


def _start_pose(task: Task, shape: Any, workspace: tuple[Any, Any], config: RunConfig) -> np.ndarray:
    """``task.start``, perturbed by ``config.start_noise`` (seeded by the MPPI seed) when that is non-zero."""
    start = np.asarray(task.start, dtype=float)
    position_std, angle_std = config.start_noise
    if position_std == 0.0 and angle_std == 0.0:
        return start
    rng = np.random.default_rng(int(config.mppi.seed))
    low, high = np.asarray(workspace[0]), np.asarray(workspace[1])
    for _ in range(_START_TRIES):
        candidate = start + rng.normal(0.0, [position_std, position_std, angle_std])
        candidate[:2] = np.clip(candidate[:2], low, high)
        try:
            dataclasses.replace(task, start=tuple(candidate)).check_shape(shape)
        except TaskError:
            continue
        return candidate
    raise TaskError(f"task {task.name!r}: no start pose within start_noise={list(config.start_noise)} of "
                    f"{list(task.start)} clears the obstacles; lower the noise.")


class _RefusalPenalty:
    """The task cost plus ``penalty`` for first actions at push points refused from the current pose."""

    def __init__(self, cost: TaskCost, penalty: float) -> None:
        self._cost, self._penalty = cost, float(penalty)
        self._refused: torch.Tensor | None = None

    def add(self, point: int) -> None:
        point_tensor = torch.tensor([float(point)], dtype=self._cost.dtype, device=self._cost.device)
        self._refused = point_tensor if self._refused is None else torch.cat([self._refused, point_tensor])

    def clear(self) -> None:
        self._refused = None

    def __call__(self, state: torch.Tensor, action: torch.Tensor, t: int) -> torch.Tensor:
        total = self._cost(state, action, t)
        if t == 0 and self._refused is not None:
            total = total + self._penalty * torch.isin(action[:, 0], self._refused).to(total.dtype)
        return total


def _event(step: int, state: np.ndarray, shape: Any, goal: np.ndarray, action: np.ndarray, seconds: float,
           outcome: str) -> StepEvent:
    distance = float(pose_distance(shape.cloud_body, state, goal))
    return StepEvent(step, state.copy(), distance, action.copy(), seconds, outcome)


def _bind(callback: Callable[[int, StepEvent], None], index: int) -> Callable[[StepEvent], None]:
    return lambda event: callback(index, event)


def _ignore(event: StepEvent) -> None:
    del event

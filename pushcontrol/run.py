"""The closed loop: a policy (MPPI by default) acting on the pushing environment, one push per step.

:func:`run_task` builds :class:`pushdata.sim.env.PushEnv` on the given simulator, wrapped by the task's
collision rule and step budget (:func:`pushcontrol.wrappers.closed_loop_env`), and an
:class:`~pushcontrol.policy.MPPIPolicy` over the dynamics model and the task cost
(:class:`~pushcontrol.costs.TaskCost`); :func:`run_episode` then runs any :class:`~pushcontrol.policy.Policy`
(``act(observation, info) -> action``) against such an environment until success or the step budget:

1. if the measured pose is within ``task.tolerance`` of the goal (mean cloud-point distance; and within the
   task's ``position_tolerance`` / ``angle_tolerance`` when it sets them, :meth:`Task.reached`), stop: success;
2. the policy plans from the measured state (MPPI: its first action);
3. the environment executes the push (:meth:`pushdata.sim.PushSim.push`) and measures the new state.

One step is one push attempt; the paper's tables count these. Pushes the simulator refuses without moving
the object (``ik_failed``, ``approach_collision``, ``obstacle_collision``: the rod's path would hit a box) use
up a step (``info["refused"]``); MPPI then resets its plan so that the next one explores afresh, and until the
object moves again the refused push point ``p`` costs ``RunConfig.refusal_penalty`` extra as a first action
(:class:`~pushcontrol.policy.RefusalPenalty`; refusals are geometric: the same pose and point would most
likely be refused again). Pushes that lose the object (``off_table``, ``out_of_workspace``, ``tipped``) end
the run.

**Obstacles** are physical by default (``RunConfig.physical_obstacles``): the environment replaces the
simulator's obstacles by the task's boxes (:meth:`PushSim.add_box`, ``RunConfig.obstacle_height`` tall),
so the object really collides with them and the rod may not touch them. On top of that, after every push the
measured footprint is tested against the task's boxes (:class:`~pushcontrol.wrappers.ObstacleContact`, exactly,
:meth:`TaskCost.penetration`): a footprint
within :data:`CONTACT_TOLERANCE` of a box, i.e. touching it, ends the run with reason ``"collision"`` (or is
counted and ignored with ``RunConfig.stop_on_collision=False``): touching the obstacle fails the task. The
planner's cost inflates the boxes by ``CostWeights.obstacle_margin`` (4 cm by default here) so that model
errors do not carry the object into them (the 95th percentile of the zoo baseline models' centroid error on
held-out pushes longer than 8 cm is 2.4-3.3 cm; the deep models' 1.1-1.9 cm). Without
physical obstacles (``physical_obstacles=False``) the boxes are virtual: only this footprint test sees them.

**Round obstacles, stalls and null pushes** (``RunConfig.navigation``, :mod:`pushcontrol.navigation`): for a
task with obstacles the planner's cost adds the detour of the task's cost-to-go field (:mod:`pushcontrol.field`,
built once per task and shape), so that MPPI's short horizon is led round the boxes instead of into them, and
:class:`~pushcontrol.navigation.ProgressRecovery` sets a waypoint on the field's path when the object has made
no progress along it for a few pushes. For every task, first pushes shorter than ``min_push_length`` and
planned pushes beyond the arm's reach cost extra, and a push after which the object did not move is reported
(outcome ``"null_push"``, :attr:`RunResult.null_pushes`) and treated like a refused one. Tasks without
obstacles plan with the task cost plus those two penalties only.

**Runs of a series** (:func:`run_series`): run ``i`` uses the MPPI seed :func:`run_seed` ``(seed, i)``; with
``RunConfig.start_noise`` it also starts from the task's start pose perturbed by Gaussian noise drawn from
that seed (the environment's ``reset(seed=...)``). The simulator is deterministic, so without start noise the
runs differ only by MPPI's sampling.
"""

from __future__ import annotations

import dataclasses
import math
import time
import weakref
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import torch

from pushcontrol.costs import CostWeights, TaskCost
from pushcontrol.errors import TaskError
from pushcontrol.metrics import PoseError, pose_distance, pose_error
from pushcontrol.mppi import MPPIConfig
from pushcontrol.navigation import NavigationConfig, NullPushes, PlannerCost, ProgressRecovery, task_field
from pushcontrol.policy import MPPIPolicy, Policy
from pushcontrol.tasks import Task
from pushcontrol.wrappers import CONTACT_TOLERANCE, closed_loop_env
from pushdata.config import check_config_keys
from pushdata.errors import ConfigError
from pushdata.sim.config import ActionBounds
from pushdata.sim.env import PushEnv
from pushdata.sim.simulator import REACH_M

__all__ = ["RunConfig", "RunResult", "StepEvent", "run_task", "run_episode", "run_series", "run_seed",
           "default_mppi_config", "RUN_REASONS", "CONTACT_TOLERANCE"]

RUN_REASONS = ("success", "budget", "collision", "off_table", "out_of_workspace", "tipped")
"""Values of :attr:`RunResult.reason`."""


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
        navigation: the obstacle field, the recovery from stalls and the null-push rules
            (:mod:`pushcontrol.navigation`); the field is built only for tasks with obstacles.
        tabulate: for an SE(2)-invariant model (``geo``, ``pointnet``), plan with its displacements tabulated
            over the planner's action bounds (:class:`pushmodels.tabulated.TabulatedDisplacement`, built once
            per model and bounds, about a second): plans 3-7x faster than with the network, at 0.02 mm mean
            interpolation error (geo-U, BENCHMARKS.md).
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
    navigation: NavigationConfig = field(default_factory=NavigationConfig)
    tabulate: bool = False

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
                "start_noise": list(self.start_noise), "refusal_penalty": self.refusal_penalty,
                "navigation": self.navigation.to_dict(), "tabulate": self.tabulate}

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
        if "navigation" in kwargs:
            kwargs["navigation"] = NavigationConfig.from_dict(kwargs["navigation"])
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
        outcome: ``"start"``, ``"pushed"``, ``"null_push"`` (executed, but the object did not move:
            :class:`~pushcontrol.navigation.NullPushes`), a refusal reason (``"ik_failed"``, ...), or the reason
            that ended the run (``"success"``, ``"collision"``, ``"off_table"``, ...).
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
        null_pushes: executed pushes after which the object had not moved (``"null_push"`` outcomes).
        recoveries: waypoints the stall recovery set (:class:`~pushcontrol.navigation.ProgressRecovery`).
        tolerance: the success rule used, in words (:meth:`Task.describe_tolerance
            <pushdata.tasks.Task.describe_tolerance>`).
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
    null_pushes: int = 0
    recoveries: int = 0
    tolerance: str = ""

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
    on_physics_step: Callable[[], None] | None = None,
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
        on_physics_step: given to every push as the simulator's per-step hook (``sim.push(action,
            on_step=...)``), e.g. :meth:`pushcontrol.render.Recorder.on_physics_step` to animate the pushes.

    Returns:
        The :class:`RunResult`.

    Raises:
        TaskError: the shape overlaps an obstacle at the start or goal, or the model is for another shape.
    """
    config = config if config is not None else RunConfig()
    _check_model_shape(model, sim.shape)
    env = PushEnv(task=task, sim=sim, physical_obstacles=config.physical_obstacles,
                  obstacle_height=config.obstacle_height, start_noise=config.start_noise)
    env.on_physics_step = on_physics_step
    shape, workspace, nav = sim.shape, sim.config.workspace, config.navigation
    dtype = torch.float64 if config.mppi.dtype == "float64" else torch.float32
    task_cost = TaskCost(task, shape, config.weights, device=config.mppi.device, dtype=dtype, workspace=workspace)
    cost_field = task_field(task, shape, nav.field, workspace) if task.obstacles and nav.field is not None else None
    reach = (REACH_M[0] + nav.reach_margin, REACH_M[1] - nav.reach_margin)
    cost = PlannerCost(task_cost, cost_field, min_push_length=nav.min_push_length,
                       short_push_penalty=nav.short_push_penalty, workspace=workspace, reach=reach,
                       reach_penalty=nav.reach_penalty, standoff=sim.config.standoff + float(shape.pusher_radius))
    bounds = _planner_bounds(sim.action_bounds, config)
    if config.tabulate:
        model = _tabulated(model, bounds)
    mppi_policy = MPPIPolicy(model, task, shape, mppi=config.mppi, weights=config.weights,
                             bounds=bounds, workspace=workspace,
                             refusal_penalty=config.refusal_penalty, cost=cost)
    policy: Policy = mppi_policy if cost_field is None else ProgressRecovery(mppi_policy, cost, cost_field, shape, nav)
    wrapped = NullPushes(closed_loop_env(env, stop_on_collision=config.stop_on_collision),
                         distance=nav.null_push_distance, angle=nav.null_push_angle)
    result = run_episode(wrapped, policy, seed=int(config.mppi.seed), callback=callback)
    return dataclasses.replace(result, recoveries=int(getattr(policy, "recoveries", 0)))


def run_episode(
    env: Any,
    policy: Policy,
    *,
    seed: int | None = None,
    callback: Callable[[StepEvent], None] | None = None,
) -> RunResult:
    """Run ``policy`` on ``env`` from ``env.reset(seed=seed)`` to the episode's end, and record it.

    Args:
        env: a :class:`pushdata.sim.env.PushEnv`, usually wrapped (:func:`~pushcontrol.wrappers.closed_loop_env`
            adds the collision rule and the ``TimeLimit`` of the task's budget; without a ``TimeLimit`` the
            episode runs until success, a lost object or a collision).
        policy: anything with ``act(observation, info) -> action`` (:class:`~pushcontrol.policy.Policy`).
        seed: the reset's seed (start noise); stored in the result (0 for ``None``).
        callback: called with a :class:`StepEvent` after the reset and after every push.

    Returns:
        The :class:`RunResult` (``planning_seconds`` is the time spent in ``policy.act``).
    """
    base: PushEnv = env.unwrapped
    notify: Callable[[StepEvent], None] = callback if callback is not None else _ignore
    record = _Record(base)
    observation, info = env.reset(seed=seed)
    record.start(info)
    notify(StepEvent(0, info["state"].copy(), info["distance"], None, 0.0, "start"))
    reason = "success" if info["is_success"] else None
    while reason is None:
        started = time.perf_counter()
        action = base.flat_action(policy.act(observation, info))
        plan_seconds = time.perf_counter() - started
        started = time.perf_counter()
        observation, _, terminated, truncated, info = env.step(action)
        record.step(action, info, plan_seconds, time.perf_counter() - started)
        reason = _episode_end(info, terminated, truncated)
        notify(StepEvent(len(record.actions), info["state"].copy(), info["distance"], action.copy(), plan_seconds,
                         info["outcome"]))
    return record.result(reason, seed=0 if seed is None else int(seed))


def run_series(
    task: Task,
    model: Callable[[torch.Tensor, torch.Tensor], torch.Tensor],
    sim: Any,
    config: RunConfig | None = None,
    *,
    runs: int = 5,
    seed: int = 0,
    callback: Callable[[int, StepEvent], None] | None = None,
    on_physics_step: Callable[[], None] | None = None,
) -> list[RunResult]:
    """``runs`` closed-loop runs of ``task``; run ``i`` uses the MPPI seed ``run_seed(seed, i)``.

    Args:
        task, model, sim, config: as for :func:`run_task` (``config.mppi.seed`` is replaced per run).
        runs: number of runs (>= 1).
        seed: seed of the series.
        callback: called with ``(run_index, event)`` for every :class:`StepEvent`.
        on_physics_step: the simulator's per-step hook during pushes (see :func:`run_task`).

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
        results.append(run_task(task, model, sim, run_config, callback=hook, on_physics_step=on_physics_step))
    return results


def _check_model_shape(model: Any, shape: Any) -> None:
    model_shape = getattr(model, "shape", None)
    if model_shape is not None and not model_shape.same_geometry(shape):
        raise TaskError(f"the model was built for shape {model_shape.name!r}, the simulator pushes {shape.name!r}.")


_TABLES: weakref.WeakKeyDictionary[Any, dict[ActionBounds, Any]] = weakref.WeakKeyDictionary()


def _tabulated(model: Any, bounds: ActionBounds) -> Any:
    """``model``'s displacements tabulated over the planner's bounds (refused for a model that is not invariant).

    Built once per model and bounds and kept while the model lives, so a series of runs pays for it once.
    """
    from pushmodels.tabulated import TabulatedDisplacement

    tables = _TABLES.setdefault(model, {})
    if bounds not in tables:
        tables[bounds] = TabulatedDisplacement(model, max_phi=bounds.max_phi, min_push_length=bounds.min_push_length,
                                               max_push_length=bounds.max_push_length)
    return tables[bounds]


def _planner_bounds(sim_bounds: ActionBounds, config: RunConfig) -> ActionBounds:
    """The simulator's action bounds, narrowed by ``config.max_phi`` and ``config.max_push_length``."""
    return ActionBounds(
        max_phi=min(sim_bounds.max_phi, config.max_phi if config.max_phi is not None else math.inf),
        max_push_length=min(sim_bounds.max_push_length,
                            config.max_push_length if config.max_push_length is not None else math.inf),
        min_push_length=sim_bounds.min_push_length,
    )


def _episode_end(info: dict[str, Any], terminated: bool, truncated: bool) -> str | None:
    """The :data:`RUN_REASONS` entry that ends the episode after a step with this ``info``, or None."""
    if info.get("outcome") == "collision":
        return "collision"
    if info["failure"]:
        return info["failure"] if info["failure"] in RUN_REASONS else "out_of_workspace"
    if info["is_success"]:
        return "success"
    return "budget" if terminated or truncated else None


class _Record:
    """What :func:`run_episode` collects while it runs: states, actions, counts and times."""

    def __init__(self, env: PushEnv) -> None:
        self.env = env
        self.states: list[np.ndarray] = []
        self.actions: list[np.ndarray] = []
        self.refused = self.collisions = self.null_pushes = 0
        self.planning = self.simulating = 0.0

    def start(self, info: dict[str, Any]) -> None:
        self.states = [np.asarray(info["state"], dtype=float)]

    def step(self, action: np.ndarray, info: dict[str, Any], plan_seconds: float, sim_seconds: float) -> None:
        self.actions.append(action)
        self.states.append(np.asarray(info["state"], dtype=float))
        self.refused += bool(info["refused"])
        self.null_pushes += bool(info.get("null_push", False))
        self.collisions += bool(info.get("collision", False))
        self.planning += plan_seconds
        self.simulating += sim_seconds

    def result(self, reason: str, seed: int) -> RunResult:
        shape, goal = self.env.shape, np.asarray(self.env.task.goal)
        states = np.array(self.states)
        return RunResult(
            task=self.env.task.name, shape=shape.name, success=reason == "success", reason=reason,
            steps=len(self.actions), states=states, actions=np.array(self.actions).reshape(-1, 3),
            distances=np.asarray(pose_distance(shape.cloud_body, states, goal)), refused=self.refused,
            collisions=self.collisions, final_error=pose_error(shape.cloud_body, states[-1], goal),
            planning_seconds=self.planning, sim_seconds=self.simulating, seed=seed, null_pushes=self.null_pushes,
            tolerance=self.env.task.describe_tolerance(),
        )


def _bind(callback: Callable[[int, StepEvent], None], index: int) -> Callable[[StepEvent], None]:
    return lambda event: callback(index, event)


def _ignore(event: StepEvent) -> None:
    del event

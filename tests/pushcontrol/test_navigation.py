"""Planner parts of pushcontrol.navigation: the field in the cost, null pushes, stall recovery, and a real
closed-loop run behind a wall (PyBullet, the pretrained deep-U model)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from pushcontrol.costs import TaskCost
from pushcontrol.field import FieldConfig
from pushcontrol.navigation import NavigationConfig, NullPushes, PlannerCost, ProgressRecovery, task_field
from pushcontrol.run import RunConfig, run_task
from pushdata import get_shape
from pushdata.sim import PushSim
from pushdata.sim.env import PushEnv
from pushdata.sim.scene import Box
from pushdata.tasks import DEFAULT_WORKSPACE, Task, get_task
from pushmodels import load_pretrained

COARSE = FieldConfig(resolution=0.01, headings=16)
SMALL_WALL = Task(name="small-wall", start=(0.45, -0.2, 0.0), goal=(0.45, 0.2, 0.0), max_steps=40,
                  obstacles=(Box(centre=(0.45, 0.0), size=(0.20, 0.06)),))


def _states(k: int = 64) -> torch.Tensor:
    g = torch.Generator().manual_seed(0)
    return torch.rand(k, 3, generator=g) * torch.tensor([0.5, 0.7, 6.0]) + torch.tensor([0.3, -0.35, -3.0])


def test_without_obstacles_and_penalty_the_planner_cost_is_the_task_cost() -> None:
    task, shape = get_task("forward"), get_shape("L")
    base = TaskCost(task, shape)
    cost = PlannerCost(base)
    state, action = _states(), torch.rand(64, 3)
    assert torch.equal(cost(state, action, 0), base(state, action, 0))
    assert torch.equal(cost.terminal(state), base.terminal(state))


def test_the_field_adds_its_detour_and_short_pushes_pay() -> None:
    shape = get_shape("U")
    base = TaskCost(SMALL_WALL, shape)
    field = task_field(SMALL_WALL, shape, COARSE, DEFAULT_WORKSPACE)
    cost = PlannerCost(base, field, min_push_length=0.005, short_push_penalty=0.05)
    behind = torch.tensor([[0.45, -0.2, 0.0]])
    long_push, short_push = torch.tensor([[3.0, 0.0, 0.05]]), torch.tensor([[3.0, 0.0, 0.002]])
    detour = float(field.detour_torch(behind)[0])
    assert detour > 0.05
    assert float(cost(behind, long_push, 0) - base(behind, long_push, 0)) == pytest.approx(detour, rel=1e-5)
    assert float(cost(behind, short_push, 0) - cost(behind, long_push, 0)) == pytest.approx(0.05)
    assert float(cost(behind, short_push, 1) - cost(behind, long_push, 1)) == 0.0  # first pushes only
    assert task_field(SMALL_WALL, shape, COARSE, DEFAULT_WORKSPACE) is field  # built once per task and shape


def test_a_push_that_moves_nothing_is_a_null_push() -> None:
    with PushSim(get_shape("U")) as sim:
        env = NullPushes(PushEnv(task="forward", sim=sim))
        _, info = env.reset()
        assert info["null_push"] is False
        _, _, _, _, info = env.step([4, 0.0, 0.0])  # the rod stops at the contact point
        assert info["null_push"] is True and info["outcome"] == "null_push"
        _, _, _, _, info = env.step([4, 0.0, 0.04])
        assert info["null_push"] is False and info["outcome"] == "pushed"


class _StuckPolicy:
    """Stands in for MPPIPolicy: counts plan resets and returns a fixed push."""

    def __init__(self) -> None:
        self.controller = self
        self.resets = 0

    def reset(self) -> None:
        self.resets += 1

    def act(self, observation: np.ndarray, info: dict[str, object]) -> np.ndarray:
        return np.array([0.0, 0.0, 0.05])


def test_no_progress_for_a_few_steps_sets_a_waypoint_on_the_fields_path() -> None:
    shape = get_shape("U")
    field = task_field(SMALL_WALL, shape, COARSE, DEFAULT_WORKSPACE)
    cost = PlannerCost(TaskCost(SMALL_WALL, shape), field)
    inner = _StuckPolicy()
    config = NavigationConfig(field=COARSE, stall_steps=3, waypoint_steps=2)
    policy = ProgressRecovery(inner, cost, field, shape, config)
    stuck = np.array([0.45, -0.09, 0.0])  # pressed against the wall's -y face
    for _ in range(3):
        policy.act(np.r_[stuck, SMALL_WALL.goal], {"state": stuck})
    assert cost.waypoint is None
    policy.act(np.r_[stuck, SMALL_WALL.goal], {"state": stuck})
    assert policy.recoveries == 1 and inner.resets == 1 and cost.waypoint is not None
    assert field.value(cost.waypoint) < field.value(stuck) - 0.1  # further along the way round
    for _ in range(2):  # the waypoint's budget runs out: back to the goal
        policy.act(np.r_[stuck, SMALL_WALL.goal], {"state": stuck})
    assert cost.waypoint is None and inner.resets == 2


@pytest.mark.slow
def test_a_real_closed_loop_run_goes_round_a_wall() -> None:
    torch.set_num_threads(1)
    shape = get_shape("U")
    with PushSim(shape) as sim:
        result = run_task(SMALL_WALL, load_pretrained("deep-U"), sim,
                          RunConfig(navigation=NavigationConfig(field=COARSE)))
    assert result.success, (result.reason, result.steps)
    assert result.collisions == 0
    assert result.states[:, 0].max() > 0.62  # it went round the +x end
    assert result.steps <= 30


def test_pushes_beyond_the_arms_reach_are_priced_before_the_simulator_refuses_them() -> None:
    from pushdata.errors import SimulationError
    from pushdata.sim.simulator import REACH_M

    shape = get_shape("U")
    cost = PlannerCost(TaskCost(get_task("forward"), shape), reach=REACH_M, reach_penalty=1.0,
                       standoff=0.01 + shape.pusher_radius)
    far = np.array([0.78, 0.0, 0.0])
    # the point on the +x side of the U, pushed along -x: the rod would start beyond the reach
    p = int(np.argmax(shape.perimeter_points_body[:, 0] * shape.reachable))
    action = np.array([p, 0.0, 0.05])
    with PushSim(shape) as sim:
        sim.reset(options={"state": list(far)})
        with pytest.raises(SimulationError) as refused:
            sim.push(action)
        assert refused.value.reason == "ik_failed"
    state, push = torch.tensor(far[None], dtype=torch.float32), torch.tensor(action[None], dtype=torch.float32)
    assert bool(cost.out_of_reach(state, push)[0])
    assert float(cost(state, push, 2) - PlannerCost(TaskCost(get_task("forward"), shape))(state, push, 2)) == 1.0
    near = torch.tensor([[0.5, 0.0, 0.0]])
    assert not bool(cost.out_of_reach(near, push)[0])

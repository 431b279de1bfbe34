"""The closed loop in the real PyBullet simulator, with the hand-written kinematic push model."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import torch

from pushcontrol import CostWeights, Obstacle, Task, TaskError, get_task, pose_distance
from pushcontrol.analytic import KinematicPushModel
from pushcontrol.run import RUN_REASONS, RunConfig, default_mppi_config, run_task
from pushdata import get_shape
from pushdata.sim import PushSim

FAST = RunConfig(mppi=default_mppi_config(num_samples=300, horizon=6, seed=1))


@pytest.fixture(scope="module")
def sim_u() -> PushSim:
    with PushSim(get_shape("U")) as sim:
        yield sim


def test_kinematic_model_moves_along_a_centred_push() -> None:
    shape = get_shape("U")
    model = KinematicPushModel(shape, dtype=torch.float64)
    normals = shape.perimeter_normals_body
    bottom = [i for i in shape.reachable_indices if normals[i][1] < -0.99]  # outward normal -y
    p = int(min(bottom, key=lambda i: abs(shape.perimeter_points_body[i][0])))  # the one nearest x = 0
    state = torch.tensor([[0.5, 0.0, 0.0]], dtype=torch.float64)
    nxt = model(state, torch.tensor([[float(p), 0.0, 0.05]], dtype=torch.float64))[0]
    assert float(nxt[1]) == pytest.approx(0.05, abs=0.01)  # pushed up the bottom edge: moves along +y
    assert abs(float(nxt[0]) - 0.5) < 0.01 and abs(float(nxt[2])) < 0.1


@pytest.mark.slow
def test_forward_task_succeeds_in_the_simulator(sim_u: PushSim) -> None:
    task = get_task("forward")
    result = run_task(task, KinematicPushModel(sim_u.shape), sim_u, FAST)
    assert result.success and result.reason == "success"
    assert 4 <= result.steps <= task.max_steps  # 0.3 m with pushes of at most 0.05 m
    assert result.final_error.distance <= task.tolerance
    assert result.distances[0] == pytest.approx(float(pose_distance(sim_u.shape.cloud_body, np.array(task.start),
                                                                    np.array(task.goal))))
    assert result.distances[-1] <= task.tolerance < result.distances[:-1].min()
    assert result.states.shape == (result.steps + 1, 3) and result.actions.shape == (result.steps, 3)
    np.testing.assert_allclose(result.states[-1], sim_u.get_state())
    assert np.all(result.actions[:, 2] <= 0.05) and np.all(result.actions[:, 0] == np.round(result.actions[:, 0]))
    assert sim_u.shape.reachable[result.actions[:, 0].astype(int)].all()
    json.dumps(result.to_dict())  # serialisable for the CLI and benchmarks
    again = run_task(task, KinematicPushModel(sim_u.shape), sim_u, FAST)
    # Same seed, same start: the same first plan. (Later states differ in the last digits because PyBullet's
    # outcome of a push depends slightly on the simulator's history, so the runs drift apart.)
    np.testing.assert_array_equal(again.actions[0], result.actions[0])
    assert again.success


@pytest.mark.slow
def test_collisions_with_virtual_obstacles_end_the_run(sim_u: PushSim) -> None:
    """With the obstacle terms switched off, the planner pushes straight into the box."""
    task = Task("blocked", start=(0.55, -0.15, 0.0), goal=(0.55, 0.2, 0.0), max_steps=20,
                obstacles=(Obstacle(centre=(0.55, 0.03), size=(0.2, 0.02)),))
    blind = dataclasses.replace(FAST, weights=CostWeights(collision=0.0, penetration=0.0))
    result = run_task(task, KinematicPushModel(sim_u.shape), sim_u, blind)
    assert result.reason == "collision" and not result.success and result.collisions == 1
    assert result.steps < task.max_steps
    assert set(RUN_REASONS) >= {result.reason}


def test_refuses_an_impossible_task_or_another_shapes_model(sim_u: PushSim) -> None:
    overlapping = Task("overlap", start=(0.55, 0.0, 0.0), goal=(0.55, 0.2, 0.0),
                       obstacles=(Obstacle(centre=(0.62, 0.0), size=(0.04, 0.04)),))
    with pytest.raises(TaskError, match="overlaps obstacle 0"):
        run_task(overlapping, KinematicPushModel(sim_u.shape), sim_u, FAST)
    with pytest.raises(TaskError, match="built for shape 'M'"):
        run_task(get_task("forward"), KinematicPushModel(get_shape("M")), sim_u, FAST)


def test_run_config_round_trip() -> None:
    assert RunConfig.from_dict(json.loads(json.dumps(FAST.to_dict()))) == FAST

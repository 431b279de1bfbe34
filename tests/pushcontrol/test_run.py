"""The closed loop in the real PyBullet simulator, with the hand-written kinematic push model."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import torch
from shapely.geometry import Polygon

from pushcontrol import CostWeights, Obstacle, Task, TaskError, get_task, pose_distance
from pushcontrol.analytic import KinematicPushModel
from pushcontrol.navigation import NavigationConfig
from pushcontrol.run import (
    RUN_REASONS,
    RunConfig,
    StepEvent,
    default_mppi_config,
    run_seed,
    run_series,
    run_task,
)
from pushdata import get_shape
from pushdata.errors import ConfigError
from pushdata.planar import body_to_world
from pushdata.sim import PushSim
from pushmodels import load_pretrained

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
    assert 3 <= result.steps <= task.max_steps  # 0.25 m to go with pushes of at most 0.1 m
    assert result.final_error.distance <= task.tolerance
    assert result.distances[0] == pytest.approx(float(pose_distance(sim_u.shape.cloud_body, np.array(task.start),
                                                                    np.array(task.goal))))
    assert result.distances[-1] <= task.tolerance < result.distances[:-1].min()
    assert result.states.shape == (result.steps + 1, 3) and result.actions.shape == (result.steps, 3)
    np.testing.assert_allclose(result.states[-1], sim_u.get_state())
    assert np.all(result.actions[:, 2] <= sim_u.action_bounds.max_push_length)
    assert np.all(result.actions[:, 0] == np.round(result.actions[:, 0]))
    assert sim_u.shape.reachable[result.actions[:, 0].astype(int)].all()
    json.dumps(result.to_dict())  # serialisable for the CLI and benchmarks
    again = run_task(task, KinematicPushModel(sim_u.shape), sim_u, FAST)
    # Same seed, same start, and a push depends only on (state, action): the whole run repeats exactly.
    np.testing.assert_array_equal(again.actions, result.actions)
    np.testing.assert_array_equal(again.states, result.states)


BLOCKED = Task("blocked", start=(0.55, -0.15, 0.0), goal=(0.55, 0.2, 0.0), max_steps=20,
               obstacles=(Obstacle(centre=(0.55, 0.03), size=(0.2, 0.02)),))


@pytest.mark.slow
@pytest.mark.parametrize("physical", [True, False])
def test_touching_an_obstacle_ends_the_run(sim_u: PushSim, physical: bool) -> None:
    """With the obstacle terms (and the obstacle field) switched off, the planner pushes straight into the box."""
    blind = dataclasses.replace(FAST, weights=CostWeights(collision=0.0, penetration=0.0),
                                physical_obstacles=physical, navigation=NavigationConfig(field=None))
    result = run_task(BLOCKED, KinematicPushModel(sim_u.shape), sim_u, blind)
    assert result.reason == "collision" and not result.success and result.collisions == 1
    assert result.steps < BLOCKED.max_steps
    assert set(RUN_REASONS) >= {result.reason}
    assert len(sim_u.obstacles) == (1 if physical else 0)  # the task's box is in the simulator, or not
    footprint = Polygon(body_to_world(sim_u.shape.polygon_body, result.states[-1]))
    overlap = footprint.intersection(Polygon(BLOCKED.obstacles[0].corners())).area
    if physical:
        assert overlap < 1e-5  # the real box stopped the object at its face (within the contact tolerance)
    else:
        assert overlap > 0.0  # a virtual box is only noticed once the object is inside it


@pytest.mark.slow
def test_pretrained_deep_model_reaches_the_goal_and_replays_exactly(sim_u: PushSim) -> None:
    task = get_task("forward")
    model = load_pretrained("deep-U")
    events: list[StepEvent] = []
    config = RunConfig(mppi=default_mppi_config(seed=5))
    result = run_task(task, model, sim_u, config, callback=events.append)
    assert result.success and result.steps <= 6 and result.seed == 5
    assert result.final_error.distance <= task.tolerance and np.isfinite(result.mean_planning_ms)
    assert [e.step for e in events] == list(range(result.steps + 1))
    assert events[0].outcome == "start" and events[-1].outcome == "success" and events[0].action is None
    np.testing.assert_allclose([e.distance for e in events], result.distances)
    np.testing.assert_array_equal(np.array([e.action for e in events[1:]]), result.actions)
    again = run_task(task, model, sim_u, config)  # the simulator is deterministic: the same run, bit for bit
    np.testing.assert_array_equal(again.states, result.states)
    np.testing.assert_array_equal(again.actions, result.actions)


@pytest.mark.slow
def test_series_runs_use_derived_seeds_and_optional_start_noise(sim_u: PushSim) -> None:
    task = dataclasses.replace(get_task("forward"), max_steps=2)  # two pushes are enough to tell runs apart
    noisy = dataclasses.replace(FAST, start_noise=(0.01, 0.05))
    results = run_series(task, KinematicPushModel(sim_u.shape), sim_u, noisy, runs=3, seed=4)
    assert [r.seed for r in results] == [run_seed(4, i) for i in range(3)]
    assert len({r.seed for r in results}) == 3
    starts = np.array([r.states[0] for r in results])
    assert np.abs(starts - np.array(task.start)).max() < 0.2 and len(np.unique(starts[:, 0])) == 3
    repeated = run_series(task, KinematicPushModel(sim_u.shape), sim_u, noisy, runs=1, seed=4)
    np.testing.assert_array_equal(repeated[0].states, results[0].states)
    exact = run_series(task, KinematicPushModel(sim_u.shape), sim_u, FAST, runs=2, seed=4)
    np.testing.assert_array_equal(exact[0].states[0], np.array(task.start))
    with pytest.raises(ConfigError, match="runs=0"):
        run_series(task, KinematicPushModel(sim_u.shape), sim_u, FAST, runs=0)


def test_refuses_an_impossible_task_or_another_shapes_model(sim_u: PushSim) -> None:
    overlapping = Task("overlap", start=(0.55, 0.0, 0.0), goal=(0.55, 0.2, 0.0),
                       obstacles=(Obstacle(centre=(0.62, 0.0), size=(0.04, 0.04)),))
    with pytest.raises(TaskError, match="overlaps obstacle 0"):
        run_task(overlapping, KinematicPushModel(sim_u.shape), sim_u, FAST)
    with pytest.raises(TaskError, match="built for shape 'M'"):
        run_task(get_task("forward"), KinematicPushModel(get_shape("M")), sim_u, FAST)


def test_run_config_round_trip_and_validation() -> None:
    assert RunConfig.from_dict(json.loads(json.dumps(FAST.to_dict()))) == FAST
    custom = RunConfig(start_noise=(0.01, 0.1), physical_obstacles=False, obstacle_height=0.03, refusal_penalty=2.0)
    assert RunConfig.from_dict(json.loads(json.dumps(custom.to_dict()))) == custom
    with pytest.raises(ConfigError, match="start_noise"):
        RunConfig(start_noise=(-0.01, 0.0))
    with pytest.raises(ConfigError, match="unknown [A-Za-z]*Config keys"):
        RunConfig.from_dict({"horizon": 3})

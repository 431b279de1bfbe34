"""Costs and the success metric: obstacle overlap checked against shapely, point metric in numpy and torch."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import torch
from shapely.geometry import Point, Polygon

from pushcontrol import CostWeights, Obstacle, Task, TaskCost, get_task, pose_distance, pose_error
from pushcontrol.sdf import ShapeSDF, signed_distance
from pushdata import ConfigError, get_shape
from pushdata.planar import body_to_world

BOXES = (
    Obstacle(centre=(0.45, 0.0), size=(0.10, 0.06)),
    Obstacle(centre=(0.62, 0.12), size=(0.03, 0.08), yaw=0.7),
)


def footprint(shape_polygon: np.ndarray, state: np.ndarray) -> Polygon:
    return Polygon(body_to_world(shape_polygon, state))


@pytest.mark.parametrize("shape_name", ["U", "L", "M"])
def test_obstacle_cost_is_positive_exactly_when_footprints_overlap(shape_name: str) -> None:
    shape = get_shape(shape_name)
    task = Task("boxes", start=(0.35, -0.3, 0.0), goal=(0.7, 0.3, 0.0), obstacles=BOXES)
    cost = TaskCost(task, shape, dtype=torch.float64)
    rng = np.random.default_rng(5)
    states = np.column_stack([rng.uniform(0.35, 0.72, 400), rng.uniform(-0.12, 0.22, 400),
                              rng.uniform(-math.pi, math.pi, 400)])
    boxes = [Polygon(o.corners()) for o in BOXES]
    truth = np.array([any(footprint(shape.polygon_body, s).intersection(b).area > 0 for b in boxes)
                      for s in states])
    assert 0.2 < truth.mean() < 0.8  # both cases well represented
    penetration = cost.penetration(torch.tensor(states)).numpy()
    np.testing.assert_array_equal(penetration > 0, truth)
    running = cost(torch.tensor(states)).numpy()
    goal_part = cost.goal_distance(torch.tensor(states)).numpy()
    np.testing.assert_array_less(goal_part[truth] + 99.0, running[truth])  # the collision penalty is large
    np.testing.assert_allclose(running[~truth], goal_part[~truth])  # nothing else away from the boxes


def test_overlap_is_found_for_the_hard_cases() -> None:
    """An arm crossing a box (no vertex inside either) and a small box wholly inside the shape."""
    shape = get_shape("U")  # walls 0.04 m thick, 0.12 m tall, opening towards +y
    state = np.array([0.5, 0.0, 0.0])
    u_world = footprint(shape.polygon_body, state)
    left, bottom, _, top = u_world.bounds
    # A thin bar across the left wall, from outside the U into its gap: no corner of either is in the other.
    crossing = Obstacle(centre=(left + 0.02, top - 0.03), size=(0.06, 0.01))
    inside = Obstacle(centre=(left + 0.02, bottom + 0.02), size=(0.01, 0.01))  # wholly inside the U
    task = Task("hard", start=(0.35, -0.3, 0.0), goal=(0.7, 0.3, 0.0))
    for obstacle in (crossing, inside):
        assert u_world.intersection(Polygon(obstacle.corners())).area > 0
        cost = TaskCost(dataclasses.replace(task, obstacles=(obstacle,)), shape)
        assert float(cost.penetration(torch.tensor(state, dtype=torch.float32)[None])) > 0
    assert Polygon(inside.corners()).within(u_world)
    assert not any(u_world.contains(Point(*corner)) for corner in crossing.corners())
    bar = Polygon(crossing.corners())
    assert not any(bar.contains(Point(*vertex)) for vertex in body_to_world(shape.polygon_body, state))


def test_no_obstacles_means_no_obstacle_term() -> None:
    cost = TaskCost(get_task("forward"), get_shape("L"))
    states = torch.tensor([[0.55, -0.15, 0.0], [0.55, 0.15, 0.0], [0.5, 0.0, 1.0]])
    torch.testing.assert_close(cost(states), cost.goal_distance(states))
    assert float(cost(states)[1]) < 1e-6  # at the goal
    torch.testing.assert_close(cost.terminal(states), 2.0 * cost.goal_distance(states))


def test_workspace_penalty_only_outside() -> None:
    cost = TaskCost(get_task("forward"), get_shape("U"))
    states = torch.tensor([[0.55, 0.0, 0.0], [0.25, 0.0, 0.0], [0.55, 0.40, 0.0], [0.85, -0.40, 0.0]])
    out = cost.workspace_violation(states)
    torch.testing.assert_close(out, torch.tensor([0.0, 0.05, 0.05, 0.10]))
    extra = cost(states) - cost.goal_distance(states)
    assert float(extra[0]) == 0.0 and bool((extra[1:] > 10.0).all())


def test_task_cost_goal_term_is_the_success_metric() -> None:
    shape = get_shape("M")
    task = get_task("rotate")
    rng = np.random.default_rng(1)
    states = np.column_stack([rng.uniform(0.3, 0.8, 50), rng.uniform(-0.35, 0.35, 50), rng.uniform(-3, 3, 50)])
    expected = pose_distance(shape.cloud_body, states, np.array(task.goal))
    got = TaskCost(task, shape, dtype=torch.float64).goal_distance(torch.tensor(states)).numpy()
    np.testing.assert_allclose(got, expected, rtol=1e-10)


def test_pose_distance_numpy_and_torch_agree_and_count_the_angle() -> None:
    shape = get_shape("L")
    goal = np.array([0.5, 0.1, 0.3])
    states = np.array([[0.5, 0.1, 0.3], [0.53, 0.14, 0.3], [0.5, 0.1, 0.3 + math.pi]])
    d_np = pose_distance(shape.cloud_body, states, goal)
    d_torch = pose_distance(torch.tensor(shape.cloud_body), torch.tensor(states), torch.tensor(goal))
    assert isinstance(d_np, np.ndarray) and isinstance(d_torch, torch.Tensor)
    np.testing.assert_allclose(d_torch.numpy(), d_np)
    assert d_np[0] == pytest.approx(0.0, abs=1e-12)
    assert d_np[1] == pytest.approx(0.05)  # a pure translation moves every point by 5 cm
    # a half turn moves each point by twice its distance from the centroid
    assert d_np[2] == pytest.approx(2 * np.linalg.norm(shape.cloud_body, axis=1).mean())
    batch = pose_distance(shape.cloud_body, np.broadcast_to(states, (4, 3, 3)), goal)
    assert batch.shape == (4, 3)
    error = pose_error(shape.cloud_body, [0.53, 0.14, 0.3 - 0.2], goal)
    assert error.position == pytest.approx(0.05) and error.angle == pytest.approx(0.2)
    turned = pose_error(shape.cloud_body, [0.5, 0.1, 0.3 - 0.2], goal)  # same place, turned by 0.2 rad
    assert turned.position == 0.0 and turned.distance == pytest.approx(
        2 * math.sin(0.1) * np.linalg.norm(shape.cloud_body, axis=1).mean())


def test_sdf_matches_the_exact_signed_distance() -> None:
    shape = get_shape("M")
    sdf = ShapeSDF(shape.polygon_body, resolution=0.002, dtype=torch.float64)
    rng = np.random.default_rng(2)
    points = rng.uniform(shape.polygon_body.min(0) - 0.03, shape.polygon_body.max(0) + 0.03, size=(2000, 2))
    exact = signed_distance(shape.polygon_body, points)
    got = sdf(torch.tensor(points)).numpy()
    inside_grid = np.all((points >= sdf.low) & (points <= sdf.high), axis=1)
    np.testing.assert_allclose(got[inside_grid], exact[inside_grid], atol=0.002)
    clear = np.abs(exact) > 0.002
    np.testing.assert_array_equal(got[clear] > 0, exact[clear] > 0)  # the sign is right off the outline


def test_cost_weights_validate() -> None:
    with pytest.raises(ConfigError, match="collision"):
        CostWeights(collision=-1.0)
    weights = CostWeights(goal=2.0)
    assert CostWeights.from_dict(weights.to_dict()) == weights

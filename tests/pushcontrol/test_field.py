"""The cost-to-go field: geodesic distances round real obstacles, its detour lookup and its solvability test."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from shapely.geometry import Polygon

from pushcontrol.field import CostToGo, FieldConfig, build_field
from pushdata import get_shape
from pushdata.errors import ConfigError
from pushdata.planar import body_to_world
from pushdata.sim.scene import Box
from pushdata.tasks import Task

COARSE = FieldConfig(resolution=0.01, headings=16)
WALL = Box(centre=(0.45, 0.0), size=(0.30, 0.06))


def _task(*obstacles: Box) -> Task:
    return Task(name="t", start=(0.45, -0.22, 0.0), goal=(0.45, 0.22, 0.0), obstacles=obstacles)


@pytest.fixture(scope="module")
def wall_field() -> CostToGo:
    return build_field(_task(WALL), get_shape("U"), COARSE)


def test_free_space_distance_is_the_straight_line_and_has_no_detour() -> None:
    field = build_field(_task(), get_shape("U"), COARSE)
    straight = 0.44
    assert field.value((0.45, -0.22, 0.0)) == pytest.approx(straight, rel=0.04)  # 16-neighbour grid: < 3 %
    probe = torch.tensor([[0.45, -0.22, 0.0], [0.6, 0.1, 1.0], [0.35, -0.3, -2.5]], dtype=torch.float64)
    assert torch.all(field.detour_torch(probe) < 1e-9)
    # turning costs the mean cloud radius per radian
    turn = field.value((0.45, 0.22, math.pi / 2))
    assert turn == pytest.approx(field.turn_radius * math.pi / 2, rel=0.1)


def test_around_a_wall_is_longer_than_straight(wall_field: CostToGo) -> None:
    value = wall_field.value((0.45, -0.22, 0.0))
    # the way round the wall's +x end (centres beyond x = 0.60 + half the U + the 3 cm margin) is far longer
    assert value > 0.44 + 0.3
    assert float(wall_field.detour_torch(torch.tensor([[0.45, -0.22, 0.0]]))[0]) > 0.3
    # on the far side of the wall's end nothing is in the way any more
    assert float(wall_field.detour_torch(torch.tensor([[0.55, 0.2, 0.0]]))[0]) < 1e-6
    assert wall_field.reachable((0.45, -0.22, 0.0))


def test_the_path_keeps_the_footprint_off_the_wall(wall_field: CostToGo) -> None:
    shape = get_shape("U")
    path = wall_field.path((0.45, -0.22, 0.0))
    assert len(path) > 10 and np.allclose(path[-1], (0.45, 0.22, 0.0))
    wall = WALL.inflated(0.02).footprint()
    for pose in path[:-1]:
        assert not Polygon(body_to_world(shape.polygon_body, pose)).intersects(wall)
    assert path[:, 0].max() > 0.68  # round the +x end
    # the field falls along its own path
    values = [wall_field.value(p) for p in path]
    assert values[0] > values[len(values) // 2] > values[-1]


def test_a_wall_across_the_whole_workspace_makes_the_goal_unreachable() -> None:
    closed = build_field(_task(Box(centre=(0.55, 0.0), size=(0.70, 0.06))), get_shape("U"), COARSE)
    assert not closed.reachable((0.45, -0.22, 0.0))
    assert len(closed.path((0.45, -0.22, 0.0))) == 0
    assert closed.reachable((0.45, 0.22, 0.3))  # the goal's own side is connected
    lookup = closed.value_torch(torch.tensor([[0.45, -0.22, 0.0]]))
    assert torch.isfinite(lookup).all()  # blocked and cut-off poses read a finite ceiling, not inf


def test_field_config_is_validated() -> None:
    with pytest.raises(ConfigError, match="headings"):
        FieldConfig(headings=2)
    with pytest.raises(ConfigError, match="resolution"):
        FieldConfig(resolution=0.0)
    assert FieldConfig.from_dict(COARSE.to_dict()) == COARSE

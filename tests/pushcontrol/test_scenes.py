"""Random scenes: seeded, solvable in the cost-to-go, the obstacles really in the way."""

from __future__ import annotations

import pytest
import torch
from shapely.geometry import Polygon

from pushcontrol.field import FieldConfig
from pushcontrol.navigation import task_field
from pushcontrol.scenes import SceneConfig, random_scene, random_scenes
from pushdata import get_shape
from pushdata.errors import ConfigError, TaskError
from pushdata.planar import body_to_world
from pushdata.tasks import DEFAULT_WORKSPACE

COARSE = FieldConfig(resolution=0.01, headings=16)


def test_scenes_are_seeded_solvable_and_blocked() -> None:
    shape = get_shape("L")
    scenes = random_scenes(shape, 3, seed=7, field=COARSE)
    assert scenes == random_scenes(shape, 3, seed=7, field=COARSE)  # the same seed, the same scenes
    assert random_scene(shape, 7, 2, field=COARSE) == scenes[2]  # scene i does not depend on how many
    assert scenes != random_scenes(shape, 3, seed=8, field=COARSE)
    for task in scenes:
        assert 1 <= len(task.obstacles) <= 4
        field = task_field(task, shape, COARSE, DEFAULT_WORKSPACE)
        assert field.reachable(task.start) and field.config.margin == COARSE.margin
        start = torch.tensor([task.start], dtype=torch.float64)
        assert float(field.detour_torch(start)[0]) >= SceneConfig().min_detour  # the boxes are in the way
        for key in ("start", "goal"):
            footprint = Polygon(body_to_world(shape.polygon_body, getattr(task, key)))
            assert all(footprint.distance(box.footprint()) >= 0.039 for box in task.obstacles)


def test_impossible_scene_settings_say_so() -> None:
    with pytest.raises(ConfigError, match="min_boxes"):
        SceneConfig(min_boxes=0)
    walls = SceneConfig(wall_length=(0.6, 0.6), wall_width=(0.3, 0.3), max_tries=5)
    with pytest.raises(TaskError, match="no solvable scene"):
        random_scene(get_shape("U"), 0, 0, walls, field=COARSE)

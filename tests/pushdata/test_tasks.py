"""Tasks (plain data in pushdata, no torch): built-in files, registry, TOML/JSON round trips, clear errors."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import Polygon

from pushdata import PushctlError, get_shape, list_shapes
from pushdata.errors import ConfigError
from pushdata.sim.scene import MAX_BOX_SIDE, Box
from pushdata.tasks import (
    DEFAULT_WORKSPACE,
    Task,
    TaskError,
    get_task,
    list_tasks,
    load_task,
    register_task,
    save_task,
)
from pushdata.tasks import registry as registry_module

WORKSPACE_LOW, WORKSPACE_HIGH = DEFAULT_WORKSPACE.low, DEFAULT_WORKSPACE.high

GOOD = """
name = "mine"
description = "a user task"
start = [0.5, -0.1, 0]
goal = [0.6, 0.1, 1.0]
max_steps = 12
tolerance = 0.03

[[obstacles]]
centre = [0.55, 0.0]
size = [0.02, 0.02]
yaw = 0.3
"""


def write(tmp_path: Path, text: str, name: str = "task.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_the_three_paper_tasks_are_registered() -> None:
    assert {"forward", "rotate", "obstacle"} <= set(list_tasks())
    assert list_tasks("rot*") == ["rotate"]
    forward = get_task("forward")
    assert math.dist(forward.start[:2], forward.goal[:2]) == pytest.approx(0.3)
    assert forward.start[2] == forward.goal[2] == 0.0
    rotate = get_task("rotate")
    assert rotate.goal[2] - rotate.start[2] == pytest.approx(math.pi / 2)
    assert len(get_task("obstacle").obstacles) == 1


@pytest.mark.parametrize("name", ["forward", "rotate", "obstacle"])
def test_builtin_tasks_lie_well_inside_the_workspace_and_fit_every_shape(name: str) -> None:
    task = get_task(name)
    assert task.tolerance == 0.05
    for pose in (task.start, task.goal):
        assert WORKSPACE_LOW[0] + 0.1 <= pose[0] <= WORKSPACE_HIGH[0] - 0.1
        assert WORKSPACE_LOW[1] + 0.1 <= pose[1] <= WORKSPACE_HIGH[1] - 0.1
    for shape in list_shapes():
        task.check_shape(get_shape(shape))  # start and goal footprints clear of the obstacles


@pytest.mark.parametrize("shape_name", ["U", "L", "M"])
def test_obstacle_task_blocks_the_straight_path_but_not_the_way_round(shape_name: str) -> None:
    """Sliding the shape straight from start to goal hits the box; sliding it along x = 0.63 does not."""
    task, shape = get_task("obstacle"), get_shape(shape_name)
    box = Polygon(task.obstacles[0].corners())

    def hits(x: float) -> bool:
        ys = np.linspace(task.start[1], task.goal[1], 81)
        return any(Polygon(shape.polygon_body + [x, y]).intersects(box) for y in ys)

    assert task.start[0] == task.goal[0] and task.start[2] == task.goal[2] == 0.0
    assert hits(task.start[0])
    assert not hits(0.63) and 0.63 < WORKSPACE_HIGH[0] - 0.1


@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_round_trip_through_files(tmp_path: Path, suffix: str) -> None:
    task = load_task(write(tmp_path, GOOD.replace("a user task", 'pousser l\'objet \\"vite\\" \u2192 \U0001F680')))
    assert task.description == 'pousser l\'objet "vite" \u2192 \U0001F680'
    assert task.obstacles == (Box(centre=(0.55, 0.0), size=(0.02, 0.02), yaw=0.3),)
    assert Task.from_dict(task.to_dict()) == task
    path = save_task(task, tmp_path / f"copy{suffix}")
    assert load_task(path) == task
    assert get_task(str(path)) == task  # a path works wherever a name does
    for name in list_tasks():
        builtin = get_task(name)
        assert load_task(save_task(builtin, tmp_path / f"{name}{suffix}")) == builtin


def test_register_a_user_task_and_duplicates_are_refused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    list_tasks()  # load the built-ins, then register into a copy that the test throws away
    monkeypatch.setattr(registry_module, "_REGISTRY", dict(registry_module._REGISTRY))
    task = load_task(write(tmp_path, GOOD.replace('"mine"', '"mine-registered"')))
    register_task(task)
    assert get_task("mine-registered") == task
    with pytest.raises(TaskError, match="already registered"):
        register_task(task)


def test_unknown_task_name_suggests_close_names() -> None:
    with pytest.raises(TaskError, match="Did you mean 'forward'") as info:
        get_task("froward")
    assert isinstance(info.value, PushctlError)


BAD_FILES = [
    (GOOD.replace('start = [0.5, -0.1, 0]\n', ''), r"missing required key\(s\) \['start'\]"),
    (GOOD.replace("max_steps", "max_step"), r"unknown key\(s\) 'max_step' \(did you mean 'max_steps'\?\)"),
    (GOOD.replace("[0.6, 0.1, 1.0]", "[0.95, 0.1, 1.0]"),
     r"goal position \(0\.950, 0\.100\) m is outside the workspace"),
    (GOOD.replace("[0.6, 0.1, 1.0]", '"north"'), r"goal must be a list of 3 numbers"),
    (GOOD.replace("[0.6, 0.1, 1.0]", "[0.6, 0.1]"), r"goal must be a list of 3 numbers"),
    (GOOD.replace("[0.6, 0.1, 1.0]", '[0.6, "a", 1.0]'), r"goal must be a number, got 'a'"),
    (GOOD.replace("max_steps = 12", "max_steps = 1.5"), r"max_steps=1\.5 must be an integer"),
    (GOOD.replace("max_steps = 12", "max_steps = true"), r"max_steps=True must be an integer"),
    (GOOD.replace("tolerance = 0.03", "tolerance = -1"), r"tolerance=-1\.0 m must be in"),
    (GOOD.replace("size = [0.02, 0.02]", "size = [0.02, 0]"), r"obstacle 0: obstacle size \[0\.02, 0\.0\]"),
    (GOOD.replace("centre = [0.55, 0.0]", "centre = [0.5, -0.1]"), r"start position lies inside obstacle 0"),
    (GOOD.replace("yaw = 0.3", "colour = 'red'"), r"obstacle 0: unknown key\(s\) 'colour'"),
    (GOOD.replace("name = ", "name == "), r"is not valid TOML"),
    (GOOD.replace('name = "mine"', "name = 3"), r"task name must be a non-empty string"),
]


@pytest.mark.parametrize(("text", "message"), BAD_FILES)
def test_bad_task_files_give_clear_errors(tmp_path: Path, text: str, message: str) -> None:
    path = write(tmp_path, text)
    with pytest.raises(TaskError, match=message) as info:
        load_task(path)
    assert str(path) in str(info.value)  # the message names the file


def test_bad_paths_and_formats(tmp_path: Path) -> None:
    with pytest.raises(TaskError, match="does not exist"):
        load_task(tmp_path / "nope.toml")
    with pytest.raises(TaskError, match=r"must end in \.toml or \.json"):
        load_task(write(tmp_path, GOOD, "task.yaml"))
    with pytest.raises(TaskError, match="not valid JSON"):
        load_task(write(tmp_path, "{", "task.json"))
    with pytest.raises(TaskError, match="must be a table"):
        load_task(write(tmp_path, json.dumps([1, 2]), "task.json"))


def test_check_shape_refuses_a_start_overlapping_an_obstacle() -> None:
    task = Task("tight", start=(0.5, 0.0, 0.0), goal=(0.5, 0.2, 0.0),
                obstacles=(Box(centre=(0.58, 0.0), size=(0.04, 0.04)),))
    with pytest.raises(TaskError, match="overlaps obstacle 0"):
        task.check_shape(get_shape("M"))  # the M is 0.18 m wide: its side reaches x = 0.59


def test_one_box_rule_for_tasks_and_the_simulator() -> None:
    """Sides in (0, 1] m everywhere; a 0.8 m wall (refused by tasks before the two box types merged) is fine."""
    wall = Task("wall", start=(0.4, -0.2, 0.0), goal=(0.4, 0.2, 0.0),
                obstacles=(Box(centre=(0.7, 0.0), size=(0.04, 0.8)),))
    assert wall.obstacles[0].size == (0.04, 0.8) and MAX_BOX_SIDE == 1.0
    with pytest.raises(ConfigError, match=r"obstacle size \[1\.5, 0\.1\] must be two side lengths in \(0, 1\]"):
        Box(centre=(0.5, 0.0), size=(1.5, 0.1))
    assert Box((0.5, 0.0), (0.1, 0.1), yaw=4.0).yaw == pytest.approx(4.0 - 2 * math.pi)
    assert Box((0.5, 0.0), (0.1, 0.1)).inflated(0.01).size == pytest.approx((0.12, 0.12))


def test_pushcontrol_keeps_re_exporting_the_task_api() -> None:
    import pushcontrol
    import pushdata.errors
    from pushcontrol import tasks as control_tasks

    assert pushcontrol.Task is Task and pushcontrol.get_task is get_task and pushcontrol.Obstacle is Box
    assert pushcontrol.TaskError is TaskError is pushdata.errors.TaskError and issubclass(TaskError, PushctlError)
    assert (control_tasks.WORKSPACE_LOW, control_tasks.WORKSPACE_HIGH) == (WORKSPACE_LOW, WORKSPACE_HIGH)


def test_tasks_load_without_torch() -> None:
    import subprocess
    import sys

    code = ("import sys, pushdata.tasks as t; t.get_task('obstacle'); "
            "assert 'torch' not in sys.modules and 'pybullet' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)

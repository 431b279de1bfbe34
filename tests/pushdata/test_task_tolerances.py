"""Precise goals: a task's optional position and angle tolerances, in files and in the success rule."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from pushdata import get_shape
from pushdata.errors import TaskError
from pushdata.tasks import Task, get_task, load_task, save_task


def _task(**changes: object) -> Task:
    return Task(name="p", start=(0.55, -0.15, 0.0), goal=(0.55, 0.15, 0.0), **changes)  # type: ignore[arg-type]


def test_the_paper_rule_is_the_default() -> None:
    cloud = get_shape("U").cloud_body
    loose = _task()
    assert not loose.precise
    assert loose.reached(cloud, (0.55, 0.12, 0.2))  # 3 cm and 11 degrees off: within 5 cm of mean distance
    assert not loose.reached(cloud, (0.55, 0.05, 0.0))


def test_a_precise_goal_needs_both_position_and_angle() -> None:
    cloud = get_shape("U").cloud_body
    precise = _task(position_tolerance=0.01, angle_tolerance=5.0)
    assert precise.precise
    assert precise.reached(cloud, (0.555, 0.155, math.radians(4.0)))
    assert not precise.reached(cloud, (0.55, 0.13, 0.0))  # 2 cm off
    assert not precise.reached(cloud, (0.55, 0.15, math.radians(6.0)))  # 6 degrees off
    assert not precise.reached(cloud, (0.55, 0.15, math.radians(-6.0)))
    assert precise.describe_tolerance() == "5 cm, position 1 cm, angle 5 deg"


@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_tolerances_round_trip_through_files(tmp_path: Path, suffix: str) -> None:
    task = _task(position_tolerance=0.01, angle_tolerance=5.0)
    assert Task.from_dict(task.to_dict()) == task
    assert load_task(save_task(task, tmp_path / f"p{suffix}")) == task
    assert "position_tolerance" not in _task().to_dict()  # unset: left out, old files stay byte-identical
    assert get_task("precise_forward").position_tolerance == 0.01


@pytest.mark.parametrize(("key", "value", "match"), [
    ("position_tolerance", -0.01, r"position_tolerance=-0.01 m must be in \(0, 0.5\]"),
    ("angle_tolerance", 0.0, r"angle_tolerance=0.0 degrees must be in \(0, 180\]"),
    ("angle_tolerance", "5", "must be a number"),
    ("position_tolerance", True, "must be a number"),
])
def test_bad_tolerances_are_refused(key: str, value: object, match: str) -> None:
    with pytest.raises(TaskError, match=match):
        _task(**{key: value})


def test_a_misspelt_key_suggests_the_right_one() -> None:
    data = _task().to_dict() | {"angle_tolerence": 5.0}
    with pytest.raises(TaskError, match="did you mean 'angle_tolerance'"):
        Task.from_dict(data)

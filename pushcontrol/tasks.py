"""Pushing tasks, re-exported from :mod:`pushdata.tasks` (tasks are plain data, readable without torch).

``Obstacle`` is :class:`pushdata.sim.scene.Box`, the one box type of the simulator, the tasks and the costs.
``WORKSPACE_LOW`` / ``WORKSPACE_HIGH`` are the corners of :data:`pushdata.tasks.DEFAULT_WORKSPACE`.
"""

from __future__ import annotations

from pushdata.errors import TaskError
from pushdata.sim.scene import Box
from pushdata.tasks import DEFAULT_WORKSPACE, Task, get_task, list_tasks, load_task, register_task, save_task

__all__ = [
    "Obstacle",
    "Task",
    "TaskError",
    "WORKSPACE_LOW",
    "WORKSPACE_HIGH",
    "load_task",
    "save_task",
    "get_task",
    "list_tasks",
    "register_task",
]

Obstacle = Box
"""The box type of task obstacles: :class:`pushdata.sim.scene.Box`."""
WORKSPACE_LOW: tuple[float, float] = DEFAULT_WORKSPACE.low
"""``(x, y)`` lower corner (m) of the region the object's centre must stay in (the simulator's default)."""
WORKSPACE_HIGH: tuple[float, float] = DEFAULT_WORKSPACE.high
"""``(x, y)`` upper corner (m) of that region."""

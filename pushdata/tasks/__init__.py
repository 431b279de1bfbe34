"""Pushing tasks as plain data: start and goal poses, box obstacles, a step budget and a success tolerance.

Readable without torch, so the Gymnasium environment (:mod:`pushdata.sim.env`) and any policy can use them.
A :class:`Task` (:mod:`pushdata.tasks.task`) is a frozen dataclass stored as a small TOML (or JSON) file
(:mod:`pushdata.tasks.files`); the built-in tasks ship in ``pushdata/tasks/task_files/*.toml`` and the
registry (:mod:`pushdata.tasks.registry`) knows them by name; add your own with :func:`load_task` (or
:func:`get_task` with a path) and :func:`register_task`. A task file looks like::

    name = "obstacle"
    description = "Reach a goal behind a box, going around its +x side."
    start = [0.50, -0.20, 0.0]          # [x (m), y (m), theta (rad)], world frame
    goal = [0.50, 0.20, 0.0]
    max_steps = 80                      # pushes allowed
    tolerance = 0.05                    # success: mean cloud-point distance to the goal (m)

    [[obstacles]]                       # any number; boxes lying on the table (pushdata.sim.scene.Box)
    centre = [0.45, 0.0]                # (m), world frame
    size = [0.10, 0.06]                 # side lengths along the box's own x and y axes, each in (0, 1] m
    yaw = 0.0                           # box rotation (rad), 0 = axis-aligned

World frame: origin at the Panda's base, table surface at ``z = 0``. Start and goal centres must lie in the
simulator's workspace (:data:`DEFAULT_WORKSPACE`: x in [0.30, 0.80], y in [-0.35, 0.35]) and outside every
obstacle; obstacle centres must lie in the workspace. Whether the *shape* fits at the start and goal without
touching an obstacle depends on the shape: :meth:`Task.check_shape` tests it. Every problem is a
:class:`~pushdata.errors.TaskError` naming the file.

The three tasks of the paper (section III.D), all well inside the workspace:

========== ======================= ========================== ===========================================
name       start [x, y, theta]     goal [x, y, theta]         obstacles
========== ======================= ========================== ===========================================
forward    [0.55, -0.15, 0]        [0.55, 0.15, 0]            none (0.30 m straight ahead, along +y)
rotate     [0.55, -0.10, 0]        [0.45, 0.12, pi/2]         none (0.24 m sideways and a quarter turn)
obstacle   [0.50, -0.20, 0]        [0.50, 0.20, 0]            box 0.10 x 0.06 m at [0.45, 0.00]
========== ======================= ========================== ===========================================
"""

from pushdata.errors import TaskError
from pushdata.sim.scene import Box
from pushdata.tasks.files import TASK_SUFFIXES, load_task, save_task
from pushdata.tasks.registry import get_task, list_tasks, register_task
from pushdata.tasks.task import DEFAULT_WORKSPACE, Task

__all__ = [
    "Box",
    "DEFAULT_WORKSPACE",
    "TASK_SUFFIXES",
    "Task",
    "TaskError",
    "get_task",
    "list_tasks",
    "load_task",
    "register_task",
    "save_task",
]

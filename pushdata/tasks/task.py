"""The :class:`Task` record: start and goal poses, box obstacles, a step budget and a success tolerance.

World frame: origin at the Panda's base, table surface at ``z = 0``. Start and goal centres must lie in the
simulator's default workspace (:data:`DEFAULT_WORKSPACE`: x in [0.30, 0.80], y in [-0.35, 0.35] m) and
outside every obstacle; obstacle centres must lie in the workspace. Obstacles are
:class:`~pushdata.sim.scene.Box` es (sides in ``(0, 1]`` m, the one box rule). Whether the *shape* fits at
the start and goal without touching an obstacle depends on the shape: :meth:`Task.check_shape` tests it.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from pushdata.errors import ConfigError, TaskError
from pushdata.planar import body_to_world, mean_point_distance, wrap_angle
from pushdata.shapes.shape import Shape
from pushdata.sim.config import SimConfig
from pushdata.sim.scene import Box, Workspace

__all__ = ["Task", "DEFAULT_WORKSPACE", "TASK_KEYS", "OBSTACLE_KEYS"]

DEFAULT_WORKSPACE: Workspace = SimConfig().workspace
"""The region (m) the object's centre must stay in: the simulator's default workspace."""

TASK_KEYS = ("name", "description", "start", "goal", "obstacles", "max_steps", "tolerance", "position_tolerance",
             "angle_tolerance")
"""Keys of a task file (and of :meth:`Task.to_dict`), in file order; the last two are optional."""
_OPTIONAL = ("position_tolerance", "angle_tolerance")  # left out of to_dict when unset (None)
OBSTACLE_KEYS = ("centre", "size", "yaw")
"""Keys of one ``[[obstacles]]`` table."""
_REQUIRED = ("name", "start", "goal")


@dataclass(frozen=True)
class Task:
    """A pushing task.

    Args:
        name: identifier (used by :func:`~pushdata.tasks.get_task` and in results).
        start: ``[x, y, theta]`` start pose of the body frame in the world frame (m, m, rad).
        goal: ``[x, y, theta]`` goal pose (m, m, rad).
        obstacles: boxes the object must not touch (:class:`~pushdata.sim.scene.Box`).
        max_steps: step budget (number of pushes) before the run counts as failed.
        tolerance: success when the mean cloud-point distance to the goal is at most this (m), the paper's rule.
        description: one sentence for humans.
        position_tolerance: if set, success also needs the centroid within this distance (m) of the goal's.
        angle_tolerance: if set, success also needs the heading within this many **degrees** of the goal's.
            A precise goal sets both (e.g. 0.01 m and 5 degrees); see :meth:`reached`.

    Raises:
        TaskError: any value of the wrong type or out of range, a pose outside the workspace or inside a box.
    """

    name: str
    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    obstacles: tuple[Box, ...] = ()
    max_steps: int = 50
    tolerance: float = 0.05
    description: str = ""
    position_tolerance: float | None = None
    angle_tolerance: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise TaskError(f"task name must be a non-empty string, got {self.name!r}.")
        where = f"task {self.name!r}"
        if not isinstance(self.description, str):
            raise TaskError(f"{where}: description must be a string, got {self.description!r}.")
        for key in ("start", "goal"):
            pose = _pose(f"{where}: {key}", getattr(self, key))
            object.__setattr__(self, key, pose)
            if not DEFAULT_WORKSPACE.contains(pose[:2]):
                raise TaskError(f"{where}: {key} position ({pose[0]:.3f}, {pose[1]:.3f}) m is outside the workspace "
                                f"{DEFAULT_WORKSPACE.describe()}; move it inside.")
        obstacles = tuple(self.obstacles)
        if not all(isinstance(o, Box) for o in obstacles):
            raise TaskError(f"{where}: obstacles must be Box objects (use Task.from_dict for dicts).")
        for i, obstacle in enumerate(obstacles):
            if not DEFAULT_WORKSPACE.contains(obstacle.centre):
                raise TaskError(f"{where}: obstacle {i} centre {list(obstacle.centre)} is outside the workspace.")
            for key in ("start", "goal"):
                if obstacle.contains(getattr(self, key)[:2]):
                    raise TaskError(f"{where}: the {key} position lies inside obstacle {i}; move one of them.")
        object.__setattr__(self, "obstacles", obstacles)
        if isinstance(self.max_steps, bool) or not isinstance(self.max_steps, (int, np.integer)) \
                or not 1 <= int(self.max_steps) <= 100_000:
            raise TaskError(f"{where}: max_steps={self.max_steps!r} must be an integer in [1, 100000].")
        object.__setattr__(self, "max_steps", int(self.max_steps))
        tolerance = _number(f"{where}: tolerance", self.tolerance)
        if not 0.0 < tolerance <= 0.5:
            raise TaskError(f"{where}: tolerance={tolerance!r} m must be in (0, 0.5].")
        object.__setattr__(self, "tolerance", tolerance)
        for key, unit, top in (("position_tolerance", "m", 0.5), ("angle_tolerance", "degrees", 180.0)):
            value = getattr(self, key)
            if value is None:
                continue
            number = _number(f"{where}: {key}", value)
            if not 0.0 < number <= top:
                raise TaskError(f"{where}: {key}={value!r} {unit} must be in (0, {top:g}] (or left out).")
            object.__setattr__(self, key, number)

    @property
    def precise(self) -> bool:
        """Whether the task sets a position or angle tolerance on top of the paper's rule."""
        return self.position_tolerance is not None or self.angle_tolerance is not None

    def reached(self, cloud_body: Any, state: Any) -> bool:
        """Whether a pose ``state`` ``(3,)`` meets the task's success rule.

        Always: the mean distance of ``cloud_body`` ``(N, 2)`` placed at ``state`` and at the goal is at most
        :attr:`tolerance` (the paper's rule, the only one by default). With :attr:`position_tolerance`: also the
        centroid within it of the goal's; with :attr:`angle_tolerance`: also the heading within it (degrees).
        """
        pose = np.asarray(state, dtype=float).reshape(3)
        goal = np.asarray(self.goal, dtype=float)
        if float(mean_point_distance(cloud_body, pose, goal)) > self.tolerance:
            return False
        if self.position_tolerance is not None and float(np.hypot(*(pose[:2] - goal[:2]))) > self.position_tolerance:
            return False
        if self.angle_tolerance is not None and \
                math.degrees(abs(float(wrap_angle(pose[2] - goal[2])))) > self.angle_tolerance:
            return False
        return True

    def describe_tolerance(self) -> str:
        """The success rule in words, e.g. ``"5 cm"`` or ``"5 cm, 1 cm, 5 deg"`` (point, position, angle)."""
        parts = [f"{self.tolerance * 100:g} cm"]
        if self.position_tolerance is not None:
            parts.append(f"position {self.position_tolerance * 100:g} cm")
        if self.angle_tolerance is not None:
            parts.append(f"angle {self.angle_tolerance:g} deg")
        return ", ".join(parts)

    def check_shape(self, shape: Shape) -> None:
        """Raise :class:`TaskError` when ``shape`` at the start or goal pose overlaps an obstacle."""
        from shapely.geometry import Polygon

        for key in ("start", "goal"):
            pose = np.array(getattr(self, key))
            footprint = Polygon(body_to_world(shape.polygon_body, pose))
            for i, obstacle in enumerate(self.obstacles):
                if footprint.intersects(obstacle.footprint()):
                    raise TaskError(
                        f"task {self.name!r}: shape {shape.name!r} at the {key} pose {list(pose)} overlaps "
                        f"obstacle {i} {obstacle.to_dict()}; move the pose or the obstacle."
                    )

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON/TOML dict; :meth:`from_dict` inverts it exactly."""
        return {
            "name": self.name,
            "description": self.description,
            "start": list(self.start),
            "goal": list(self.goal),
            "max_steps": self.max_steps,
            "tolerance": self.tolerance,
            "obstacles": [o.to_dict() for o in self.obstacles],
            **{key: getattr(self, key) for key in _OPTIONAL if getattr(self, key) is not None},
        }

    @classmethod
    def from_dict(cls, data: Any, source: str = "task dict") -> Task:
        """Build a task from a dict (the contents of a task file).

        Args:
            data: keys ``name``, ``start``, ``goal`` (required), ``description``, ``obstacles``,
                ``max_steps``, ``tolerance``, ``position_tolerance`` (m), ``angle_tolerance`` (degrees).
            source: where the dict came from, quoted in error messages (e.g. the file path).

        Raises:
            TaskError: missing or unknown keys, values of the wrong type, poses outside the workspace, ...
        """
        if not isinstance(data, dict):
            raise TaskError(f"{source}: a task must be a table/dict, got {type(data).__name__}.")
        check_keys(data, TASK_KEYS, _REQUIRED, source)
        raw_obstacles = data.get("obstacles", [])
        if not isinstance(raw_obstacles, list):
            raise TaskError(f"{source}: 'obstacles' must be a list of tables ([[obstacles]] in TOML).")
        obstacles = tuple(box_from_dict(o, f"{source}: obstacle {i}") for i, o in enumerate(raw_obstacles))
        kwargs = {k: v for k, v in data.items() if k != "obstacles"}
        try:
            return cls(obstacles=obstacles, **kwargs)
        except TaskError as exc:
            raise TaskError(f"{source}: {exc}") from exc


def box_from_dict(data: Any, where: str = "obstacle") -> Box:
    """A :class:`Box` from an ``[[obstacles]]`` table; problems are a :class:`TaskError` naming ``where``."""
    if not isinstance(data, dict):
        raise TaskError(f"{where} must be a table with keys {list(OBSTACLE_KEYS)}, got {data!r}.")
    check_keys(data, OBSTACLE_KEYS, ("centre", "size"), where)
    try:
        return Box(centre=data["centre"], size=data["size"], yaw=data.get("yaw", 0.0))
    except ConfigError as exc:
        raise TaskError(f"{where}: {exc}") from exc


def check_keys(data: dict[str, Any], known: tuple[str, ...], required: tuple[str, ...], where: str) -> None:
    """:class:`TaskError` for missing or unknown keys, with "did you mean" hints."""
    missing = [k for k in required if k not in data]
    if missing:
        raise TaskError(f"{where}: missing required key(s) {missing}; a task needs {list(required)}.")
    unknown = sorted(set(data) - set(known))
    if unknown:
        hints = []
        for key in unknown:
            close = difflib.get_close_matches(key, known, n=1, cutoff=0.6)
            hints.append(repr(key) + (f" (did you mean {close[0]!r}?)" if close else ""))
        raise TaskError(f"{where}: unknown key(s) {', '.join(hints)}; valid keys: {list(known)}.")


def _number(what: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TaskError(f"{what} must be a number, got {value!r} ({type(value).__name__}).")
    if not math.isfinite(float(value)):
        raise TaskError(f"{what} must be finite, got {value!r}.")
    return float(value)


def _pose(what: str, value: Any) -> tuple[float, float, float]:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 3:
        raise TaskError(f"{what} must be a list of 3 numbers [x (m), y (m), theta (rad)], got {value!r}.")
    x, y, theta = (_number(what, v) for v in value)
    return x, y, float(wrap_angle(theta))

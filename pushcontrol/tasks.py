"""Pushing tasks as data: start and goal poses, box obstacles, a step budget and a success tolerance.

A :class:`Task` is a frozen dataclass stored as a small TOML (or JSON) file. The built-in tasks ship in
``pushcontrol/task_files/*.toml``; add your own with :func:`load_task` (or :func:`get_task` with a path) and
:func:`register_task`. A task file looks like::

    name = "obstacle"
    description = "Reach a goal behind a box, going around its +x side."
    start = [0.50, -0.20, 0.0]          # [x (m), y (m), theta (rad)], world frame
    goal = [0.50, 0.20, 0.0]
    max_steps = 80                      # pushes allowed
    tolerance = 0.05                    # success: mean cloud-point distance to the goal (m)

    [[obstacles]]                       # any number; boxes lying on the table
    centre = [0.45, 0.0]                # (m), world frame
    size = [0.10, 0.06]                 # side lengths along the box's own x and y axes (m)
    yaw = 0.0                           # box rotation (rad), 0 = axis-aligned

World frame: origin at the Panda's base, table surface at ``z = 0``. Start and goal centres must lie in the
simulator's workspace (``SimConfig().workspace_low .. workspace_high``: x in [0.30, 0.80], y in [-0.35, 0.35]
by default) and outside every obstacle; obstacle centres must lie in the workspace. Whether the *shape* fits
at the start and goal without touching an obstacle depends on the shape: :meth:`Task.check_shape` tests it.

The three tasks of the paper (section III.D), all well inside the workspace:

========== ======================= ========================== ===========================================
name       start [x, y, theta]     goal [x, y, theta]         obstacles
========== ======================= ========================== ===========================================
forward    [0.55, -0.15, 0]        [0.55, 0.15, 0]            none (0.30 m straight ahead, along +y)
rotate     [0.55, -0.10, 0]        [0.45, 0.12, pi/2]         none (0.24 m sideways and a quarter turn)
obstacle   [0.50, -0.20, 0]        [0.50, 0.20, 0]            box 0.10 x 0.06 m at [0.45, 0.00]
========== ======================= ========================== ===========================================
"""

from __future__ import annotations

import fnmatch
import json
import math
import sys
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from pushcontrol.errors import TaskError
from pushdata.errors import unknown_name_message
from pushdata.shapes import Shape
from pushdata.shapes.polygon import wrap_angle
from pushdata.sim.config import SimConfig

__all__ = [
    "Obstacle",
    "Task",
    "WORKSPACE_LOW",
    "WORKSPACE_HIGH",
    "load_task",
    "save_task",
    "get_task",
    "list_tasks",
    "register_task",
]

WORKSPACE_LOW: tuple[float, float] = SimConfig().workspace_low
"""``(x, y)`` lower corner (m) of the region the object's centre must stay in (the simulator's default)."""
WORKSPACE_HIGH: tuple[float, float] = SimConfig().workspace_high
"""``(x, y)`` upper corner (m) of that region."""

_TASK_KEYS = ("name", "description", "start", "goal", "obstacles", "max_steps", "tolerance")
_REQUIRED = ("name", "start", "goal")
_OBSTACLE_KEYS = ("centre", "size", "yaw")


@dataclass(frozen=True)
class Obstacle:
    """A box lying on the table (the pushed object must not touch it).

    Args:
        centre: ``(x, y)`` of the box centre in the world frame (m).
        size: ``(sx, sy)`` side lengths (m) along the box's own axes, each in ``(0, 0.5]``.
        yaw: rotation of the box (rad) about ``z``; 0 means axis-aligned.
    """

    centre: tuple[float, float]
    size: tuple[float, float]
    yaw: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", _pair("obstacle centre", self.centre))
        object.__setattr__(self, "size", _pair("obstacle size", self.size))
        object.__setattr__(self, "yaw", _number("obstacle yaw", self.yaw))
        if not all(0.0 < s <= 0.5 for s in self.size):
            raise TaskError(f"obstacle size {list(self.size)} must be positive side lengths of at most 0.5 m.")

    def corners(self) -> np.ndarray:
        """``(4, 2)`` corners in the world frame (m), counter-clockwise."""
        half = np.array(self.size) / 2.0
        local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * half
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return local @ np.array([[c, s], [-s, c]]) + np.array(self.centre)

    def contains(self, point_world: Any) -> bool:
        """True when the world point ``(2,)`` lies inside (or on) the box."""
        d = np.asarray(point_world, dtype=float) - np.array(self.centre)
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        local = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
        return bool(np.all(np.abs(local) <= np.array(self.size) / 2.0))

    def to_dict(self) -> dict[str, Any]:
        """``{"centre": [x, y], "size": [sx, sy], "yaw": yaw}``."""
        return {"centre": list(self.centre), "size": list(self.size), "yaw": self.yaw}

    @classmethod
    def from_dict(cls, data: Any, where: str = "obstacle") -> Obstacle:
        """Inverse of :meth:`to_dict`; ``where`` names the obstacle in error messages."""
        if not isinstance(data, dict):
            raise TaskError(f"{where} must be a table with keys {list(_OBSTACLE_KEYS)}, got {data!r}.")
        _check_keys(data, _OBSTACLE_KEYS, ("centre", "size"), where)
        try:
            return cls(centre=data["centre"], size=data["size"], yaw=data.get("yaw", 0.0))
        except TaskError as exc:
            raise TaskError(f"{where}: {exc}") from exc


@dataclass(frozen=True)
class Task:
    """A pushing task.

    Args:
        name: identifier (used by :func:`get_task` and in results).
        start: ``[x, y, theta]`` start pose of the body frame in the world frame (m, m, rad).
        goal: ``[x, y, theta]`` goal pose (m, m, rad).
        obstacles: boxes the object must not touch.
        max_steps: step budget (number of pushes) before the run counts as failed.
        tolerance: success when the mean cloud-point distance to the goal is at most this (m).
        description: one sentence for humans.
    """

    name: str
    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    obstacles: tuple[Obstacle, ...] = ()
    max_steps: int = 50
    tolerance: float = 0.05
    description: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise TaskError(f"task name must be a non-empty string, got {self.name!r}.")
        where = f"task {self.name!r}"
        if not isinstance(self.description, str):
            raise TaskError(f"{where}: description must be a string, got {self.description!r}.")
        for key in ("start", "goal"):
            pose = _pose(f"{where}: {key}", getattr(self, key))
            object.__setattr__(self, key, pose)
            if not _in_workspace(pose[:2]):
                raise TaskError(
                    f"{where}: {key} position ({pose[0]:.3f}, {pose[1]:.3f}) m is outside the workspace "
                    f"x in [{WORKSPACE_LOW[0]}, {WORKSPACE_HIGH[0]}], y in [{WORKSPACE_LOW[1]}, "
                    f"{WORKSPACE_HIGH[1]}] m; move it inside."
                )
        obstacles = tuple(self.obstacles)
        if not all(isinstance(o, Obstacle) for o in obstacles):
            raise TaskError(f"{where}: obstacles must be Obstacle objects (use Task.from_dict for dicts).")
        for i, obstacle in enumerate(obstacles):
            if not _in_workspace(obstacle.centre):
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

    def check_shape(self, shape: Shape) -> None:
        """Raise :class:`TaskError` when ``shape`` at the start or goal pose overlaps an obstacle."""
        from shapely.geometry import Polygon

        for key in ("start", "goal"):
            pose = np.array(getattr(self, key))
            c, s = math.cos(pose[2]), math.sin(pose[2])
            footprint = Polygon(shape.polygon_body @ np.array([[c, s], [-s, c]]) + pose[:2])
            for i, obstacle in enumerate(self.obstacles):
                if footprint.intersects(Polygon(obstacle.corners())):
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
        }

    @classmethod
    def from_dict(cls, data: Any, source: str = "task dict") -> Task:
        """Build a task from a dict (the contents of a task file).

        Args:
            data: keys ``name``, ``start``, ``goal`` (required), ``description``, ``obstacles``,
                ``max_steps``, ``tolerance``.
            source: where the dict came from, quoted in error messages (e.g. the file path).

        Raises:
            TaskError: missing or unknown keys, values of the wrong type, poses outside the workspace, ...
        """
        if not isinstance(data, dict):
            raise TaskError(f"{source}: a task must be a table/dict, got {type(data).__name__}.")
        _check_keys(data, _TASK_KEYS, _REQUIRED, source)
        raw_obstacles = data.get("obstacles", [])
        if not isinstance(raw_obstacles, list):
            raise TaskError(f"{source}: 'obstacles' must be a list of tables ([[obstacles]] in TOML).")
        obstacles = tuple(Obstacle.from_dict(o, f"{source}: obstacle {i}") for i, o in enumerate(raw_obstacles))
        kwargs = {k: v for k, v in data.items() if k != "obstacles"}
        try:
            return cls(obstacles=obstacles, **kwargs)
        except TaskError as exc:
            raise TaskError(f"{source}: {exc}") from exc


# ---------------------------------------------------------------------- files
def load_task(path: str | Path) -> Task:
    """Read a task from a ``.toml`` or ``.json`` file (see the module docstring for the format)."""
    path = Path(path)
    if not path.is_file():
        raise TaskError(f"task file {str(path)!r} does not exist.")
    suffix = path.suffix.lower()
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise TaskError(f"task file {str(path)!r} could not be read: {exc}.") from exc
    if suffix == ".toml":
        tomllib = _tomllib()
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise TaskError(f"task file {str(path)!r} is not valid TOML: {exc}.") from exc
    elif suffix == ".json":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise TaskError(f"task file {str(path)!r} is not valid JSON: {exc}.") from exc
    else:
        raise TaskError(f"task file {str(path)!r} must end in .toml or .json.")
    return Task.from_dict(data, source=f"task file {str(path)!r}")


def save_task(task: Task, path: str | Path) -> Path:
    """Write ``task`` to ``path`` as TOML (``.toml``) or JSON (``.json``); :func:`load_task` reads it back."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".json":
        path.write_text(json.dumps(task.to_dict(), indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
    elif suffix == ".toml":
        path.write_text(_to_toml(task.to_dict()), encoding="utf-8")
    else:
        raise TaskError(f"task file {str(path)!r} must end in .toml or .json.")
    return path


def _to_toml(data: dict[str, Any]) -> str:
    """The (flat) task dict as TOML; floats use ``repr`` so they read back bit for bit."""
    lines = [f"{key} = {_toml_value(data[key])}" for key in _TASK_KEYS if key != "obstacles"]
    for obstacle in data["obstacles"]:
        lines += ["", "[[obstacles]]"] + [f"{k} = {_toml_value(v)}" for k, v in obstacle.items()]
    return "\n".join(lines) + "\n"


def _toml_value(value: Any) -> str:
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)  # such a JSON string is a valid TOML basic string
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return repr(value)


def _tomllib() -> Any:
    if sys.version_info >= (3, 11):
        import tomllib

        return tomllib
    try:
        import tomli

        return tomli
    except ImportError as exc:  # pragma: no cover - python 3.10 only
        from pushdata.errors import MissingDependencyError

        raise MissingDependencyError("reading TOML task files on Python 3.10 needs tomli: pip install tomli") from exc


# ---------------------------------------------------------------------- registry
_REGISTRY: dict[str, Task] = {}
_BUILTINS_LOADED = False


def _load_builtins() -> None:
    global _BUILTINS_LOADED
    if _BUILTINS_LOADED:
        return
    _BUILTINS_LOADED = True
    folder = resources.files("pushcontrol") / "task_files"
    for entry in sorted(folder.iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml"):
            with resources.as_file(entry) as file_path:
                register_task(load_task(file_path))


def register_task(task: Task) -> Task:
    """Add ``task`` to the registry under ``task.name``; a name already taken is a :class:`TaskError`."""
    _load_builtins()
    if task.name in _REGISTRY:
        raise TaskError(f"a task named {task.name!r} is already registered; pick another name.")
    _REGISTRY[task.name] = task
    return task


def list_tasks(pattern: str = "*") -> list[str]:
    """Sorted names of the registered tasks matching the fnmatch ``pattern``."""
    _load_builtins()
    return sorted(name for name in _REGISTRY if fnmatch.fnmatch(name, pattern))


def get_task(spec: str | Path) -> Task:
    """A registered task by name (``"forward"``, ``"rotate"``, ``"obstacle"``) or a task file path."""
    _load_builtins()
    text = str(spec)
    if text in _REGISTRY:
        return _REGISTRY[text]
    if Path(text).suffix.lower() in (".toml", ".json"):
        return load_task(text)
    raise TaskError(unknown_name_message("task", text, _REGISTRY) + " Or pass a .toml or .json task file.")


# ---------------------------------------------------------------------- validation helpers
def _check_keys(data: dict[str, Any], known: tuple[str, ...], required: tuple[str, ...], where: str) -> None:
    import difflib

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


def _numbers(what: str, value: Any, count: int, unit: str) -> tuple[float, ...]:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != count:
        raise TaskError(f"{what} must be a list of {count} numbers {unit}, got {value!r}.")
    return tuple(_number(what, v) for v in value)


def _pair(what: str, value: Any) -> tuple[float, float]:
    x, y = _numbers(what, value, 2, "[x, y] in metres")
    return x, y


def _pose(what: str, value: Any) -> tuple[float, float, float]:
    x, y, theta = _numbers(what, value, 3, "[x (m), y (m), theta (rad)]")
    return x, y, float(wrap_angle(theta))


def _in_workspace(xy: Any) -> bool:
    return bool(WORKSPACE_LOW[0] <= xy[0] <= WORKSPACE_HIGH[0] and WORKSPACE_LOW[1] <= xy[1] <= WORKSPACE_HIGH[1])

"""The two pieces of scene every layer shares: a :class:`Box` lying on the table and the :class:`Workspace`.

One type each, used by the simulator (physical obstacles, the workspace test after a push), the tasks (their
obstacles, where start and goal may lie), the costs (boxes inflated by a margin, the workspace term) and the
collector (pushes whose nominal outcome leaves the workspace are redrawn). Plain frozen data, numpy only;
shapely is imported only by :meth:`Box.footprint` and :meth:`Box.blocks_segment`.

World frame throughout: origin at the Panda's base, ``z`` up, table top at ``z = 0``, metres and radians.

**The size rule of a box** (one rule for task files and :meth:`PushSim.add_obstacle
<pushdata.sim.PushSim.add_obstacle>` alike): both side lengths in ``(0, MAX_BOX_SIDE]`` = ``(0, 1]`` m, the
table's own scale (0.9 x 1.2 m by default). Before the two types were merged, tasks allowed at most 0.5 m
and the simulator 1 m; the wider rule keeps every earlier task file and every earlier simulator call valid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from pushdata.errors import ConfigError
from pushdata.planar import wrap_angle

__all__ = ["Box", "Workspace", "MAX_BOX_SIDE"]

MAX_BOX_SIDE = 1.0
"""Longest allowed side (m) of a :class:`Box`."""


@dataclass(frozen=True)
class Box:
    """A box lying on the table: a rectangle of the table plane, rotated by ``yaw`` about ``z``.

    The height of a physical box is the simulator's business (:meth:`PushSim.add_box
    <pushdata.sim.PushSim.add_box>`); the box itself is its footprint.

    Args:
        centre: ``(x, y)`` of the box centre, world frame (m).
        size: ``(sx, sy)`` side lengths (m) along the box's own axes, each in ``(0, 1]`` (:data:`MAX_BOX_SIDE`).
        yaw: rotation (rad) about ``z``, 0 = axis-aligned; stored wrapped to ``(-pi, pi]``.

    Raises:
        ConfigError: values that are not finite numbers, or sides outside ``(0, 1]`` m.
    """

    centre: tuple[float, float]
    size: tuple[float, float]
    yaw: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", _pair("obstacle centre", self.centre))
        size = _pair("obstacle size", self.size)
        if not all(0.0 < s <= MAX_BOX_SIDE for s in size):
            raise ConfigError(f"obstacle size {list(size)} must be two side lengths in (0, {MAX_BOX_SIDE:g}] m.")
        object.__setattr__(self, "size", size)
        yaw = _finite("obstacle yaw", self.yaw)
        object.__setattr__(self, "yaw", yaw if -math.pi < yaw <= math.pi else float(wrap_angle(yaw)))

    def corners(self) -> np.ndarray:
        """``(4, 2)`` corners of the footprint, world frame (m), counter-clockwise."""
        half = np.array(self.size) / 2.0
        local = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]) * half
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return local @ np.array([[c, s], [-s, c]]) + np.array(self.centre)

    def contains(self, point_world: Any) -> bool:
        """True when the world point ``(2,)`` (m) lies inside (or on) the box."""
        d = np.asarray(point_world, dtype=float) - np.array(self.centre)
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        local = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
        return bool(np.all(np.abs(local) <= np.array(self.size) / 2.0))

    def inflated(self, margin: float) -> Box:
        """The box grown by ``margin`` (m) on every side (a rectangle again: the corners stay square).

        The result is cost geometry (a safety margin), so it may exceed :data:`MAX_BOX_SIDE`.
        """
        grown = object.__new__(Box)  # no size check: the rule is for boxes put on the table, not margins
        object.__setattr__(grown, "centre", self.centre)
        object.__setattr__(grown, "size", (self.size[0] + 2 * margin, self.size[1] + 2 * margin))
        object.__setattr__(grown, "yaw", self.yaw)
        return grown

    def footprint(self) -> Any:
        """The footprint as a shapely ``Polygon`` (world frame, m)."""
        from shapely.geometry import Polygon

        return Polygon(self.corners())

    def blocks_segment(self, start_xy: Any, end_xy: Any, radius: float) -> bool:
        """True when a disc of ``radius`` (m) swept from ``start_xy`` to ``end_xy`` (world, m) meets the box."""
        from shapely.geometry import LineString

        path = LineString([np.asarray(start_xy, dtype=float), np.asarray(end_xy, dtype=float)])
        return bool(self.footprint().distance(path) < radius)

    def to_dict(self) -> dict[str, Any]:
        """``{"centre": [x, y], "size": [sx, sy], "yaw": yaw}`` (plain JSON/TOML)."""
        return {"centre": list(self.centre), "size": list(self.size), "yaw": self.yaw}


@dataclass(frozen=True)
class Workspace:
    """An axis-aligned rectangle of the table plane that the object's *centre* must stay in (world frame, m).

    :attr:`SimConfig.workspace <pushdata.sim.SimConfig.workspace>` is the simulator's (x 0.30..0.80 m,
    y -0.35..0.35 m by default); the same type describes the table top (:attr:`SimConfig.table
    <pushdata.sim.SimConfig.table>`).

    Args:
        low: ``(x, y)`` lower corner (m).
        high: ``(x, y)`` upper corner (m), above ``low`` in x and y.
    """

    low: tuple[float, float]
    high: tuple[float, float]

    def __post_init__(self) -> None:
        low, high = _pair("workspace low", self.low), _pair("workspace high", self.high)
        if not (low[0] < high[0] and low[1] < high[1]):
            raise ConfigError(f"workspace low {list(low)} must be below high {list(high)} in x and y.")
        object.__setattr__(self, "low", low)
        object.__setattr__(self, "high", high)

    def contains(self, xy: Any, margin: float = 0.0) -> bool:
        """True when the point ``(2,)`` (m) lies in the rectangle shrunk by ``margin`` (m) on every side.

        Edges count as inside. A margin larger than half the rectangle leaves nothing inside.
        """
        x, y = float(xy[0]), float(xy[1])
        return bool(self.low[0] + margin <= x <= self.high[0] - margin
                    and self.low[1] + margin <= y <= self.high[1] - margin)

    def describe(self) -> str:
        """``"x in [0.3, 0.8], y in [-0.35, 0.35] m"``, for messages."""
        return f"x in [{self.low[0]}, {self.high[0]}], y in [{self.low[1]}, {self.high[1]}] m"

    def to_dict(self) -> dict[str, Any]:
        """``{"low": [x, y], "high": [x, y]}``."""
        return {"low": list(self.low), "high": list(self.high)}


def _finite(what: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ConfigError(f"{what} must be a number, got {value!r} ({type(value).__name__}).")
    if not math.isfinite(float(value)):
        raise ConfigError(f"{what} must be finite, got {value!r}.")
    return float(value)


def _pair(what: str, value: Any) -> tuple[float, float]:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2:
        raise ConfigError(f"{what} must be two numbers [x, y] in metres, got {value!r}.")
    x, y = (_finite(what, v) for v in value)
    return x, y

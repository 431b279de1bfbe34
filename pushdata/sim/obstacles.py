"""Static box obstacles on the table of :class:`pushdata.sim.PushSim`.

A :class:`BoxObstacle` is a box standing on the table (``z`` from 0 to ``height``), rotated by ``yaw`` about
the vertical axis. In PyBullet it is a static body (mass 0) with an exact box collision shape and a grey
visual shape: the pushed object collides with it like with a wall.

The rod is *not* allowed to touch an obstacle: before a push moves anything, the rod's swept path (the
rod-centre segment from the stand-off point to the end of the push, widened by the rod radius) is tested
against the footprint of every obstacle taller than the rod's lower end; a hit refuses the push with the
failure reason ``"obstacle_collision"`` and leaves the state unchanged (see :meth:`PushSim.push`). Obstacles
must be lower than the Panda's fingertips during a push, so the hand passes over them
(:func:`max_obstacle_height`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from shapely.geometry import LineString, Polygon

from pushdata.errors import ConfigError
from pushdata.shapes.polygon import wrap_angle

__all__ = ["BoxObstacle", "create_obstacle_body", "max_obstacle_height", "OBSTACLE_RGBA"]

OBSTACLE_RGBA = (0.45, 0.45, 0.48, 1.0)
"""Colour of obstacle boxes in renderings."""
_OBSTACLE_FRICTION = 0.5  # object-box friction is shape.friction * this
_FINGER_CLEARANCE = 0.005  # m between the top of an obstacle and the fingertips during a push


@dataclass(frozen=True)
class BoxObstacle:
    """A static box on the table.

    Attributes:
        centre: ``(x, y)`` of the box centre, world frame (m).
        size: ``(sx, sy)`` side lengths along the box's own axes (m).
        yaw: rotation about ``z`` (rad), wrapped to ``(-pi, pi]``.
        height: height of the box top above the table (m).
        body_id: its PyBullet body id (``-1`` for a box not in a simulator).
    """

    centre: tuple[float, float]
    size: tuple[float, float]
    yaw: float = 0.0
    height: float = 0.05
    body_id: int = -1

    @classmethod
    def checked(cls, centre_xy: Any, size_xy: Any, yaw: Any, height: Any, max_height: float) -> BoxObstacle:
        """Validate the arguments of :meth:`PushSim.add_obstacle` and build the record (``body_id=-1``).

        Raises:
            ConfigError: non-finite values, sides outside ``(0, 1]`` m, or a height outside
                ``(0, max_height]`` m.
        """
        centre = _pair("centre_xy", centre_xy)
        size = _pair("size_xy", size_xy)
        if not all(0.0 < s <= 1.0 for s in size):
            raise ConfigError(f"obstacle size_xy={list(size)} must be two side lengths in (0, 1] m.")
        yaw_value = _finite("yaw", yaw)
        height_value = _finite("height", height)
        if not 0.0 < height_value <= max_height:
            raise ConfigError(
                f"obstacle height={height_value!r} m must be in (0, {max_height:.4f}] m: taller boxes would hit "
                "the Panda's fingers during a push (raise SimConfig.pusher_height or pusher_length for more)."
            )
        return cls(centre, size, float(wrap_angle(yaw_value)), height_value)

    def corners(self) -> np.ndarray:
        """``(4, 2)`` corners of the footprint, world frame (m), counter-clockwise."""
        half = np.array(self.size) / 2.0
        local = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]) * half
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return local @ np.array([[c, s], [-s, c]]) + np.array(self.centre)

    def footprint(self) -> Polygon:
        """The footprint as a shapely polygon (world frame, m)."""
        return Polygon(self.corners())

    def blocks_segment(self, start_xy: np.ndarray, end_xy: np.ndarray, radius: float) -> bool:
        """True when a disc of ``radius`` (m) swept from ``start_xy`` to ``end_xy`` (world, m) meets the box."""
        path = LineString([np.asarray(start_xy, dtype=float), np.asarray(end_xy, dtype=float)])
        return bool(self.footprint().distance(path) < radius)

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON dict (without the body id)."""
        return {"centre": list(self.centre), "size": list(self.size), "yaw": self.yaw, "height": self.height}


def max_obstacle_height(pusher_height: float, rod_protrusion: float) -> float:
    """Tallest allowed obstacle (m): the fingertips, ``rod_protrusion`` above the rod's lower end, pass over it."""
    return float(pusher_height + rod_protrusion - _FINGER_CLEARANCE)


def create_obstacle_body(client_id: int, obstacle: BoxObstacle) -> int:
    """Create ``obstacle`` as a static box (collision and grey visual shape) in PyBullet client ``client_id``.

    Returns:
        The PyBullet body id.
    """
    import pybullet as p

    half = [obstacle.size[0] / 2.0, obstacle.size[1] / 2.0, obstacle.height / 2.0]
    collision = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client_id)
    visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=OBSTACLE_RGBA, physicsClientId=client_id)
    body = p.createMultiBody(
        baseMass=0.0, baseCollisionShapeIndex=collision, baseVisualShapeIndex=visual,
        basePosition=[obstacle.centre[0], obstacle.centre[1], obstacle.height / 2.0],
        baseOrientation=p.getQuaternionFromEuler([0.0, 0.0, obstacle.yaw]), physicsClientId=client_id,
    )
    p.changeDynamics(body, -1, lateralFriction=_OBSTACLE_FRICTION, restitution=0.0, physicsClientId=client_id)
    return body


def _finite(what: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ConfigError(f"obstacle {what} must be a number, got {value!r}.")
    if not math.isfinite(float(value)):
        raise ConfigError(f"obstacle {what} must be finite, got {value!r}.")
    return float(value)


def _pair(what: str, value: Any) -> tuple[float, float]:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2:
        raise ConfigError(f"obstacle {what} must be two numbers [x, y] in metres, got {value!r}.")
    x, y = (_finite(what, v) for v in value)
    return x, y

"""Static box obstacles on the table of :class:`pushdata.sim.PushSim`.

A :class:`BoxObstacle` is a :class:`~pushdata.sim.scene.Box` (the footprint, rotated by ``yaw`` about the
vertical axis; its size rule is the box's) standing on the table, ``z`` from 0 to ``height``. In PyBullet it is
a static body (mass 0) with an exact box collision shape and a grey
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

from pushdata.errors import ConfigError
from pushdata.sim.panda import FINGER_CLEARANCE_M
from pushdata.sim.scene import Box

__all__ = ["BoxObstacle", "create_obstacle_body", "max_obstacle_height", "OBSTACLE_RGBA"]

OBSTACLE_RGBA = (0.45, 0.45, 0.48, 1.0)
"""Colour of obstacle boxes in renderings."""
_OBSTACLE_FRICTION = 0.5  # object-box friction is shape.friction * this


@dataclass(frozen=True)
class BoxObstacle:
    """A :class:`~pushdata.sim.scene.Box` standing in a simulator: the box, its height and its PyBullet body.

    Attributes:
        box: the footprint (centre, size, yaw; the one box type of tasks and costs too).
        height: height of the box top above the table (m).
        body_id: its PyBullet body id (``-1`` for a box not in a simulator).
    """

    box: Box
    height: float = 0.05
    body_id: int = -1

    @classmethod
    def checked(cls, box: Box, height: Any, max_height: float) -> BoxObstacle:
        """Validate the height of :meth:`PushSim.add_box` and build the record (``body_id=-1``).

        Raises:
            ConfigError: a height that is not a finite number in ``(0, max_height]`` m.
        """
        if not isinstance(box, Box):
            raise ConfigError(f"obstacle must be a pushdata.sim.scene.Box, got {type(box).__name__}.")
        height_value = _finite("height", height)
        if not 0.0 < height_value <= max_height:
            raise ConfigError(
                f"obstacle height={height_value!r} m must be in (0, {max_height:.4f}] m: taller boxes would hit "
                "the Panda's fingers during a push (raise SimConfig.pusher_height or pusher_length for more)."
            )
        return cls(box, height_value)

    @property
    def centre(self) -> tuple[float, float]:
        """``box.centre`` (m)."""
        return self.box.centre

    @property
    def size(self) -> tuple[float, float]:
        """``box.size`` (m)."""
        return self.box.size

    @property
    def yaw(self) -> float:
        """``box.yaw`` (rad)."""
        return self.box.yaw

    def footprint(self) -> Any:
        """``box.footprint()``: the shapely polygon of the footprint (world frame, m)."""
        return self.box.footprint()

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON dict: the box's keys and ``height`` (without the body id)."""
        return {**self.box.to_dict(), "height": self.height}


def max_obstacle_height(pusher_height: float, rod_protrusion: float) -> float:
    """Tallest allowed obstacle (m): the fingertips, ``rod_protrusion`` above the rod's lower end, pass over it."""
    return float(pusher_height + rod_protrusion - FINGER_CLEARANCE_M)


def create_obstacle_body(client_id: int, obstacle: BoxObstacle) -> int:
    """Create ``obstacle`` as a static box (collision and grey visual shape) in PyBullet client ``client_id``.

    Returns:
        The PyBullet body id.
    """
    import pybullet as p

    box = obstacle.box
    half = [box.size[0] / 2.0, box.size[1] / 2.0, obstacle.height / 2.0]
    collision = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client_id)
    visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=OBSTACLE_RGBA, physicsClientId=client_id)
    body = p.createMultiBody(
        baseMass=0.0, baseCollisionShapeIndex=collision, baseVisualShapeIndex=visual,
        basePosition=[box.centre[0], box.centre[1], obstacle.height / 2.0],
        baseOrientation=p.getQuaternionFromEuler([0.0, 0.0, box.yaw]), physicsClientId=client_id,
    )
    p.changeDynamics(body, -1, lateralFriction=_OBSTACLE_FRICTION, restitution=0.0, physicsClientId=client_id)
    return body


def _finite(what: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ConfigError(f"obstacle {what} must be a number, got {value!r}.")
    if not math.isfinite(float(value)):
        raise ConfigError(f"obstacle {what} must be finite, got {value!r}.")
    return float(value)


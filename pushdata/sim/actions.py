"""Push actions ``u = [p, phi, l]``: validation and the push geometry of the paper's eq. (1)-(2).

Pure geometry, no simulator. For a shape in state ``x = [B_x, B_y, theta]`` (world frame) and an action
``u = [p, phi, l]``:

* ``[p_x, p_y]`` is perimeter point ``p`` and ``n = [n_x, n_y]`` its outward unit normal (body frame);
* eq. (1): ``x_start = R(theta) [p_x, p_y] + [B_x, B_y]``, the contact point in the world frame;
* ``psi = atan2(n_y, n_x)``, ``phi_B = phi + psi``; the push direction is ``-(cos phi_B, sin phi_B)``
  (body frame), i.e. the inward normal turned by ``phi`` counter-clockwise;
* eq. (2): ``x_end = R(theta) [p_x - l cos phi_B, p_y - l sin phi_B] + [B_x, B_y]``.

How the simulator executes this line (stand-off, rod radius, what ``l`` means for the rod) is documented
in :mod:`pushdata.sim`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from pushdata.errors import ActionError
from pushdata.planar import body_to_world, rotation_matrix
from pushdata.shapes.shape import Shape
from pushdata.sim.config import ActionBounds

__all__ = [
    "rod_line_world",
    "rod_contact_centre_world",
    "approach_is_clear","validate_action", "push_direction_body", "push_path_world"]


def _parse(shape: Shape, action: Any) -> tuple[int, float, float]:
    """Check length, finiteness and the index ``p``; return ``(p, phi, l)``."""
    try:
        values = np.asarray(action, dtype=float).reshape(-1)
        shape_in = np.shape(action)
    except (TypeError, ValueError) as exc:
        raise ActionError(f"action {action!r} must be three numbers [p, phi, l] ({exc}).") from exc
    if shape_in != (3,):
        raise ActionError(f"action must be [p, phi, l] (3 numbers), got an array of shape {shape_in}: {action!r}.")
    if not np.isfinite(values).all():
        raise ActionError(f"action {values.tolist()!r} contains NaN or infinity.")
    p_value, phi, length = (float(v) for v in values)
    if p_value != round(p_value):
        raise ActionError(
            f"action point index p={p_value!r} is not an integer; round it first (MPPI averages indices)."
        )
    p = int(round(p_value))
    n_p = len(shape.perimeter_points_body)
    if not 0 <= p < n_p:
        raise ActionError(f"action point index p={p} is outside 0..{n_p - 1} (shape {shape.name!r} has {n_p} points).")
    return p, phi, length


def validate_action(shape: Shape, action: Any, bounds: ActionBounds) -> tuple[int, float, float]:
    """Check an action against the shape and the bounds.

    Args:
        shape: the pushed shape (its perimeter table and reachability).
        action: ``[p, phi, l]``: perimeter index (integer value), angle from the inward normal (rad,
            counter-clockwise positive), push length (m).
        bounds: the allowed ranges of ``phi`` and ``l``.

    Returns:
        ``(p, phi, l)`` with ``p`` an ``int``.

    Raises:
        ActionError: wrong length, non-finite values, ``p`` not an integer value or out of range, ``p``
            unreachable by the pusher, ``|phi| > bounds.max_phi`` or ``l`` outside
            ``[bounds.min_push_length, bounds.max_push_length]``.
    """
    p, phi, length = _parse(shape, action)
    if not bool(shape.reachable[p]):
        raise ActionError(
            f"perimeter point p={p} of shape {shape.name!r} is not reachable by a pusher of radius "
            f"{shape.pusher_radius} m (it lies in a too narrow concavity); choose one of shape.reachable_indices."
        )
    if abs(phi) > bounds.max_phi:
        raise ActionError(f"push angle phi={phi!r} rad is outside [-{bounds.max_phi}, {bounds.max_phi}].")
    if not bounds.min_push_length <= length <= bounds.max_push_length:
        raise ActionError(
            f"push length l={length!r} m is outside [{bounds.min_push_length}, {bounds.max_push_length}] m."
        )
    return p, phi, length


def push_direction_body(shape: Shape, p: int, phi: float) -> np.ndarray:
    """Unit push direction ``(2,)`` in the body frame: ``-(cos phi_B, sin phi_B)``, ``phi_B = phi + psi``."""
    normal = shape.perimeter_normals_body[int(p)]
    phi_b = float(phi) + math.atan2(float(normal[1]), float(normal[0]))
    return -np.array([math.cos(phi_b), math.sin(phi_b)])


def push_path_world(shape: Shape, state: Any, action: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Start and end of the push line (paper eq. (1)-(2)) and its direction, in the world frame.

    Only ``p`` is checked here (length, finiteness, integer index in range); bounds and reachability are
    :func:`validate_action`'s job.

    Args:
        shape: the pushed shape.
        state: ``[x, y, theta]`` of the body frame in the world frame (m, m, rad).
        action: ``[p, phi, l]``.

    Returns:
        ``(start_world, end_world, direction_world)``, each ``(2,)``: the contact point ``x_start`` (m), the
        end point ``x_end = x_start + l * direction_world`` (m) and the unit push direction.
    """
    p, phi, length = _parse(shape, action)
    state = np.asarray(state, dtype=float).reshape(-1)
    if state.shape != (3,) or not np.isfinite(state).all():
        raise ActionError(f"state must be three finite numbers [x, y, theta], got {state.tolist()!r}.")
    # R(theta) @ v, not planar.body_to_world: the shipped datasets were collected with this (BLAS) product,
    # whose last bits differ from the element-wise kernel's, and the rod path depends on them.
    rot = rotation_matrix(float(state[2]))
    point_body = shape.perimeter_points_body[p]
    direction_body = push_direction_body(shape, p, phi)
    start_world = rot @ point_body + state[:2]
    end_world = rot @ (point_body + length * direction_body) + state[:2]
    return start_world, end_world, rot @ direction_body



def rod_line_world(shape: Shape, state: Any, action: Any, standoff: float) -> tuple[np.ndarray, np.ndarray]:
    """Where the rod's centre starts and ends (world frame, m) when executing ``action`` from ``state``.

    The rod centre moves on the paper's push line shifted outward by the rod radius along the contact
    normal; it starts ``standoff`` before its surface reaches the contact point and travels ``l`` past it.
    """
    line_origin, direction = rod_contact_centre_world(shape, state, action)
    length = float(np.asarray(action, dtype=float).reshape(-1)[2])
    return line_origin - standoff * direction, line_origin + length * direction


def rod_contact_centre_world(shape: Shape, state: Any, action: Any) -> tuple[np.ndarray, np.ndarray]:
    """The rod centre when its surface touches the contact point ``x_start`` (world, m), and the push direction.

    That centre is ``x_start`` moved outward along the contact normal by the rod radius.
    """
    start_world, _, direction = push_path_world(shape, state, action)
    p = int(round(float(np.asarray(action, dtype=float).reshape(-1)[0])))
    normal_world = rotation_matrix(float(np.asarray(state, dtype=float)[2])) @ shape.perimeter_normals_body[p]
    return start_world + float(shape.pusher_radius) * normal_world, direction


def approach_is_clear(shape: Shape, state: Any, action: Any, standoff: float, tolerance: float = 1e-6) -> bool:
    """True when the rod at its stand-off point does not overlap the object (exact polygon test)."""
    import shapely
    from shapely.geometry import Polygon

    rod_start, _ = rod_line_world(shape, state, action, standoff)
    footprint = Polygon(body_to_world(shape.polygon_body, np.asarray(state, dtype=float)))
    return bool(shapely.distance(footprint, shapely.points(rod_start)) >= float(shape.pusher_radius) - tolerance)

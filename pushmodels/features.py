"""The paper's network input, computed batched in torch, and the action check done outside the hot path.

The paper (section II.B) feeds ``I = [x_t, l, phi, b (n_p one-hot of p), p_x^W, p_y^W]`` with
``x_t = [x, y, theta]`` and ``p^W = R(theta) p_body[p] + [x, y]`` the world-frame perimeter point. We keep
that layout with one change: ``theta`` enters as ``(cos theta, sin theta)``, so that ``theta`` and
``theta + 2 pi`` (or ``-pi + eps`` and ``pi - eps``) give the same input and the wrap-around of the angle
cannot create a jump the network has to learn. The full input row is therefore (:data:`INPUT_NAMES`)::

    [x, y, cos theta, sin theta, l, phi, b_0 .. b_{n_p-1}, p_x^W, p_y^W]        width n_p + 8

Models never materialise the one-hot block: ``onehot(p) @ W`` is the column ``W[:, p]``, so the first layer
gathers that column (an embedding look-up) and adds the product of the 8 continuous features, which is the
same number as the paper's dense layer at a fraction of the cost.
"""

from __future__ import annotations

import numpy as np
import torch

from pushdata.errors import ActionError, ConfigError, PushctlError
from pushmodels.planar import body_to_world

__all__ = [
    "CONTINUOUS_NAMES",
    "input_names",
    "ONEHOT_OFFSET",
    "point_index",
    "perimeter_points_world",
    "continuous_features",
    "paper_input",
    "check_actions",
    "check_states",
    "push_geometry",
    "PUSH_GEOMETRY_NAMES",
]

CONTINUOUS_NAMES = ("x", "y", "cos_theta", "sin_theta", "l", "phi", "p_x_W", "p_y_W")
"""Names of the 8 continuous input features, in the order models see them (m, unitless, m, rad, m)."""
ONEHOT_OFFSET = 6
"""Column of ``b_0`` in the paper-layout input row; the one-hot block sits between ``phi`` and ``p_x^W``."""


def input_names(n_points: int) -> list[str]:
    """Names of the ``n_points + 8`` columns of the paper-layout input row."""
    return [*CONTINUOUS_NAMES[:ONEHOT_OFFSET], *(f"b_{i}" for i in range(n_points)), *CONTINUOUS_NAMES[ONEHOT_OFFSET:]]


def point_index(action: torch.Tensor, n_points: int) -> torch.Tensor:
    """The perimeter index ``p`` of each action ``(B, 3)`` as ``(B,)`` long.

    ``p`` is rounded to the nearest integer (MPPI averages it into a float) and taken modulo ``n_points``:
    the perimeter table is numbered clockwise around a closed outline, so index ``n_p`` is point ``0``.
    Out-of-range or fractional values are *not* reported here (this is the hot path); call
    :func:`check_actions` on untrusted input.
    """
    return torch.remainder(torch.round(action[:, 0]).long(), n_points)


def perimeter_points_world(state: torch.Tensor, p: torch.Tensor, points_body: torch.Tensor) -> torch.Tensor:
    """World-frame perimeter points ``p^W = R(theta) p_body[p] + [x, y]`` (eq. 1), shape ``(B, 2)`` in m.

    Args:
        state: ``(B, 3)`` world-frame ``[x, y, theta]`` (m, m, rad).
        p: ``(B,)`` long perimeter indices.
        points_body: ``(n_p, 2)`` body-frame perimeter table (m).
    """
    return body_to_world(points_body.index_select(0, p), state)


def continuous_features(
    state: torch.Tensor, action: torch.Tensor, points_body: torch.Tensor, p: torch.Tensor | None = None
) -> tuple[torch.Tensor, torch.Tensor]:
    """The continuous part of the input and the point index.

    Args:
        state: ``(B, 3)`` world ``[x, y, theta]``.
        action: ``(B, 3)`` ``[p, phi, l]`` (``p`` integer-valued, see :func:`point_index`).
        points_body: ``(n_p, 2)`` perimeter table.
        p: optional ``(B,)`` integer tensor of point indices, used instead of ``action[:, 0]``.

    Returns:
        ``(features (B, 8), p (B,) long)`` with the columns of :data:`CONTINUOUS_NAMES`.
    """
    n_points = points_body.shape[0]
    p = point_index(action, n_points) if p is None else torch.remainder(p.long(), n_points)
    cos, sin = torch.cos(state[:, 2]), torch.sin(state[:, 2])
    push = body_to_world(points_body.index_select(0, p), state)
    features = torch.stack(
        [state[:, 0], state[:, 1], cos, sin, action[:, 2], action[:, 1], push[:, 0], push[:, 1]], dim=1
    )
    return features, p


def paper_input(state: torch.Tensor, action: torch.Tensor, points_body: torch.Tensor) -> torch.Tensor:
    """The full paper-layout input row ``(B, n_p + 8)`` with the explicit one-hot block (for inspection)."""
    features, p = continuous_features(state, action, points_body)
    onehot = torch.nn.functional.one_hot(p, points_body.shape[0]).to(features.dtype)
    return torch.cat([features[:, :ONEHOT_OFFSET], onehot, features[:, ONEHOT_OFFSET:]], dim=1)


def _as_array(value: object, what: str, error: type[PushctlError]) -> np.ndarray:
    if isinstance(value, torch.Tensor):
        value = value.detach().cpu().numpy()
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise error(f"{what} must be numbers, got {type(value).__name__} ({exc}).") from exc
    if array.ndim == 1:
        array = array[None]
    if array.ndim != 2 or array.shape[1] != 3:
        raise error(f"{what} must have shape (B, 3), got {tuple(array.shape)}.")
    return array


def check_actions(action: object, n_points: int, reachable: np.ndarray | None = None) -> np.ndarray:
    """Validate actions ``[p, phi, l]`` for a model; returns them as a ``(B, 3)`` float64 array.

    ``p`` must be an integer value (within 1e-6) in ``[0, n_points - 1]``; ``phi`` and ``l`` must be finite.
    With ``reachable`` (the shape's ``(n_p,)`` mask), unreachable points are refused too.

    Raises:
        ActionError: quoting the first bad row.
    """
    array = _as_array(action, "actions", ActionError)
    if not np.isfinite(array).all():
        row = int(np.flatnonzero(~np.isfinite(array).all(axis=1))[0])
        raise ActionError(f"action {row} is not finite: {array[row].tolist()}.")
    p = array[:, 0]
    fractional = np.abs(p - np.round(p)) > 1e-6
    if fractional.any():
        row = int(np.flatnonzero(fractional)[0])
        raise ActionError(f"action {row}: point index p={float(p[row])!r} is not an integer; round it to the "
                          f"nearest perimeter point (0 .. {n_points - 1}).")
    outside = (np.round(p) < 0) | (np.round(p) > n_points - 1)
    if outside.any():
        row = int(np.flatnonzero(outside)[0])
        raise ActionError(f"action {row}: point index p={int(np.round(p[row]))} is outside [0, {n_points - 1}] "
                          f"(the shape has {n_points} perimeter points).")
    if reachable is not None:
        bad = ~np.asarray(reachable, dtype=bool)[np.round(p).astype(np.int64)]
        if bad.any():
            row = int(np.flatnonzero(bad)[0])
            raise ActionError(f"action {row}: perimeter point p={int(np.round(p[row]))} is not reachable by "
                              "the pusher; choose one of shape.reachable_indices.")
    return array


def check_states(state: object) -> np.ndarray:
    """Validate world-frame states ``(B, 3)``; returns float64. Raises :class:`ConfigError` if not finite."""
    array = _as_array(state, "states", ConfigError)
    if not np.isfinite(array).all():
        row = int(np.flatnonzero(~np.isfinite(array).all(axis=1))[0])
        raise ConfigError(f"state {row} is not finite: {array[row].tolist()}.")
    return array


PUSH_GEOMETRY_NAMES = ("d_x", "d_y", "l", "c_cross_d", "c_dot_d", "cos_phi", "sin_phi", "l_d_x", "l_d_y",
                       "l_c_cross_d")
"""Names of the columns of :func:`push_geometry`, in order."""


def push_geometry(contact_body: torch.Tensor, normal_body: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
    """The body-frame push features ``(B, 10)`` of the invariant models (``geo``, ``pointnet``).

    From the contact points and outward normals ``(B, 2)`` (body frame, m) and the actions ``(B, 3)``:
    ``d_x, d_y, l, c x d, c . d, cos phi, sin phi, l d_x, l d_y, l (c x d)``, where ``d = -R(phi) n`` is the push
    direction (unit) and ``c x d`` the moment arm of the push line about the centroid (m).
    """
    c, n = contact_body, normal_body
    phi, length = action[:, 1], action[:, 2]
    cos, sin = torch.cos(phi), torch.sin(phi)
    d_x, d_y = -(cos * n[:, 0] - sin * n[:, 1]), -(sin * n[:, 0] + cos * n[:, 1])
    cross = c[:, 0] * d_y - c[:, 1] * d_x
    dot = c[:, 0] * d_x + c[:, 1] * d_y
    return torch.stack([d_x, d_y, length, cross, dot, cos, sin, length * d_x, length * d_y, length * cross], dim=1)

"""Planar pose algebra in torch, batched: compose a body-frame displacement, and its inverse.

A displacement ``delta = [dx_body, dy_body, dtheta]`` is the next pose written in the body frame of the
current pose: ``next = [x, y] + R(theta) [dx_body, dy_body]``, ``theta_next = wrap(theta + dtheta)``.
"""

from __future__ import annotations

import torch

from pushmodels.features import wrap_angle

__all__ = ["compose", "relative_pose"]


def compose(state: torch.Tensor, delta_body: torch.Tensor) -> torch.Tensor:
    """Apply body-frame displacements ``(B, 3)`` to world states ``(B, 3)``; returns ``(B, 3)``, theta wrapped."""
    cos, sin = torch.cos(state[:, 2]), torch.sin(state[:, 2])
    x = state[:, 0] + cos * delta_body[:, 0] - sin * delta_body[:, 1]
    y = state[:, 1] + sin * delta_body[:, 0] + cos * delta_body[:, 1]
    return torch.stack([x, y, wrap_angle(state[:, 2] + delta_body[:, 2])], dim=1)


def relative_pose(state: torch.Tensor, next_state: torch.Tensor) -> torch.Tensor:
    """The body-frame displacement ``(B, 3)`` taking ``state`` to ``next_state`` (inverse of :func:`compose`)."""
    cos, sin = torch.cos(state[:, 2]), torch.sin(state[:, 2])
    dx, dy = next_state[:, 0] - state[:, 0], next_state[:, 1] - state[:, 1]
    return torch.stack(
        [cos * dx + sin * dy, -sin * dx + cos * dy, wrap_angle(next_state[:, 2] - state[:, 2])], dim=1
    )

"""A hand-written pushing model: the object slides along the push and turns with the push's lever arm.

:class:`KinematicPushModel` is a crude, batched stand-in for a learned dynamics model (same call signature
``(state (B, 3), action (B, 3)) -> next_state (B, 3)``). For a push ``u = [p, phi, l]`` it moves the body
by ``l`` along the push direction (paper eq. (2), body frame ``-(cos phi_B, sin phi_B)``), scaled by how
much of the push goes through the centroid, and turns it by the push's moment about the centroid divided by
the shape's radius of gyration (computed from its cloud):

    d = -(cos phi_B, sin phi_B),   r = p_body,   cross = r_x d_y - r_y d_x,
    translation_body = l * d * rho^2 / (rho^2 + cross^2),   dtheta = l * cross / (rho^2 + cross^2).

It needs no data, which makes it the model of choice for testing the controller and the closed loop, and a
baseline the learned models should beat; it knows nothing about friction or the Panda.
"""

from __future__ import annotations

import numpy as np
import torch

from pushdata.shapes import Shape
from pushmodels.planar import compose

__all__ = ["KinematicPushModel"]


class KinematicPushModel:
    """Quasi-static point-push approximation for ``shape`` (see the module docstring).

    Args:
        shape: the pushed shape (perimeter table, normals, cloud).
        device: torch device of its tables.
        dtype: torch dtype of its tables.
    """

    def __init__(self, shape: Shape, device: str | torch.device = "cpu", dtype: torch.dtype = torch.float32) -> None:
        self.shape = shape
        as_tensor = lambda v: torch.tensor(np.asarray(v, dtype=float), dtype=dtype, device=device)  # noqa: E731
        self._points = as_tensor(shape.perimeter_points_body)  # (n_p, 2)
        normals = shape.perimeter_normals_body
        self._psi = as_tensor(np.arctan2(normals[:, 1], normals[:, 0]))  # (n_p,)
        self._rho2 = float(np.mean(np.sum(shape.cloud_body**2, axis=1)))  # radius of gyration squared (m^2)

    def __call__(self, state: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """Next states ``(B, 3)`` from states ``(B, 3)`` and actions ``(B, 3)`` (``p`` integer-valued)."""
        p = action[:, 0].round().long()
        phi_b = action[:, 1] + self._psi[p]
        length = action[:, 2]
        dx, dy = -torch.cos(phi_b), -torch.sin(phi_b)
        r = self._points[p]
        cross = r[:, 0] * dy - r[:, 1] * dx
        scale = length / (self._rho2 + cross**2)
        delta_body = torch.stack([scale * self._rho2 * dx, scale * self._rho2 * dy, scale * cross], dim=1)
        return compose(state, delta_body)

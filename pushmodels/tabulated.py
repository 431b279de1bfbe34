"""Planning faster with an invariant model: its displacements tabulated over the action space.

An SE(2)-invariant model's displacement depends on the action ``u = [p, phi, l]`` alone, a space of ``n_p``
push points times two bounded continuous dimensions. :class:`TabulatedDisplacement` evaluates the model once
on a grid (``n_p x n_phi x n_l`` pushes, a few hundred thousand rows: under a second) and answers every later
query by bilinear interpolation in ``(phi, l)`` at the push point ``p``: MPPI's ``K x T`` predictions per plan
then cost a gather and a few multiply-adds instead of a network pass. The interpolation error is measured
against the network (:meth:`TabulatedDisplacement.max_error`; ``BENCHMARKS.md``); use it where that error is
small against the model's own error (the table's mean is 0.01-0.02 mm of cloud-point error, its largest
0.2-0.5 mm, with the defaults for ``geo-U``, ``geo-M`` and ``pointnet-any`` on M).
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import torch
from torch import nn

from pushdata.errors import ConfigError
from pushmodels.features import point_index
from pushmodels.planar import compose, mean_point_distance

__all__ = ["TabulatedDisplacement"]


class TabulatedDisplacement(nn.Module):
    """A lookup-table stand-in for an invariant dynamics model (same call signature, same frames).

    Args:
        model: a model with ``invariant = True`` and ``displacement(action)`` (``geo``, ``pointnet``).
        max_phi: the largest ``|phi|`` (rad) the table covers (queries are clamped to it).
        min_push_length, max_push_length: the range of ``l`` (m) it covers (clamped likewise).
        n_phi, n_l: grid points along ``phi`` and ``l`` (the grid includes both ends).

    Attributes:
        table: ``(n_p, n_phi, n_l, 3)`` body-frame displacements ``[dx (m), dy (m), dtheta (rad)]``.
        invariant: ``True``; :meth:`displacement` reads the table.
    """

    invariant: ClassVar[bool] = True
    table: torch.Tensor

    def __init__(self, model: Any, *, max_phi: float = math.pi / 2, min_push_length: float = 0.0,
                 max_push_length: float = 0.1, n_phi: int = 65, n_l: int = 41) -> None:
        super().__init__()
        if not getattr(model, "invariant", False) or not callable(getattr(model, "displacement", None)):
            raise ConfigError(f"only an SE(2)-invariant model (geo, pointnet) can be tabulated, not "
                              f"{type(model).__name__}.")
        if not (2 <= n_phi <= 1024 and 2 <= n_l <= 1024):
            raise ConfigError(f"n_phi={n_phi} and n_l={n_l} must lie in [2, 1024].")
        if not (0 < max_phi <= math.pi and 0 <= min_push_length < max_push_length):
            raise ConfigError("the table needs 0 < max_phi <= pi and 0 <= min_push_length < max_push_length.")
        self.model = model
        self.shape = model.shape
        self.n_points = int(model.n_points)
        self.phi_range = (-float(max_phi), float(max_phi))
        self.l_range = (float(min_push_length), float(max_push_length))
        self.n_phi, self.n_l = int(n_phi), int(n_l)
        self.register_buffer("table", self._build(), persistent=False)

    def _build(self) -> torch.Tensor:
        """Evaluate the model on the grid (eval mode, no gradients), in chunks."""
        phi = torch.linspace(*self.phi_range, self.n_phi, dtype=torch.float64)
        length = torch.linspace(*self.l_range, self.n_l, dtype=torch.float64)
        p = torch.arange(self.n_points, dtype=torch.float64)
        grid = torch.stack(torch.meshgrid(p, phi, length, indexing="ij"), dim=-1).reshape(-1, 3)
        was_training = self.model.training
        self.model.eval()
        with torch.no_grad():
            rows = [self.model.displacement(part.float()).float() for part in torch.split(grid, 8192)]
        self.model.train(was_training)
        return torch.cat(rows).reshape(self.n_points, self.n_phi, self.n_l, 3)

    def displacement(self, action: torch.Tensor, point_index_: torch.Tensor | None = None) -> torch.Tensor:
        """Body-frame displacements ``(B, 3)`` of actions ``(B, 3)`` by bilinear interpolation in ``(phi, l)``.

        ``p`` is rounded and taken modulo ``n_p`` as by the models; ``phi`` and ``l`` are clamped to the table.
        """
        p = point_index(action, self.n_points) if point_index_ is None else torch.remainder(point_index_.long(),
                                                                                          self.n_points)
        u = (action[:, 1].float() - self.phi_range[0]) / (self.phi_range[1] - self.phi_range[0]) * (self.n_phi - 1)
        v = (action[:, 2].float() - self.l_range[0]) / (self.l_range[1] - self.l_range[0]) * (self.n_l - 1)
        u = u.clamp(0, self.n_phi - 1)
        v = v.clamp(0, self.n_l - 1)
        i0 = u.floor().long().clamp(max=self.n_phi - 2)
        j0 = v.floor().long().clamp(max=self.n_l - 2)
        fu, fv = (u - i0)[:, None], (v - j0)[:, None]
        flat = self.table.reshape(-1, 3)
        base = (p * self.n_phi + i0) * self.n_l + j0
        c00, c01 = flat[base], flat[base + 1]
        c10, c11 = flat[base + self.n_l], flat[base + self.n_l + 1]
        return (c00 * (1 - fu) * (1 - fv) + c01 * (1 - fu) * fv + c10 * fu * (1 - fv) + c11 * fu * fv)

    def forward(self, state: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """Next states ``(B, 3)`` world ``[x, y, theta]``: ``compose(state, displacement(action))``."""
        return compose(state, self.displacement(action).to(state.dtype))

    def max_error(self, n: int = 20_000, seed: int = 0) -> dict[str, float]:
        """Interpolation error against the network on ``n`` random in-range actions: the largest and the mean
        point error of the shape's cloud (m), and the largest rotation error (rad)."""
        generator = torch.Generator().manual_seed(seed)
        reachable = torch.tensor(self.shape.reachable_indices, dtype=torch.float32)
        action = torch.stack([
            reachable[torch.randint(len(reachable), (n,), generator=generator)],
            torch.empty(n).uniform_(*self.phi_range, generator=generator),
            torch.empty(n).uniform_(*self.l_range, generator=generator),
        ], dim=1)
        with torch.no_grad():
            exact = self.model.displacement(action).float()
            approx = self.displacement(action)
        cloud = torch.tensor(self.shape.cloud_body, dtype=torch.float32)
        zero = torch.zeros_like(exact)
        error = mean_point_distance(cloud, compose(zero, exact), compose(zero, approx))
        return {"max_point_error_m": float(error.max()), "mean_point_error_m": float(error.mean()),
                "max_rotation_error_rad": float((exact[:, 2] - approx[:, 2]).abs().max())}

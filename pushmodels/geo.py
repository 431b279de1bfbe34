"""The per-shape SE(2)-invariant dynamics model ``geo``: the push seen from the body, the displacement in the body.

Pushing a rigid body on a uniform table does not depend on where the body is or how it is turned in the
world (the simulator's outcome for one action varies by 0.02-0.2 mm over world poses), only on the push as
seen from the body. ``geo`` therefore never sees ``x_t``: its input is computed from the action alone, in
the body frame, from the shape's perimeter table (:data:`GEO_FEATURES`)::

    c = perimeter_points_body[p]           contact point (m)            n = perimeter_normals_body[p] (outward)
    d = -R(phi) n                          push direction (unit), the inward normal turned by phi
    c x d, c . d                           moment arm and offset of the push line about the centroid (m)
    l, cos phi, sin phi, l d, l (c x d)    push length (m) and its products with the direction and the arm
    c[p -+ k] - c, k = 1 .. neighbours     the outline around the contact (m): corners, concavities

and its output is the body-frame displacement ``delta = [dx_body, dy_body, dtheta]`` (by default as
``l * g(features)``: a push of length 0 moves nothing) composed onto ``x_t`` (:mod:`pushmodels.base`), so
``geo`` is exactly invariant under planar rigid motions and says so (:attr:`GeoMLP.invariant`);
:meth:`GeoMLP.displacement` predicts ``delta`` from actions alone, which lets a planner predict all
``K x T`` pushes of a horizon at once and compose them along it (:class:`pushcontrol.mppi.MPPI` does).

The features that depend on ``p`` only (``c``, ``n``, the neighbours) are a per-point table: the first layer
multiplies that table once per call (``n_p`` rows) and gathers the row of each push, like
:class:`~pushmodels.base.PaperInputLayer` does for the paper's one-hot block; only the ``phi``- and
``l``-dependent features are computed per push. All features are standardised with the statistics of the
training split (buffers, saved in the checkpoint), as are the outputs.

Trained with the pose loss and a one-cycle learning-rate schedule (``TrainConfig.schedule``, the model's
default); see the README for the held-out test errors.
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence
from typing import Any, ClassVar

import torch
from torch import nn

from pushdata import ConfigError, Shape
from pushmodels._registry import register_model
from pushmodels.base import DynamicsModel, set_statistics
from pushmodels.features import PUSH_GEOMETRY_NAMES, point_index, push_geometry
from pushmodels.planar import relative_pose

__all__ = ["GeoMLP", "GEO_FEATURES", "static_names", "push_names", "ACTIVATIONS"]

ACTIVATIONS: dict[str, type[nn.Module]] = {"silu": nn.SiLU, "gelu": nn.GELU, "relu": nn.ReLU, "tanh": nn.Tanh}
"""Hidden-layer activations ``geo`` accepts, by name."""

_PUSH_NAMES = PUSH_GEOMETRY_NAMES
_L_COLUMN = _PUSH_NAMES.index("l")


def static_names(neighbours: int) -> list[str]:
    """Names of the per-point features (depend on ``p`` only): contact point, normal, neighbour offsets."""
    names = ["c_x", "c_y", "n_x", "n_y"]
    for k in range(1, neighbours + 1):
        for side in ("prev", "next"):
            names += [f"{side}{k}_x", f"{side}{k}_y"]
    return names


def push_names() -> list[str]:
    """Names of the per-push features (depend on ``phi`` and ``l`` too), in the order the network sees them."""
    return list(_PUSH_NAMES)


GEO_FEATURES = (*static_names(2), *_PUSH_NAMES)
"""All input features of the default ``geo`` (2 neighbours per side): body frame, m or unitless."""


def _widths(hidden: Any) -> tuple[int, ...]:
    if isinstance(hidden, (str, bytes)) or not isinstance(hidden, Sequence) or not hidden:
        raise ConfigError(f"hidden must be a non-empty list of layer widths such as [256, 256, 256], got {hidden!r}.")
    for width in hidden:
        if isinstance(width, bool) or not isinstance(width, numbers.Integral) or width < 1:
            raise ConfigError(f"each hidden width must be a positive integer, got {width!r} in {list(hidden)}.")
    return tuple(int(w) for w in hidden)


@register_model("geo", default_epochs=600, default_schedule="onecycle", default_lr=3e-3)
class GeoMLP(DynamicsModel):
    """SE(2)-invariant MLP on body-frame push geometry, predicting the body-frame displacement (per shape).

    Input: the contact point, its outward normal and the outline around it (from the perimeter table), the
    push direction and length and their products (see :mod:`pushmodels.geo`); never the world pose. Hidden
    layers ``Linear -> activation``; output the standardised ``delta``.

    Args:
        shape: the pushed shape.
        hidden: widths of the hidden layers.
        neighbours: perimeter points on each side of the contact whose offsets enter the input.
        activation: one of :data:`ACTIVATIONS`.
        point_embedding: width of a learned code per perimeter point (0: none), initialised at 0 and added to
            the first layer: what the outline features miss about a point (per shape, still invariant).
        length_scaled: predict ``delta = l * g(features)``: a push of length 0 (the rod stops at the contact)
            moves nothing, and the displacement grows about linearly with ``l``; the network learns ``g``.

    Attributes:
        invariant: ``True``: the prediction composes a displacement that depends on the action only.
    """

    invariant: ClassVar[bool] = True
    static_table: torch.Tensor
    normals_body: torch.Tensor
    hidden: tuple[int, ...]
    neighbours: int
    activation: str
    length_scaled: bool
    point_embedding: int
    static_layer: nn.Linear
    push_layer: nn.Linear
    embedding: nn.Parameter | None
    embedding_layer: nn.Linear | None
    linears: nn.ModuleList
    output_layer: nn.Linear
    act: nn.Module

    def __init__(
        self, shape: Shape, hidden: Sequence[int] = (256, 256, 256), neighbours: int = 2, activation: str = "silu",
        length_scaled: bool = True, point_embedding: int = 0,
    ) -> None:
        super().__init__(shape, pose_inputs=False)
        self.hidden = _widths(hidden)
        if isinstance(neighbours, bool) or not isinstance(neighbours, numbers.Integral) or not 0 <= neighbours <= 8:
            raise ConfigError(f"neighbours must be an integer in [0, 8], got {neighbours!r}.")
        if activation not in ACTIVATIONS:
            raise ConfigError(f"activation must be one of {sorted(ACTIVATIONS)}, got {activation!r}.")
        if isinstance(point_embedding, bool) or not isinstance(point_embedding, numbers.Integral) or not (
                0 <= point_embedding <= 64):
            raise ConfigError(f"point_embedding must be an integer in [0, 64], got {point_embedding!r}.")
        if not isinstance(length_scaled, bool):
            raise ConfigError(f"length_scaled must be true or false, got {length_scaled!r}.")
        self.neighbours, self.activation, self.length_scaled = int(neighbours), activation, length_scaled
        self.point_embedding = int(point_embedding)
        self.register_buffer("static_table", self._static_table(shape), persistent=False)
        n_static, n_push = self.static_table.shape[1], len(_PUSH_NAMES)
        self.register_buffer("normals_body", torch.tensor(shape.perimeter_normals_body, dtype=torch.float32),
                             persistent=False)
        # input statistics: the per-point columns first, then the per-push ones (base class: 8 paper columns)
        self.register_buffer("input_mean", torch.zeros(n_static + n_push))
        self.register_buffer("input_std", torch.ones(n_static + n_push))
        self.static_layer = nn.Linear(n_static, self.hidden[0])
        # optional learned per-point code (what the geometry misses), entering the first layer like c and n
        self.embedding, self.embedding_layer = None, None
        if self.point_embedding:
            self.embedding = nn.Parameter(torch.zeros(self.n_points, self.point_embedding))
            self.embedding_layer = nn.Linear(self.point_embedding, self.hidden[0], bias=False)
        self.push_layer = nn.Linear(n_push, self.hidden[0], bias=False)
        self.linears = nn.ModuleList(nn.Linear(a, b) for a, b in zip(self.hidden[:-1], self.hidden[1:]))
        self.output_layer = nn.Linear(self.hidden[-1], 3)
        self.act = ACTIVATIONS[activation]()

    def _static_table(self, shape: Shape) -> torch.Tensor:
        """``(n_p, n_static)`` float32 per-point features (:func:`static_names`), m and unitless."""
        points = torch.tensor(shape.perimeter_points_body, dtype=torch.float64)
        normals = torch.tensor(shape.perimeter_normals_body, dtype=torch.float64)
        columns = [points, normals]
        for k in range(1, self.neighbours + 1):
            columns += [torch.roll(points, k, dims=0) - points, torch.roll(points, -k, dims=0) - points]
        return torch.cat(columns, dim=1).float()

    # ------------------------------------------------------------------ features
    @property
    def n_static(self) -> int:
        """Number of per-point features."""
        return int(self.static_table.shape[1])

    def feature_names(self) -> list[str]:
        """Names of the input features: :func:`static_names` then :func:`push_names`."""
        return [*static_names(self.neighbours), *push_names()]

    def input_layout(self) -> list[str]:
        """The input columns (:meth:`feature_names`): ``geo`` reads no world pose and no one-hot row."""
        return self.feature_names()

    def push_features(self, action: torch.Tensor, point_index_: torch.Tensor | None = None
                      ) -> tuple[torch.Tensor, torch.Tensor]:
        """Raw per-push features ``(B, 10)`` (:func:`push_names`) and point indices ``(B,)`` of actions ``(B, 3)``."""
        n_p = self.n_points
        p = point_index(action, n_p) if point_index_ is None else torch.remainder(point_index_.long(), n_p)
        c = self.perimeter_points_body.to(action.dtype).index_select(0, p)
        n = self.normals_body.to(action.dtype).index_select(0, p)
        return push_geometry(c, n, action), p

    def features(
        self, state: torch.Tensor | None, action: torch.Tensor, point_index: torch.Tensor | None = None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Standardised per-push features ``(B, 10)`` and point indices ``(B,)``; ``state`` is ignored."""
        del state
        features, p = self.push_features(action, point_index)
        n = self.n_static
        return (features - self.input_mean[n:]) / self.input_std[n:], p

    def network(self, features: torch.Tensor, p: torch.Tensor) -> torch.Tensor:
        """Standardised per-push features ``(B, 10)`` and indices ``(B,)`` -> standardised ``delta (B, 3)``."""
        n = self.n_static
        table = (self.static_table - self.input_mean[:n]) / self.input_std[:n]
        # the per-point part of the first layer for all n_p points at once, then one row per push
        per_point = self.static_layer(table)
        if self.embedding is not None and self.embedding_layer is not None:
            per_point = per_point + self.embedding_layer(self.embedding)
        h = per_point.index_select(0, p).addmm_(features, self.push_layer.weight.t())
        h = self.act(h)
        for linear in self.linears:
            h = self.act(linear(h))
        out = self.output_layer(h)
        if self.length_scaled:  # the raw push length from its standardised column
            length = features[:, _L_COLUMN] * self.input_std[n + _L_COLUMN] + self.input_mean[n + _L_COLUMN]
            out = out * length[:, None]
        return out

    # ------------------------------------------------------------------ the invariant interface
    def displacement(self, action: torch.Tensor, point_index: torch.Tensor | None = None) -> torch.Tensor:
        """Body-frame displacements ``(B, 3)`` ``[dx_body (m), dy_body (m), dtheta (rad)]`` of actions ``(B, 3)``.

        The same for every world pose: ``model(state, action) == compose(state, model.displacement(action))``.
        No validation (the hot path); ``p`` is rounded and taken modulo ``n_p`` as in ``forward``.
        """
        features, p = self.features(None, action.to(self.cloud_body.dtype), point_index)
        return self.network(features, p) * self.output_std + self.output_mean

    def predict_delta(
        self, state: torch.Tensor, action: torch.Tensor, point_index: torch.Tensor | None = None
    ) -> torch.Tensor:
        """Body-frame displacement ``(B, 3)`` of each push: :meth:`displacement`, ``state`` unused."""
        del state
        return self.displacement(action, point_index)

    def fit_normalization(self, state: torch.Tensor, action: torch.Tensor, next_state: torch.Tensor) -> None:
        """Feature and output statistics of training transitions ``(N, 3)`` each (float64).

        The per-point columns are weighted by how often each point is pushed in the training data, so that
        they are standardised over the training pushes like the per-push columns.
        """
        action64 = action.detach().double().cpu()
        push, p = self.push_features(action64)
        static = self.static_table.double().cpu().index_select(0, p.cpu())
        delta = relative_pose(state.detach().double().cpu(), next_state.detach().double().cpu())
        set_statistics(self, torch.cat([static, push], dim=1), delta)
        if self.length_scaled:  # delta = l * g: standardise g = delta / l (no offset, so l = 0 moves nothing)
            per_metre = delta / push[:, _L_COLUMN : _L_COLUMN + 1].clamp_min(1e-3)
            std = per_metre.std(0, unbiased=False)
            self.output_mean.zero_()
            self.output_std.copy_(torch.where(std > 1e-9, std, torch.ones_like(std)))

    def config(self) -> dict[str, Any]:
        """``{"hidden": [256, 256, 256], "neighbours": 2, "activation": "silu", "length_scaled": True,
        "point_embedding": 0}``."""
        return {"hidden": list(self.hidden), "neighbours": self.neighbours, "activation": self.activation,
                "length_scaled": self.length_scaled, "point_embedding": self.point_embedding}

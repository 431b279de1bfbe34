"""The shape-general dynamics model ``pointnet``: it reads the shape, so one set of weights pushes any shape.

The paper's networks take a one-hot push index, so each new shape needs its own data and model; their
future work is a network that reads the shape. ``pointnet`` does, and is SE(2)-invariant like ``geo``:

- **Shape embedding.** A PointNet/DeepSets encoder (a shared per-point MLP, then max- and mean-pooling,
  permutation invariant) over :data:`N_OUTLINE` outline samples of the shape, evenly spaced by arc length,
  each ``[x, y, n_x, n_y]`` in the body frame (m; outward unit normal), plus two global scalars of the
  footprint (area and radius of gyration about the centroid, which set the friction's resistance to
  turning), and the shape's body cloud as interior tokens (the area-uniform points where the table's friction
  acts). It is computed once per shape and cached (:meth:`PointNetDynamics.embedding`), not per push.
- **Push inputs** (body frame, as in :mod:`pushmodels.geo`): the contact point ``c`` and outward normal
  ``n``, the outline around the contact at fixed arc-length offsets :data:`ARC_OFFSETS_M` (so the features
  mean the same on every shape, whatever its perimeter table), the push direction ``d = -R(phi) n``, ``l``,
  the moment arm ``c x d`` and ``c . d``, ``cos phi``, ``sin phi`` and products with ``l``.
- **Output**: the body-frame displacement ``delta = [dx_body, dy_body, dtheta]`` composed onto ``x_t``.
- **Frame averaging** (``views``): optionally the prediction is the average over several body frames (turned
  and mirrored, the exact symmetries of planar pushing), each displacement turned back first; fine-tuned
  models use 4 (:func:`view_frames`).

A model object is bound to one shape (its perimeter table and cloud are buffers, as for every
:class:`~pushmodels.base.DynamicsModel`, so MPPI, evaluation and checkpoints treat it like any other);
:meth:`PointNetDynamics.for_shape` returns the same weights bound to another shape. :attr:`shape_general`
tells callers that this is allowed. Training over many shapes is :mod:`pushmodels.shape_general`.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
import torch
from torch import nn

from pushdata import ConfigError, Shape
from pushdata.shapes.polygon import points_at_arc
from pushmodels._registry import register_model
from pushmodels.base import DynamicsModel, set_statistics
from pushmodels.features import PUSH_GEOMETRY_NAMES, point_index, push_geometry
from pushmodels.planar import relative_pose, rotate

__all__ = ["PointNetDynamics", "ShapeEncoder", "N_OUTLINE", "ARC_OFFSETS_M", "shape_tables", "N_PUSH_FEATURES",
           "push_features", "static_rows", "rotate_pairs", "mirror_rows", "mirror_push", "rotate_push", "mirror_tokens",
           "rotate_tokens", "view_frames", "check_views", "MAX_VIEWS"]

N_OUTLINE = 64
"""Outline samples the encoder reads per shape."""
ARC_OFFSETS_M = (-0.04, -0.02, -0.01, 0.01, 0.02, 0.04)
"""Arc-length offsets (m, clockwise positive) of the outline points around the contact that enter the input."""
TOKEN_SIZE = 5
"""Per-point encoder input: ``x, y`` (m), ``n_x, n_y`` (outward normal, 0 inside) and 1 for interior points."""
RAY_ANGLES = (-1.0, -0.5, 0.0, 0.5, 1.0)
"""Directions (rad from the outward normal, counter-clockwise positive) of the rays cast from each contact."""
RAY_LENGTH_M = 0.12
"""Longest ray (m): free space farther than this counts as open."""
N_VECTOR_COLUMNS = 4 + 2 * 6
"""Leading per-point columns that are (x, y) vector pairs (c, n, the arc offsets); the rays follow."""
N_PUSH_FEATURES = 10
"""Per-push features: d_x, d_y, l, c x d, c . d, cos phi, sin phi, l d_x, l d_y, l (c x d)."""
_GLOBAL_SCALE = (0.01, 0.05)  # m^2 and m: area and radius of gyration are divided by these
PUSH_PAIRS = (0, 7)
"""Columns of the push features that are (x, y) vectors: ``(d_x, d_y)`` and ``(l d_x, l d_y)``."""
PUSH_ODD = (3, 6, 9)
"""Columns of the push features that change sign under a mirror: ``c x d``, ``sin phi``, ``l (c x d)``."""
MAX_VIEWS = 16
"""Most body frames :class:`PointNetDynamics` averages its prediction over."""


def static_rows(polygon: np.ndarray, arcs: np.ndarray) -> np.ndarray:
    """Per-point input rows at arc lengths ``arcs`` (m, clockwise from vertex 0) of a clockwise polygon.

    Each row is ``[c_x, c_y, n_x, n_y]``, then the offsets from ``c`` of the outline points at
    :data:`ARC_OFFSETS_M` around it (body frame, metres), then the free lengths of rays cast outwards at
    :data:`RAY_ANGLES` from the normal (m, see :func:`_ray_lengths`).
    """
    points, normals = points_at_arc(polygon, arcs)
    columns = [points, normals]
    for offset in ARC_OFFSETS_M:
        around, _ = points_at_arc(polygon, arcs + offset)
        columns.append(around - points)
    columns.append(_ray_lengths(polygon, points, normals))
    return np.concatenate(columns, axis=1)


def _ray_lengths(polygon: np.ndarray, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Free distance (m, capped at :data:`RAY_LENGTH_M`) from each contact outwards along :data:`RAY_ANGLES`.

    Short rays mean the contact lies in a notch or an inner corner, where the rod meets more of the body
    than the contact point (it can be trapped and carry the object along).
    """
    import shapely

    body = shapely.Polygon(polygon)
    boundary = body.exterior
    start = points + 1e-4 * normals
    out = np.empty((len(points), len(RAY_ANGLES)))
    for k, angle in enumerate(RAY_ANGLES):
        c, s = math.cos(angle), math.sin(angle)
        direction = np.stack([c * normals[:, 0] - s * normals[:, 1], s * normals[:, 0] + c * normals[:, 1]], axis=1)
        rays = shapely.linestrings(np.stack([start, start + RAY_LENGTH_M * direction], axis=1))
        hits = shapely.intersection(rays, boundary)
        distance = shapely.distance(shapely.points(start), hits)
        out[:, k] = np.where(shapely.is_empty(hits), RAY_LENGTH_M, np.nan_to_num(distance, nan=RAY_LENGTH_M))
    return np.minimum(out, RAY_LENGTH_M)


def shape_tables(shape: Shape) -> dict[str, np.ndarray]:
    """What ``pointnet`` reads of a shape, in the body frame (float64 numpy).

    Returns:
        ``outline`` ``(N_OUTLINE + n_cloud, 5)`` tokens: the outline samples ``[x, y, n_x, n_y, 0]`` and the
        body cloud ``[x, y, 0, 0, 1]`` (area-uniform interior points: where the table's friction acts);
        ``static`` ``(n_p, N_VECTOR_COLUMNS + len(RAY_ANGLES))``: per perimeter point the row of
        :func:`static_rows`;
        ``global`` ``(2,)``: area and radius of gyration, scaled to order 1.
    """
    polygon = np.asarray(shape.polygon_body, dtype=float)
    perimeter = shape.perimeter
    arcs = (np.arange(N_OUTLINE) + 0.5) * perimeter / N_OUTLINE
    outline_points, outline_normals = points_at_arc(polygon, arcs)
    n_p = shape.n_perimeter
    point_arcs = (np.arange(n_p) + 0.5) * perimeter / n_p  # as the shape's own perimeter table
    x, y = polygon[:, 0], polygon[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cross = x * y1 - x1 * y
    polar = abs(float(np.sum(cross * (x * x + x * x1 + x1 * x1 + y * y + y * y1 + y1 * y1)) / 12.0))
    gyration = math.sqrt(polar / shape.area)
    interior = np.asarray(shape.cloud_body, dtype=float)
    outline_tokens = np.concatenate([outline_points, outline_normals, np.zeros((N_OUTLINE, 1))], axis=1)
    interior_tokens = np.concatenate([interior, np.zeros((len(interior), 2)), np.ones((len(interior), 1))], axis=1)
    return {
        "outline": np.concatenate([outline_tokens, interior_tokens], axis=0),
        "static": static_rows(polygon, point_arcs),
        "global": np.array([shape.area / _GLOBAL_SCALE[0], gyration / _GLOBAL_SCALE[1]]),
    }


# ---------------------------------------------------------------------- the symmetries of planar pushing
def rotate_pairs(values: torch.Tensor, angle: torch.Tensor, n_pairs: int | None = None) -> torch.Tensor:
    """Rotate the first ``n_pairs`` ``(x, y)`` column pairs of ``values (B, F)`` (all when None) by per-row angles
    ``(B,)`` (rad, counter-clockwise); the other columns are copied."""
    width = values.shape[1] if n_pairs is None else 2 * n_pairs
    out = values.clone()
    pairs = values[:, :width].reshape(len(values), -1, 2)
    out[:, :width] = rotate(pairs, angle[:, None]).reshape(len(values), width)
    return out


def mirror_rows(static: torch.Tensor) -> torch.Tensor:
    """Per-point rows ``(B, F)`` of :func:`static_rows` mirrored about the body x axis: y components negate, the
    arc offsets and the rays reverse order (clockwise becomes counter-clockwise)."""
    out = static.clone()
    out[:, 1:N_VECTOR_COLUMNS:2] = -out[:, 1:N_VECTOR_COLUMNS:2]
    offsets = out[:, 4:N_VECTOR_COLUMNS].reshape(len(out), len(ARC_OFFSETS_M), 2)
    out[:, 4:N_VECTOR_COLUMNS] = offsets.flip(1).reshape(len(out), -1)
    out[:, N_VECTOR_COLUMNS:] = out[:, N_VECTOR_COLUMNS:].flip(1)
    return out


def mirror_push(push: torch.Tensor) -> torch.Tensor:
    """Push features ``(B, 10)`` of the push mirrored about the body x axis."""
    out = push.clone()
    for column in PUSH_PAIRS:
        out[:, column + 1] = -out[:, column + 1]
    for column in PUSH_ODD:
        out[:, column] = -out[:, column]
    return out


def rotate_push(push: torch.Tensor, angle: torch.Tensor) -> torch.Tensor:
    """Push features ``(B, 10)`` with the body frame turned by per-row angles ``(B,)`` (rad)."""
    out = push.clone()
    for column in PUSH_PAIRS:
        out[:, column:column + 2] = rotate_pairs(push[:, column:column + 2], angle)
    return out


def check_views(views: Any, name: str = "views") -> int:
    """``views`` as an int when it is 1 or an even number up to :data:`MAX_VIEWS`.

    Raises:
        ConfigError: anything else (``name`` is the option's name in the message).
    """
    if (isinstance(views, bool) or not isinstance(views, (int, np.integer))
            or not (views == 1 or (2 <= views <= MAX_VIEWS and views % 2 == 0))):
        raise ConfigError(f"{name}={views!r} must be 1 or an even number up to {MAX_VIEWS} (rotations, each also "
                          "mirrored).")
    return int(views)


def mirror_tokens(tokens: torch.Tensor) -> torch.Tensor:
    """Shape tokens ``(..., 5)`` (:func:`shape_tables`) mirrored about the body x axis: ``y`` and ``n_y`` negate."""
    out = tokens.clone()
    out[..., 1] = -out[..., 1]
    out[..., 3] = -out[..., 3]
    return out


def rotate_tokens(tokens: torch.Tensor, angle: torch.Tensor) -> torch.Tensor:
    """Shape tokens ``(..., M, 5)`` with the body frame turned by ``angle`` (rad, shape ``(...)``): the point and
    its normal turn, the interior flag stays."""
    turned = rotate(tokens[..., :4].reshape(*tokens.shape[:-1], 2, 2), angle[..., None, None])
    return torch.cat([turned.reshape(*tokens.shape[:-1], 4), tokens[..., 4:]], dim=-1)


def view_frames(views: int) -> list[tuple[float, bool]]:
    """The body frames ``(angle in rad, mirrored)`` a prediction with ``views`` views is averaged over.

    One view is the body frame itself; an even number ``2 k`` is ``k`` rotations evenly spaced over the turn,
    each as it is and mirrored.
    """
    if views == 1:
        return [(0.0, False)]
    turns = views // 2
    return [(2 * math.pi * k / turns, mirrored) for k in range(turns) for mirrored in (False, True)]


def _widths(name: str, value: Any) -> tuple[int, ...]:
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) or not value:
        raise ConfigError(f"{name} must be a non-empty list of layer widths, got {value!r}.")
    for width in value:
        if isinstance(width, bool) or not isinstance(width, numbers.Integral) or not 1 <= int(width) <= 4096:
            raise ConfigError(f"each {name} width must be an integer in [1, 4096], got {width!r}.")
    return tuple(int(w) for w in value)


class ShapeEncoder(nn.Module):
    """PointNet/DeepSets encoder: ``(S, M, 5)`` point tokens and ``(S, 2)`` globals -> ``(S, embed_dim)``.

    A shared per-point MLP, max- and mean-pooled over the ``M`` points (permutation invariant), concatenated
    with the global scalars and projected.
    """

    def __init__(self, widths: Sequence[int], embed_dim: int) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        previous = TOKEN_SIZE
        for width in widths:
            layers += [nn.Linear(previous, width), nn.SiLU()]
            previous = width
        self.point_mlp = nn.Sequential(*layers)
        self.project = nn.Sequential(nn.Linear(2 * previous + 2, embed_dim), nn.SiLU(),
                                     nn.Linear(embed_dim, embed_dim))

    def forward(self, outline: torch.Tensor, global_: torch.Tensor) -> torch.Tensor:
        """Embed ``S`` shapes: ``outline (S, M, 5)`` body-frame tokens, ``global_ (S, 2)``."""
        h = self.point_mlp(outline)
        pooled = torch.cat([h.max(dim=1).values, h.mean(dim=1), global_], dim=1)
        return self.project(pooled)


def push_features(static: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
    """Per-push features ``(B, 10)`` (:func:`pushmodels.features.push_geometry`) from the raw per-point rows
    ``static (B, F)`` (``c``, ``n`` first) and actions ``(B, 3)``."""
    return push_geometry(static[:, 0:2], static[:, 2:4], action)


@register_model("pointnet", default_epochs=150)
class PointNetDynamics(DynamicsModel):
    """Shape-general, SE(2)-invariant dynamics: a PointNet shape embedding plus body-frame push geometry.

    Args:
        shape: the shape this object is bound to (any shape: see :meth:`for_shape`).
        hidden: widths of the dynamics MLP's hidden layers.
        encoder: widths of the encoder's per-point MLP.
        embed_dim: size of the shape embedding.
        views: body frames the prediction is averaged over (:func:`view_frames`; frame averaging, as test-time
            augmentation): 1, or an even number up to :data:`MAX_VIEWS`. The network sees every push in each
            frame (turned, and mirrored with its shape) and the displacements are turned back and averaged, so
            the result is closer to exactly invariant and has less variance, at ``views`` times the compute.
            Training steps (:mod:`pushmodels.shape_general`, :mod:`pushmodels.train`) are single-frame.
            ``pushctl zoo finetune`` sets 4: a model fine-tuned on a few hundred pushes is less equivariant
            than the pretrained one.

    Attributes:
        invariant: ``True`` (see :meth:`displacement`). shape_general: ``True``: the weights hold for every
            shape; bind them to another with :meth:`for_shape`.
    """

    invariant: ClassVar[bool] = True
    shape_general: ClassVar[bool] = True
    static_table: torch.Tensor
    outline: torch.Tensor
    global_features: torch.Tensor

    def __init__(self, shape: Shape, hidden: Sequence[int] = (256, 256, 256), encoder: Sequence[int] = (64, 128, 256),
                 embed_dim: int = 128, views: int = 1) -> None:
        super().__init__(shape, pose_inputs=False)
        self.hidden = _widths("hidden", hidden)
        self.encoder_widths = _widths("encoder", encoder)
        self.embed_dim = _widths("embed_dim", [embed_dim])[0]
        self.views: int = check_views(views)
        tables = shape_tables(shape)
        self.register_buffer("static_table", torch.tensor(tables["static"], dtype=torch.float32), persistent=False)
        self.register_buffer("outline", torch.tensor(tables["outline"], dtype=torch.float32), persistent=False)
        self.register_buffer("global_features", torch.tensor(tables["global"], dtype=torch.float32),
                             persistent=False)
        n_static = self.static_table.shape[1]
        self.register_buffer("input_mean", torch.zeros(n_static + N_PUSH_FEATURES))
        self.register_buffer("input_std", torch.ones(n_static + N_PUSH_FEATURES))
        self.encoder = ShapeEncoder(self.encoder_widths, self.embed_dim)
        self.static_layer = nn.Linear(n_static, self.hidden[0])
        self.push_layer = nn.Linear(N_PUSH_FEATURES, self.hidden[0], bias=False)
        self.embed_layer = nn.Linear(self.embed_dim, self.hidden[0], bias=False)
        self.linears = nn.ModuleList(nn.Linear(a, b) for a, b in zip(self.hidden[:-1], self.hidden[1:]))
        self.output_layer = nn.Linear(self.hidden[-1], 3)
        self.act = nn.SiLU()
        self._cached_embedding: torch.Tensor | None = None
        self._cached_views: tuple[int, torch.Tensor, torch.Tensor] | None = None

    # ------------------------------------------------------------------ binding and caching
    def for_shape(self, shape: Shape) -> PointNetDynamics:
        """The same weights and normalisation bound to ``shape`` (a new model, in this one's mode and device)."""
        bound = PointNetDynamics(shape, **self.config())
        keep = {k: v for k, v in self.state_dict().items() if k not in ("perimeter_points_body", "cloud_body")}
        bound.load_state_dict(keep, strict=False)
        return bound.to(self.device).train(self.training)

    def train(self, mode: bool = True) -> PointNetDynamics:
        """Switch mode; forgets the cached embeddings (weights may change while training)."""
        self._cached_embedding = None
        self._cached_views = None
        return super().train(mode)

    def embedding(self) -> torch.Tensor:
        """The bound shape's embedding ``(embed_dim,)``; cached in eval mode (computed once per shape)."""
        if self.training:
            return self.encoder(self.outline[None], self.global_features[None])[0]
        if self._cached_embedding is None or self._cached_embedding.device != self.outline.device:
            with torch.inference_mode(False), torch.no_grad():  # a normal tensor, usable outside inference mode
                self._cached_embedding = self.encoder(self.outline[None], self.global_features[None])[0]
        return self._cached_embedding

    def _load_from_state_dict(self, *args: Any, **kwargs: Any) -> None:  # new weights: a new embedding
        self._cached_embedding = None
        self._cached_views = None
        super()._load_from_state_dict(*args, **kwargs)

    def _view_tables(self) -> tuple[torch.Tensor, torch.Tensor]:
        """Per view: the bound shape's per-point rows ``(V, n_p, F)`` and embedding ``(V, embed_dim)`` in that
        frame; cached in eval mode, like :meth:`embedding`."""
        cached = self._cached_views
        if (cached is not None and not self.training and cached[0] == self.views
                and cached[1].device == self.outline.device):
            return cached[1], cached[2]
        frames = view_frames(self.views)
        tables, outlines = [], []
        # normal tensors, usable outside inference mode (as in :meth:`embedding`)
        with torch.inference_mode(False), torch.set_grad_enabled(self.training):
            for angle, mirrored in frames:
                rows, outline = self.static_table, self.outline
                if mirrored:
                    rows, outline = mirror_rows(rows), mirror_tokens(outline)
                tables.append(rotate_pairs(rows, rows.new_full((len(rows),), angle), N_VECTOR_COLUMNS // 2))
                outlines.append(rotate_tokens(outline, outline.new_tensor(angle)))
            embeddings = self.encoder(torch.stack(outlines), self.global_features.expand(len(frames), -1))
            result = (torch.stack(tables), embeddings)
        if not self.training:
            self._cached_views = (self.views, *result)
        return result

    # ------------------------------------------------------------------ the network
    def network_batch(self, static: torch.Tensor, push: torch.Tensor, embedding: torch.Tensor) -> torch.Tensor:
        """Standardised ``delta (B, 3)`` from raw per-point rows ``(B, F)``, raw push features ``(B, 10)`` and
        per-row shape embeddings ``(B, embed_dim)`` (the multi-shape training path)."""
        n = static.shape[1]
        static_n = (static - self.input_mean[:n]) / self.input_std[:n]
        push_n = (push - self.input_mean[n:]) / self.input_std[n:]
        h = self.static_layer(static_n) + self.push_layer(push_n) + self.embed_layer(embedding)
        h = self.act(h)
        for linear in self.linears:
            h = self.act(linear(h))
        return self.output_layer(h)

    def features(self, state: torch.Tensor | None, action: torch.Tensor,
                 point_index_: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """Raw per-push features ``(B, 10)`` and point indices ``(B,)``; ``state`` is not used (invariant)."""
        del state
        action = action.to(self.cloud_body.dtype)
        p = point_index(action, self.n_points) if point_index_ is None else torch.remainder(point_index_.long(),
                                                                                          self.n_points)
        return push_features(self.static_table.index_select(0, p), action), p

    def network(self, features: torch.Tensor, p: torch.Tensor) -> torch.Tensor:
        """Standardised ``delta (B, 3)`` from the features of :meth:`features` and the bound shape's embedding."""
        embedding = self.embedding().expand(len(p), -1)
        return self.network_batch(self.static_table.index_select(0, p), features, embedding)

    def displacement(self, action: torch.Tensor, point_index_: torch.Tensor | None = None) -> torch.Tensor:
        """Body-frame displacements ``(B, 3)`` ``[dx_body (m), dy_body (m), dtheta (rad)]`` of actions ``(B, 3)``.

        The same for every world pose. ``p`` is rounded and taken modulo ``n_p``; no validation (hot path).
        With ``views > 1`` the average over :func:`view_frames` (each turned back to the body frame).
        """
        push, p = self.features(None, action, point_index_)
        if self.views == 1:
            return self.network(push, p) * self.output_std + self.output_mean
        tables, embeddings = self._view_tables()
        total = torch.zeros(len(p), 3, dtype=push.dtype, device=push.device)
        for k, (angle, mirrored) in enumerate(view_frames(self.views)):
            seen = mirror_push(push) if mirrored else push
            turn = seen.new_full((len(p),), angle) if angle else None  # turning by 0 changes no bit
            if turn is not None:
                seen = rotate_push(seen, turn)
            out = self.network_batch(tables[k].index_select(0, p), seen, embeddings[k].expand(len(p), -1))
            out = out * self.output_std + self.output_mean
            if turn is not None:
                out = torch.cat([rotate_pairs(out[:, :2], -turn), out[:, 2:]], dim=1)
            total += out * out.new_tensor([1.0, -1.0, -1.0]) if mirrored else out
        return total / len(embeddings)

    def predict_delta(self, state: torch.Tensor, action: torch.Tensor,
                      point_index: torch.Tensor | None = None) -> torch.Tensor:
        """Body-frame displacement ``(B, 3)``: :meth:`displacement` (``state`` is not used)."""
        del state
        return self.displacement(action, point_index)

    def fit_normalization(self, state: torch.Tensor, action: torch.Tensor, next_state: torch.Tensor) -> None:
        """Feature and output statistics of this shape's training transitions ``(N, 3)`` each (float64).

        Multi-shape training sets them over all shapes instead (:mod:`pushmodels.shape_general`).
        """
        action64 = action.detach().double().cpu()
        p = point_index(action64, self.n_points)
        static = self.static_table.double().cpu().index_select(0, p)
        features = torch.cat([static, push_features(static, action64)], dim=1)
        delta = relative_pose(state.detach().double().cpu(), next_state.detach().double().cpu())
        set_statistics(self, features, delta)

    def input_layout(self) -> list[str]:
        """Names of the inputs (``config.json``): per-point columns, per-push features, the shape tokens."""
        offsets = [f"offset{o:+.2f}_{axis}" for o in ARC_OFFSETS_M for axis in ("x", "y")]
        rays = [f"ray{a:+.1f}rad" for a in RAY_ANGLES]
        return ["c_x", "c_y", "n_x", "n_y", *offsets, *rays, *PUSH_GEOMETRY_NAMES,
                f"shape: {N_OUTLINE} outline [x, y, n_x, n_y, 0] + cloud [x, y, 0, 0, 1] tokens, area, gyration"]

    def config(self) -> dict[str, Any]:
        """Architecture options: ``hidden``, ``encoder``, ``embed_dim`` and ``views`` (only when not 1, so the
        configs of single-view checkpoints stay as they were)."""
        config: dict[str, Any] = {"hidden": list(self.hidden), "encoder": list(self.encoder_widths),
                                  "embed_dim": self.embed_dim}
        if self.views != 1:
            config["views"] = self.views
        return config

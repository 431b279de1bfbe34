"""A cost-to-go that knows the obstacles: a geodesic distance over the object's configuration space.

:func:`build_field` discretises the configuration space ``(x, y, theta)`` of the object's centre over the
workspace (``FieldConfig.resolution`` m cells, ``FieldConfig.headings`` headings) and marks a configuration
*blocked* when the shape's own footprint, placed there, overlaps a task box grown by ``FieldConfig.margin``
(the shape is rasterised at each heading and the boxes are dilated by it: a discrete Minkowski sum), or when
the centre lies outside the workspace (less ``FieldConfig.workspace_margin``). Dijkstra
(:func:`scipy.sparse.csgraph.dijkstra`) then runs from the goal over the free configurations: a step to one
of the 16 neighbours of a cell (the 8 around it and the 8 knight's moves, so that straight lines cost within
3 % of their length in any direction) costs its length (m), and a step to the next heading costs
``turn_radius * dtheta`` (m), by default the mean distance of the shape's cloud points from its centroid: a
pure rotation by ``dtheta`` moves those points by that much on average, so the field measures roughly the
mean cloud-point distance *travelled*, the paper's goal metric made to go round obstacles.

The planner does not use the raw field but its **detour** (:attr:`CostToGo.detour`): the same Dijkstra run
once more without the boxes gives the free-space distance on the same grid, and the detour is the difference.
It is zero wherever the boxes do not lengthen the way (the grid's discretisation errors cancel) and grows
with the way round them, so :class:`FieldCost` adds it to the exact straight-line goal distance: where the
boxes do not matter MPPI sees exactly the task cost it always saw, and where they do, the cost falls along
the way round instead of into the wall. Blocked and unreachable configurations read the largest finite
value plus :data:`BLOCKED_EXTRA`.

The lookups (:meth:`CostToGo.detour_torch`, :meth:`CostToGo.value_torch`) are trilinear (``grid_sample`` on
the ``(headings + 1, ny, nx)`` grid, the heading axis closed periodically), batched over ``(K, 3)`` poses.

Cost (measured on the shared 2-core development machine, one torch thread): the default 5 mm x 24 headings
grid over the whole workspace is 141 x 101 x 24 = 342k configurations and builds in 0.4-0.6 s in a quiet hour
and 1.0-1.3 s under load (means over 30 random scenes per shape; up to 2.4 s under heavy load), both Dijkstra
runs included; a lookup of 3000 poses
takes about 0.7 ms, and an MPPI step (K = 3000, T = 4, deep models) with the field takes 1.03-1.15x as long as
without it (BENCHMARKS.md).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import torch
from scipy.signal import fftconvolve
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from pushdata.config import check_config_keys
from pushdata.errors import ConfigError
from pushdata.planar import body_to_world, wrap_angle
from pushdata.shapes import Shape
from pushdata.sim.scene import Box, Workspace
from pushdata.tasks import DEFAULT_WORKSPACE, Task

__all__ = ["FieldConfig", "CostToGo", "build_field", "BLOCKED_EXTRA"]

BLOCKED_EXTRA = 1.0
"""Added (m) to the largest finite field value for blocked or unreachable configurations."""
_MAX_NODES = 5_000_000  # refuse grids that would not fit a planning machine's patience


@dataclass(frozen=True)
class FieldConfig:
    """Resolution and costs of :func:`build_field`.

    Args:
        resolution: cell side (m) of the position grid.
        headings: number of discrete headings over a full turn (>= 4).
        margin: the boxes are grown by this much (m) before the footprint is tested against them. 3 cm by
            default, a little inside the planner's own 4 cm (``CostWeights.obstacle_margin`` of the run): with
            4 cm the way round the obstacle task's box took the wide M 13.6 pushes instead of 10.6 (baseline
            model), with 3 cm 11.4; the planner's penetration cost still keeps the object off the boxes.
        workspace_margin: the centre must stay this far (m) inside the workspace: pushes land 1-2 cm off the
            model's prediction, and a centre outside the workspace ends the run.
        turn_radius: cost (m) of turning by one radian; ``None``: the shape's mean cloud-point radius.
    """

    resolution: float = 0.005
    headings: int = 24
    margin: float = 0.03
    workspace_margin: float = 0.04
    turn_radius: float | None = None

    def __post_init__(self) -> None:
        checks = [
            (_positive(self.resolution) and self.resolution <= 0.1,
             f"resolution={self.resolution!r} must be in (0, 0.1] m"),
            (isinstance(self.headings, int) and not isinstance(self.headings, bool) and 4 <= self.headings <= 360,
             f"headings={self.headings!r} must be an integer in [4, 360]"),
            (_non_negative(self.margin), f"margin={self.margin!r} must be a finite number >= 0 (m)"),
            (_non_negative(self.workspace_margin), f"workspace_margin={self.workspace_margin!r} must be >= 0 (m)"),
            (self.turn_radius is None or _non_negative(self.turn_radius),
             f"turn_radius={self.turn_radius!r} must be None or a number >= 0 (m per rad)"),
        ]
        for ok, message in checks:
            if not ok:
                raise ConfigError(f"FieldConfig: {message}.")

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON dict."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> FieldConfig:
        """Inverse of :meth:`to_dict`."""
        check_config_keys(cls, data)
        return cls(**data)


class CostToGo:
    """The geodesic cost-to-go of one task and shape (made by :func:`build_field`).

    Attributes:
        values: ``(H, ny, nx)`` float64 cost-to-go (m) per heading ``h`` (``theta = -pi + h * 2 pi / H``),
            row ``iy`` (``y = low_y + iy * resolution``) and column ``ix``; ``inf`` where blocked/unreachable.
        free_values: the same without the boxes.
        free: ``(H, ny, nx)`` bool, configurations clear of the (grown) boxes and inside the workspace.
        low: ``(2,)`` world position (m) of cell ``(0, 0)``. resolution: cell side (m).
        turn_radius: cost (m) per radian of turning.
        goal: ``(3,)`` the goal pose. config: the :class:`FieldConfig`. build_seconds: wall time of the build.
    """

    def __init__(self, values: np.ndarray, free_values: np.ndarray, free: np.ndarray, low: np.ndarray,
                 resolution: float, turn_radius: float, goal: np.ndarray, config: FieldConfig,
                 predecessors: np.ndarray, build_seconds: float) -> None:
        self.values, self.free_values, self.free = values, free_values, free
        self.low, self.resolution, self.turn_radius = np.asarray(low, dtype=float), float(resolution), turn_radius
        self.goal, self.config, self.build_seconds = np.asarray(goal, dtype=float), config, float(build_seconds)
        self._predecessors = predecessors
        self.headings = values.shape[0]
        finite = values[np.isfinite(values)]
        ceiling = (float(finite.max()) if finite.size else 0.0) + BLOCKED_EXTRA
        filled = np.where(np.isfinite(values), values, ceiling)
        self._filled = filled
        self._detour = np.maximum(filled - free_values, 0.0)
        self._tensors: dict[tuple[str, torch.device, torch.dtype], torch.Tensor] = {}

    # ------------------------------------------------------------------ numpy queries
    @property
    def shape(self) -> tuple[int, int, int]:
        """``(H, ny, nx)``."""
        return self.values.shape  # type: ignore[return-value]

    def index(self, pose: Any) -> tuple[int, int, int]:
        """Nearest grid node ``(h, iy, ix)`` of a pose ``(3,)`` (clamped to the grid)."""
        x, y, theta = (float(v) for v in np.asarray(pose, dtype=float).reshape(3))
        _, ny, nx = self.values.shape
        ix = int(np.clip(round((x - self.low[0]) / self.resolution), 0, nx - 1))
        iy = int(np.clip(round((y - self.low[1]) / self.resolution), 0, ny - 1))
        h = int(round((float(wrap_angle(theta)) + math.pi) / (2 * math.pi / self.headings))) % self.headings
        return h, iy, ix

    def pose_of(self, node: tuple[int, int, int]) -> np.ndarray:
        """World pose ``(3,)`` of grid node ``(h, iy, ix)``."""
        h, iy, ix = node
        return np.array([self.low[0] + ix * self.resolution, self.low[1] + iy * self.resolution,
                         float(wrap_angle(-math.pi + h * 2 * math.pi / self.headings))])

    def value(self, pose: Any) -> float:
        """Cost-to-go (m) of a pose ``(3,)``, trilinear; blocked poses read the ceiling."""
        return float(self.value_torch(torch.as_tensor(np.asarray(pose, dtype=float).reshape(1, 3)))[0])

    def reachable(self, pose: Any) -> bool:
        """Whether the nearest node of ``pose`` is free and connected to the goal."""
        return bool(np.isfinite(self.values[self.index(pose)]))

    def path(self, pose: Any) -> np.ndarray:
        """``(n, 3)`` poses of the grid path from the nearest node of ``pose`` to the goal (empty if unreachable)."""
        node = self.index(pose)
        if not np.isfinite(self.values[node]):
            return np.zeros((0, 3))
        shape = self.values.shape
        flat = int(np.ravel_multi_index(node, shape))
        n_nodes = int(np.prod(shape))
        poses = []
        while 0 <= flat < n_nodes:
            poses.append(self.pose_of(tuple(int(i) for i in np.unravel_index(flat, shape))))  # type: ignore[arg-type]
            flat = int(self._predecessors[flat])
        poses.append(self.goal.copy())
        return np.array(poses)

    def waypoint(self, pose: Any, ahead: float) -> np.ndarray:
        """The pose on :meth:`path` whose cost-to-go is ``ahead`` (m) below that of ``pose`` (the goal at most)."""
        path = self.path(pose)
        if len(path) == 0:
            return self.goal.copy()
        start = self.value(pose)
        for candidate in path:
            if self.value(candidate) <= start - ahead:
                return candidate
        return self.goal.copy()

    # ------------------------------------------------------------------ torch lookups
    def value_torch(self, state: torch.Tensor) -> torch.Tensor:
        """``(K,)`` cost-to-go (m) of poses ``state`` ``(K, 3)``, trilinear (blocked: the ceiling)."""
        return self._lookup("value", self._filled, state)

    def detour_torch(self, state: torch.Tensor) -> torch.Tensor:
        """``(K,)`` detour (m): cost-to-go minus the free-space cost-to-go, >= 0, trilinear."""
        return self._lookup("detour", self._detour, state)

    def _lookup(self, name: str, grid: np.ndarray, state: torch.Tensor) -> torch.Tensor:
        key = (name, state.device, state.dtype)
        volume = self._tensors.get(key)
        if volume is None:
            closed = np.concatenate([grid, grid[:1]], axis=0)  # heading H == heading 0: periodic
            volume = torch.tensor(closed, dtype=state.dtype, device=state.device)[None, None]  # (1, 1, H+1, ny, nx)
            self._tensors[key] = volume
        _, ny, nx = grid.shape
        span_x, span_y = (nx - 1) * self.resolution, (ny - 1) * self.resolution
        gx = (state[:, 0] - self.low[0]) * (2.0 / span_x) - 1.0
        gy = (state[:, 1] - self.low[1]) * (2.0 / span_y) - 1.0
        turns = torch.remainder(state[:, 2] + math.pi, 2 * math.pi) / (2 * math.pi)  # [0, 1)
        gh = turns * 2.0 - 1.0
        coords = torch.stack([gx, gy, gh], dim=-1).reshape(1, 1, 1, -1, 3)
        values = torch.nn.functional.grid_sample(volume, coords, mode="bilinear", padding_mode="border",
                                                 align_corners=True)
        return values.reshape(-1)


def build_field(task: Task, shape: Shape, config: FieldConfig | None = None, *,
                workspace: Workspace | None = None) -> CostToGo:
    """The cost-to-go of ``task`` for ``shape`` (see the module docstring).

    Args:
        task: goal and obstacles.
        shape: the pushed shape (its polygon is the footprint, its cloud gives the turn radius).
        config: resolution and costs.
        workspace: where the centre may go; the simulator's default workspace by default.

    Returns:
        The :class:`CostToGo`.

    Raises:
        ConfigError: a grid of more than 5 million configurations (coarsen ``resolution`` or ``headings``).
    """
    started = time.perf_counter()
    config = config if config is not None else FieldConfig()
    region = workspace if workspace is not None else DEFAULT_WORKSPACE
    res, n_h = float(config.resolution), int(config.headings)
    low = np.asarray(region.low, dtype=float)
    high = np.asarray(region.high, dtype=float)
    counts = np.maximum(2, np.floor((high - low) / res + 1e-9).astype(int) + 1)
    nx, ny = int(counts[0]), int(counts[1])
    if n_h * nx * ny > _MAX_NODES:
        raise ConfigError(f"FieldConfig: a {n_h} x {ny} x {nx} grid has more than {_MAX_NODES} configurations; "
                          "use a coarser resolution or fewer headings.")
    turn = config.turn_radius if config.turn_radius is not None else float(
        np.linalg.norm(shape.cloud_body, axis=1).mean())
    free = _free_configurations(task.obstacles, shape, config, low, nx, ny)
    # the grid covers the whole workspace; its rim of workspace_margin is blocked, so that the lookup rises
    # towards the edge (beyond the grid it reads the rim: blocked)
    xs, ys = low[0] + np.arange(nx) * res, low[1] + np.arange(ny) * res
    inside_x = (xs >= low[0] + config.workspace_margin - 1e-9) & (xs <= high[0] - config.workspace_margin + 1e-9)
    inside_y = (ys >= low[1] + config.workspace_margin - 1e-9) & (ys <= high[1] - config.workspace_margin + 1e-9)
    free &= (inside_y[:, None] & inside_x[None, :])[None]
    goal = np.asarray(task.goal, dtype=float)
    values, predecessors = _geodesic(free, goal, low, res, turn)
    free_values, _ = _geodesic(np.ones_like(free), goal, low, res, turn)
    return CostToGo(values, free_values, free, low, res, turn, goal, config, predecessors,
                    time.perf_counter() - started)


# ---------------------------------------------------------------------- internals
def _free_configurations(obstacles: tuple[Box, ...], shape: Shape, config: FieldConfig, low: np.ndarray,
                         nx: int, ny: int) -> np.ndarray:
    """``(H, ny, nx)`` True where the footprint at that configuration clears the grown boxes."""
    n_h, res = int(config.headings), float(config.resolution)
    free = np.ones((n_h, ny, nx), dtype=bool)
    if not obstacles:
        return free
    radius = float(np.linalg.norm(shape.polygon_body, axis=1).max())
    pad = int(math.ceil(radius / res)) + 2
    # obstacle occupancy on the centre grid padded by the shape's radius (cell centres in a grown box);
    # half a cell diagonal more on each of the two rasterisations keeps the discrete sum conservative
    slack = res * math.sqrt(0.5)
    xs = low[0] + (np.arange(nx + 2 * pad) - pad) * res
    ys = low[1] + (np.arange(ny + 2 * pad) - pad) * res
    gx, gy = np.meshgrid(xs, ys)
    occupied = np.zeros(gx.shape, dtype=bool)
    for box in obstacles:
        c, s = math.cos(box.yaw), math.sin(box.yaw)
        dx, dy = gx - box.centre[0], gy - box.centre[1]
        half_x = box.size[0] / 2 + config.margin + slack
        half_y = box.size[1] / 2 + config.margin + slack
        occupied |= (np.abs(c * dx + s * dy) <= half_x) & (np.abs(-s * dx + c * dy) <= half_y)
    from shapely import contains_xy
    from shapely.geometry import Polygon

    offsets = np.arange(-pad, pad + 1) * res
    kx, ky = np.meshgrid(offsets, offsets)
    for h in range(n_h):
        theta = -math.pi + h * 2 * math.pi / n_h
        footprint = Polygon(body_to_world(shape.polygon_body, np.array([0.0, 0.0, theta]))).buffer(slack)
        kernel = contains_xy(footprint, kx.ravel(), ky.ravel()).reshape(kx.shape).astype(float)
        # blocked(c) = any footprint cell p with c + p occupied: correlate occupancy with the kernel
        hits = fftconvolve(occupied.astype(float), kernel[::-1, ::-1], mode="same")
        free[h] = hits[pad:pad + ny, pad:pad + nx] < 0.5
    return free


_MOVES = ((1, 0), (0, 1), (1, 1), (-1, 1), (2, 1), (1, 2), (-1, 2), (-2, 1))  # half of the 16-neighbourhood


def _geodesic(free: np.ndarray, goal: np.ndarray, low: np.ndarray, res: float, turn: float
              ) -> tuple[np.ndarray, np.ndarray]:
    """Dijkstra from ``goal`` over the free nodes of ``free`` ``(H, ny, nx)``: distances and predecessors."""
    n_h, ny, nx = free.shape
    n = n_h * ny * nx
    index = np.arange(n).reshape(free.shape)
    rows, cols, weights = [], [], []
    for mx, my in _MOVES:
        a, b = _pair_regions(index, mx, my)
        ok = free.reshape(-1)[a.reshape(-1)] & free.reshape(-1)[b.reshape(-1)]
        rows.append(a.reshape(-1)[ok])
        cols.append(b.reshape(-1)[ok])
        weights.append(np.full(int(ok.sum()), res * math.hypot(mx, my)))
    turn_cost = max(turn * 2 * math.pi / n_h, 1e-9)
    a, b = index.reshape(-1), np.roll(index, -1, axis=0).reshape(-1)  # heading h -> h + 1 (periodic)
    ok = free.reshape(-1)[a] & free.reshape(-1)[b]
    rows.append(a[ok])
    cols.append(b[ok])
    weights.append(np.full(int(ok.sum()), turn_cost))
    # a virtual source joined to the 8 nodes around the goal by their distance to it
    gx, gy = (goal[0] - low[0]) / res, (goal[1] - low[1]) / res
    gh = (float(wrap_angle(goal[2])) + math.pi) / (2 * math.pi / n_h)
    for h in (math.floor(gh), math.floor(gh) + 1):
        for iy in (math.floor(gy), math.floor(gy) + 1):
            for ix in (math.floor(gx), math.floor(gx) + 1):
                if not (0 <= iy < ny and 0 <= ix < nx):
                    continue
                node = index[h % n_h, iy, ix]
                if not free.reshape(-1)[node]:
                    continue
                dist = res * math.hypot(ix - gx, iy - gy) + turn * abs(h - gh) * 2 * math.pi / n_h
                rows.append(np.array([n]))
                cols.append(np.array([node]))
                weights.append(np.array([max(dist, 1e-12)]))
    graph = coo_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(n + 1, n + 1)).tocsr()
    distances, predecessors = dijkstra(graph, directed=False, indices=n, return_predecessors=True)
    predecessors = predecessors[:n].copy()
    predecessors[predecessors == n] = -1  # the virtual source: the path ends at the goal
    return distances[:n].reshape(free.shape), predecessors


def _pair_regions(index: np.ndarray, mx: int, my: int) -> tuple[np.ndarray, np.ndarray]:
    """Node ids ``a = index[:, iy, ix]`` and ``b = index[:, iy + my, ix + mx]`` wherever both lie on the grid."""
    _, ny, nx = index.shape
    a = index[:, max(0, -my):ny - max(0, my), max(0, -mx):nx - max(0, mx)]
    b = index[:, max(0, my):ny - max(0, -my), max(0, mx):nx - max(0, -mx)]
    return a, b


def _positive(value: Any) -> bool:
    return _non_negative(value) and float(value) > 0.0


def _non_negative(value: Any) -> bool:
    return (not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)
            and value >= 0.0)

"""Approximate convex decomposition: few convex pieces that cover a polygon to within a tolerance.

A physics engine tests every convex piece of a body against everything it may touch, so the number of pieces
sets the cost of a simulation step. The exact decomposition (:func:`pushdata.shapes.polygon.convex_decomposition`)
must resolve every reflex vertex; a smooth outline with shallow concavities then needs many pieces. Here a
part is accepted as soon as its convex hull reaches no farther than ``tolerance`` beyond it, in the spirit of
Lien and Amato's approximate convex decomposition (2006), restricted to cuts between vertices:

1. Start with the whole polygon as the one part.
2. A part's *concavity* is its deepest pocket: the largest distance of its boundary vertices from the convex
   hull edge (the lid) that spans them. Every point of the hull is within that distance of the part (the
   boundary chain under a lid crosses every perpendicular to it within the pocket's depth).
3. A part whose concavity is at most ``tolerance`` becomes a piece (its convex hull). Otherwise it is cut
   along a diagonal from its deepest vertex (the notch) to the vertex that leaves the two halves least
   concave (ties: the shorter cut), and both halves go back to step 2.
4. Cutting from the deepest notch is greedy, so every cut whose two sides together pass step 3 is undone
   (a gear's teeth: 56 pieces without this step, 33 with it; the exact decomposition has 31).

Every cut joins two vertices of the polygon, so the pieces' corners are the polygon's own vertices, and the
union of the pieces covers the polygon and lies within ``tolerance`` of it. Pure numpy, shapely and scipy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from scipy.spatial import ConvexHull

from pushdata.errors import ShapeError
from pushdata.shapes.polygon import signed_area

__all__ = ["ConvexCover", "approximate_convex_decomposition"]

_END_SHRINK = 1e-7
"""A candidate cut is tested for lying inside the part with its ends pulled in by this fraction of its
length (its end points lie on the boundary by construction)."""


@dataclass(frozen=True)
class ConvexCover:
    """Convex pieces covering a polygon, and the cuts between them.

    Attributes:
        pieces: counter-clockwise convex polygons ``(k, 2)``, in the polygon's frame and units.
        cuts: ``(2, 2)`` segments, each joining two vertices of the polygon through its inside, along which
            it was split. A piece edge that lies on a cut is inside the body; every other edge is on its
            surface (an outline edge or a lid over a pocket shallower than the tolerance).
    """

    pieces: list[np.ndarray]
    cuts: list[np.ndarray]

    def surface_edges(self, piece: np.ndarray) -> np.ndarray:
        """Boolean mask ``(k,)``: True where edge ``piece[i] -> piece[i + 1]`` is on the body's surface."""
        ends = np.roll(piece, -1, axis=0)
        surface = np.ones(len(piece), dtype=bool)
        for a, b in self.cuts:
            surface &= ~(_on_segment(piece, a, b) & _on_segment(ends, a, b))
        return surface


def approximate_convex_decomposition(vertices: np.ndarray, tolerance: float) -> ConvexCover:
    """Cover a simple polygon with few convex pieces, each within ``tolerance`` of it.

    Args:
        vertices: ``(V, 2)`` simple polygon, either orientation (any frame; metres in pushctl).
        tolerance: largest distance (same units) by which a piece may reach beyond the polygon, > 0.

    Returns:
        The :class:`ConvexCover`. A convex polygon comes back as itself (one piece, no cut).

    Raises:
        ShapeError: if ``vertices`` is not a simple polygon with positive area or ``tolerance`` is not
            positive.
    """
    points = np.asarray(vertices, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2 or len(points) < 3 or not np.isfinite(points).all():
        raise ShapeError(f"approximate_convex_decomposition needs (V >= 3, 2) finite vertices, got {points.shape}.")
    if not tolerance > 0.0:
        raise ShapeError(f"approximate_convex_decomposition needs a positive tolerance, got {tolerance!r}.")
    if not shapely.Polygon(points).is_valid or signed_area(points) == 0.0:
        raise ShapeError("approximate_convex_decomposition needs a simple polygon with positive area.")
    if signed_area(points) < 0.0:
        points = points[::-1].copy()
    accepted: list[np.ndarray] = []
    cuts: list[tuple[int, int]] = []
    parts = [np.arange(len(points))]
    while parts:
        loop = parts.pop()
        hull, depth, notch = _concavity(points[loop])
        if depth <= tolerance or _reach(points[loop], hull) <= tolerance:
            accepted.append(loop)
            continue
        other = _best_cut(points, loop, notch)
        first, second = _split(loop, notch, other)
        cuts.append((int(loop[notch]), int(loop[other])))
        parts += [second, first]
    accepted, cuts = _merge_across_cuts(points, accepted, cuts, tolerance)
    pieces = [points[loop][_concavity(points[loop])[0]] for loop in accepted]
    return ConvexCover(pieces, [points[list(cut)] for cut in cuts])


def _merge_across_cuts(points: np.ndarray, loops: list[np.ndarray], cuts: list[tuple[int, int]],
                       tolerance: float) -> tuple[list[np.ndarray], list[tuple[int, int]]]:
    """Undo every cut whose two sides together are still within ``tolerance`` of convex.

    Cutting from the deepest notch is greedy: a later cut elsewhere can leave two neighbours across an earlier
    cut that would do as one piece (a gear's teeth, for example). Cuts are retried until none merges.
    """
    parts: list[list[int]] = [loop.tolist() for loop in loops]
    merged_any = True
    while merged_any:
        merged_any = False
        for cut in list(cuts):
            sides = [k for k, part in enumerate(parts) if _has_edge(part, *cut)]
            if len(sides) != 2:
                continue
            joined = _join(parts[sides[0]], parts[sides[1]], *cut)
            hull, depth, _ = _concavity(points[joined])
            if depth <= tolerance or _reach(points[joined], hull) <= tolerance:
                parts = [part for k, part in enumerate(parts) if k not in sides] + [joined]
                cuts.remove(cut)
                merged_any = True
    return [np.asarray(part) for part in parts], cuts


def _has_edge(loop: list[int], i: int, j: int) -> bool:
    """True when ``i`` and ``j`` are neighbours in the cyclic ``loop``."""
    if i not in loop or j not in loop:
        return False
    gap = (loop.index(j) - loop.index(i)) % len(loop)
    return gap in (1, len(loop) - 1)


def _join(first: list[int], second: list[int], i: int, j: int) -> list[int]:
    """One counter-clockwise loop from two counter-clockwise loops that share the edge ``i``-``j``.

    ``first`` runs ``x -> y`` over the shared edge and ``second`` runs ``y -> x``; the joined loop walks
    ``first`` from ``y`` round to ``x`` and then ``second`` from ``x`` round to ``y``.
    """
    k = first.index(i)
    x, y = (i, j) if first[(k + 1) % len(first)] == j else (j, i)
    return _walk(first, y) + _walk(second, x)[1:-1]


def _walk(loop: list[int], start: int) -> list[int]:
    """The cyclic ``loop`` rotated to begin at ``start``."""
    k = loop.index(start)
    return loop[k:] + loop[:k]


def _concavity(part: np.ndarray) -> tuple[np.ndarray, float, int]:
    """Hull vertex positions (counter-clockwise), the deepest pocket's depth and the position of its vertex.

    ``part`` is a counter-clockwise simple polygon ``(k, 2)``. The depth of a vertex is its distance from the
    line of the hull edge (lid) spanning it; hull vertices have depth zero.
    """
    hull = ConvexHull(part).vertices
    start = int(np.argmin(hull))
    hull = np.roll(hull, -start)  # the hull's vertices appear in the same cyclic order along a simple polygon
    lid_start = np.searchsorted(hull, np.arange(len(part)), side="right") - 1
    a = part[hull[lid_start]]
    b = part[hull[(lid_start + 1) % len(hull)]]
    edge = b - a
    offset = part - a
    depth = np.abs(edge[:, 0] * offset[:, 1] - edge[:, 1] * offset[:, 0]) / np.linalg.norm(edge, axis=1)
    notch = int(np.argmax(depth))
    return hull, float(depth[notch]), notch


def _reach(part: np.ndarray, hull: np.ndarray, samples_per_tolerance: int = 8) -> float:
    """An upper bound on how far the convex hull of ``part`` reaches beyond it (same units as ``part``).

    Each lid (hull edge over a pocket) is sampled every ``h``; the largest distance of a sample from the
    pocket's chain, plus ``h / 2`` (distance is 1-Lipschitz along the lid), bounds the reach. ``h`` is the
    lid's deepest pocket depth over ``samples_per_tolerance``, so the bound is tight to about 6 %.
    """
    worst = 0.0
    for k in range(len(hull)):
        first, last = int(hull[k]), int(hull[(k + 1) % len(hull)])
        chain = part[first:last + 1] if last > first else np.concatenate([part[first:], part[:last + 1]])
        if len(chain) <= 2:
            continue  # the lid is an edge of the part
        a, b = chain[0], chain[-1]
        edge = b - a
        length = float(np.linalg.norm(edge))
        depth = float(np.max(np.abs(edge[0] * (chain[:, 1] - a[1]) - edge[1] * (chain[:, 0] - a[0]))) / length)
        step = max(depth / samples_per_tolerance, length * 1e-4)
        t = np.linspace(0.0, 1.0, int(np.ceil(length / step)) + 1)
        samples = a + t[:, None] * edge
        worst = max(worst, float(_distance_to_chain(samples, chain).max()) + step / 2.0)
    return worst


def _distance_to_chain(samples: np.ndarray, chain: np.ndarray) -> np.ndarray:
    """Distance ``(S,)`` of each sample point to the polyline ``chain`` ``(C, 2)``."""
    start, end = chain[:-1], chain[1:]
    edge = end - start
    offset = samples[:, None, :] - start[None, :, :]
    t = np.clip((offset * edge).sum(-1) / np.maximum((edge * edge).sum(-1), 1e-300), 0.0, 1.0)
    nearest = start[None] + t[..., None] * edge[None]
    return np.sqrt(((samples[:, None, :] - nearest) ** 2).sum(-1)).min(axis=1)


def _best_cut(points: np.ndarray, loop: np.ndarray, notch: int) -> int:
    """Position in ``loop`` of the vertex to cut to from ``notch``: the two halves' larger concavity is
    smallest, then the cut is shortest. The notch is a reflex vertex, so some diagonal from it exists."""
    part = points[loop]
    n = len(loop)
    candidates = np.array([j for j in range(n) if (j - notch) % n not in (0, 1, n - 1)])
    start, ends = part[notch], part[candidates]
    near_start = start + _END_SHRINK * (ends - start)
    near_end = ends + _END_SHRINK * (start - ends)
    segments = shapely.linestrings(np.stack([near_start, near_end], axis=1))
    polygon = shapely.Polygon(part)
    shapely.prepare(polygon)
    candidates = candidates[shapely.contains_properly(polygon, segments)]
    best: tuple[float, float, int] | None = None
    for other in candidates.tolist():
        first, second = _split(np.arange(n), notch, other)
        worst = max(_concavity(part[first])[1], _concavity(part[second])[1])
        score = (worst, float(np.linalg.norm(part[other] - start)), other)
        if best is None or score < best:
            best = score
    if best is None:  # cannot happen for a simple polygon; a clear error rather than a loop
        raise ShapeError("approximate_convex_decomposition found no diagonal from a reflex vertex; "
                         "is the outline self-touching?")
    return best[2]


def _split(loop: np.ndarray, i: int, j: int) -> tuple[np.ndarray, np.ndarray]:
    """The two loops left when ``loop`` (counter-clockwise) is cut along the diagonal between positions i, j."""
    low, high = min(i, j), max(i, j)
    return loop[low:high + 1], np.concatenate([loop[high:], loop[:low + 1]])


def _on_segment(points: np.ndarray, a: np.ndarray, b: np.ndarray, eps: float = 1e-12) -> np.ndarray:
    """Boolean ``(k,)``: which ``points`` lie on segment ``a``-``b`` (to ``eps`` times its length)."""
    edge = b - a
    length = float(np.linalg.norm(edge))
    offset = points - a
    across = np.abs(edge[0] * offset[:, 1] - edge[1] * offset[:, 0]) / length
    along = offset @ edge / length
    return (across <= eps * max(length, 1.0)) & (along >= -eps) & (along <= length + eps)

"""Planar polygon geometry: orientation, area, centroid, triangulation and convex decomposition.

All coordinates are 2D, in whatever frame the caller passes (usually the body frame, metres). Poses, frames
and angle wrapping are :mod:`pushdata.planar`'s.
"""

from __future__ import annotations

import mapbox_earcut
import numpy as np

__all__ = [
    "signed_area",
    "polygon_centroid",
    "orient_clockwise",
    "triangulate",
    "convex_decomposition",
    "is_convex",
    "LEGACY_MAX_VERTICES",
    "points_at_arc",
]


def points_at_arc(polygon: np.ndarray, arc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points ``(K, 2)`` and outward unit normals at arc lengths ``arc`` ``(K,)`` (m, clockwise from vertex 0,
    wrapped modulo the perimeter) of a clockwise polygon ``(V, 2)`` (body frame, m)."""
    edges = np.roll(polygon, -1, 0) - polygon
    lengths = np.linalg.norm(edges, axis=1)
    cumulative = np.concatenate([[0.0], np.cumsum(lengths)])
    arc = np.mod(arc, cumulative[-1])
    edge = np.clip(np.searchsorted(cumulative, arc, side="right") - 1, 0, len(edges) - 1)
    frac = (arc - cumulative[edge]) / lengths[edge]
    points = polygon[edge] + frac[:, None] * edges[edge]
    direction = edges[edge] / lengths[edge, None]
    return points, np.stack([-direction[:, 1], direction[:, 0]], axis=1)  # outward for a clockwise polygon


def signed_area(vertices: np.ndarray) -> float:
    """Shoelace area of a closed polygon ``(V, 2)``: positive counter-clockwise, negative clockwise."""
    x, y = vertices[:, 0], vertices[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def polygon_centroid(vertices: np.ndarray) -> np.ndarray:
    """Area centroid ``(2,)`` of a simple polygon ``(V, 2)``."""
    x, y = vertices[:, 0], vertices[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = 0.5 * cross.sum()
    cx = ((x + xn) * cross).sum() / (6.0 * area)
    cy = ((y + yn) * cross).sum() / (6.0 * area)
    return np.array([cx, cy])


def orient_clockwise(vertices: np.ndarray) -> np.ndarray:
    """Return the vertices in clockwise order (the order the perimeter table is numbered in)."""
    return vertices if signed_area(vertices) < 0 else vertices[::-1].copy()


def _cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))


def _point_in_triangle(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> bool:
    return _cross(a, b, p) >= -1e-15 and _cross(b, c, p) >= -1e-15 and _cross(c, a, p) >= -1e-15


LEGACY_MAX_VERTICES = 64
"""Polygons with at most this many vertices keep the original ear clipping and pairwise merge.

They are fast enough there (about 0.14 s at 64 vertices, 17 ms for M) and give the convex pieces every
dataset so far was simulated with, so U, L, M and the generated shapes (the cam family has 48 vertices) keep
bit-identical simulator outcomes. Longer outlines use mapbox-earcut and the adjacency-based merge
(milliseconds at 200 vertices instead of seconds); their pieces differ.
"""


def triangulate(vertices: np.ndarray) -> list[tuple[int, int, int]]:
    """Triangulate a simple polygon (mapbox-earcut; the original ear clipping up to ``LEGACY_MAX_VERTICES``).

    Degenerate (zero-area) triangles from collinear vertices are left out.

    Args:
        vertices: ``(V, 2)`` polygon, any orientation, without a repeated closing vertex.

    Returns:
        Counter-clockwise index triples into ``vertices``.
    """
    if len(vertices) <= LEGACY_MAX_VERTICES:
        return _ear_clip(vertices)
    return _earcut(vertices)


def _earcut(vertices: np.ndarray) -> list[tuple[int, int, int]]:
    v = np.array(vertices, dtype=np.float64, order="C")  # a writeable contiguous copy (earcut needs one)
    flat = mapbox_earcut.triangulate_float64(v, np.array([len(v)], dtype=np.uint32))
    tris = np.asarray(flat, dtype=np.int64).reshape(-1, 3)
    a, b, c = v[tris[:, 0]], v[tris[:, 1]], v[tris[:, 2]]
    cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    keep = np.abs(cross) > 1e-15
    tris, clockwise = tris[keep], cross[keep] < 0
    tris[clockwise] = tris[clockwise][:, ::-1]
    if len(tris) == 0:
        raise ValueError("triangulation failed: is the polygon simple?")
    return [(int(i), int(j), int(k)) for i, j, k in tris]


def _ear_clip(vertices: np.ndarray) -> list[tuple[int, int, int]]:
    """The original O(V^3) ear clipping, kept for short outlines (see ``LEGACY_MAX_VERTICES``)."""
    n = len(vertices)
    ccw = signed_area(vertices) > 0
    order = list(range(n)) if ccw else list(range(n))[::-1]
    triangles: list[tuple[int, int, int]] = []
    guard = 0
    while len(order) > 3:
        guard += 1
        if guard > 10 * n * n:
            raise ValueError("triangulation failed: is the polygon simple?")
        m = len(order)
        for k in range(m):
            i_prev, i, i_next = order[k - 1], order[k], order[(k + 1) % m]
            a, b, c = vertices[i_prev], vertices[i], vertices[i_next]
            if _cross(a, b, c) <= 1e-15:  # reflex or degenerate corner: not an ear
                continue
            if any(
                _point_in_triangle(vertices[j], a, b, c)
                for j in order
                if j not in (i_prev, i, i_next) and not np.allclose(vertices[j], a)
                and not np.allclose(vertices[j], b) and not np.allclose(vertices[j], c)
            ):
                continue
            triangles.append((i_prev, i, i_next))
            del order[k]
            break
        else:
            # only collinear corners left: drop one and continue
            del order[0]
    if len(order) == 3 and abs(_cross(*(vertices[j] for j in order))) > 1e-15:
        triangles.append((order[0], order[1], order[2]))
    return triangles


def is_convex(vertices: np.ndarray) -> bool:
    """True when a counter-clockwise polygon ``(V, 2)`` has no reflex corner."""
    n = len(vertices)
    return all(_cross(vertices[k - 1], vertices[k], vertices[(k + 1) % n]) >= -1e-12 for k in range(n))


def convex_decomposition(vertices: np.ndarray) -> list[np.ndarray]:
    """Split a simple polygon into convex pieces exactly (Hertel-Mehlhorn on a triangulation).

    The union of the pieces is the polygon; no approximation is made. At most four times the optimal
    number of pieces are returned, which is plenty for collision geometry. Up to ``LEGACY_MAX_VERTICES``
    vertices the original pairwise merge runs (same pieces as before); above, each diagonal is visited once
    through an edge -> piece dictionary (about linear in the number of vertices).

    Args:
        vertices: ``(V, 2)`` simple polygon.

    Returns:
        A list of ``(k, 2)`` counter-clockwise convex polygons.
    """
    if len(vertices) <= LEGACY_MAX_VERTICES:
        return _merge_pairwise(vertices, [list(t) for t in _ear_clip(vertices)])
    return _merge_by_adjacency(vertices, [list(t) for t in _earcut(vertices)])


def _merge_by_adjacency(vertices: np.ndarray, triangles: list[list[int]]) -> list[np.ndarray]:
    """Hertel-Mehlhorn: drop each diagonal whose removal keeps both of its end corners convex."""
    pieces = dict(enumerate(triangles))
    owner: dict[tuple[int, int], int] = {}  # directed edge (i, j) -> the piece whose CCW loop has it
    for key, loop in pieces.items():
        for i, j in zip(loop, loop[1:] + loop[:1]):
            owner[(i, j)] = key
    diagonals = [(i, j) for (i, j) in owner if i < j and (j, i) in owner]
    for i, j in diagonals:
        first_key, second_key = owner[(i, j)], owner[(j, i)]
        first, second = pieces[first_key], pieces[second_key]
        k, m = first.index(i), second.index(j)
        loop = [first[(k + 1 + t) % len(first)] for t in range(len(first))]  # j ... i along first
        rest = [second[(m + 2 + t) % len(second)] for t in range(len(second) - 2)]  # after i, before j
        candidate = loop + rest
        if not (_convex_corner(vertices, candidate, 0) and _convex_corner(vertices, candidate, len(first) - 1)):
            continue
        del owner[(i, j)], owner[(j, i)]
        pieces[first_key] = candidate
        del pieces[second_key]
        for a, b in zip(rest, rest[1:] + [j]):
            owner[(a, b)] = first_key
        owner[(i, rest[0] if rest else j)] = first_key
    return [vertices[p].copy() for p in pieces.values()]


def _convex_corner(vertices: np.ndarray, loop: list[int], k: int) -> bool:
    n = len(loop)
    return _cross(vertices[loop[k - 1]], vertices[loop[k]], vertices[loop[(k + 1) % n]]) >= -1e-12


def _merge_pairwise(vertices: np.ndarray, pieces: list[list[int]]) -> list[np.ndarray]:
    """The original merge: rescan all pairs after every join (kept for short outlines)."""
    merged = True
    while merged:
        merged = False
        for a in range(len(pieces)):
            for b in range(a + 1, len(pieces)):
                candidate = _merge_along_shared_edge(pieces[a], pieces[b])
                if candidate is not None and is_convex(vertices[candidate]):
                    pieces[a] = candidate
                    del pieces[b]
                    merged = True
                    break
            if merged:
                break
    return [vertices[p].copy() for p in pieces]


def _merge_along_shared_edge(first: list[int], second: list[int]) -> list[int] | None:
    """Join two CCW index loops sharing one edge (i, j) in first and (j, i) in second."""
    n1, n2 = len(first), len(second)
    for k in range(n1):
        i, j = first[k], first[(k + 1) % n1]
        for m in range(n2):
            if second[m] == j and second[(m + 1) % n2] == i:
                # walk first from j around to i, then second from i (exclusive) around to j (exclusive)
                loop = [first[(k + 1 + t) % n1] for t in range(n1)]  # starts at j, ends at i
                rest = [second[(m + 2 + t) % n2] for t in range(n2 - 2)]  # after i, before j
                return loop + rest
    return None

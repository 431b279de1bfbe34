"""Approximate convex decomposition: covers the polygon, stays within the tolerance, and needs few pieces."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon

from pushdata.errors import ShapeError
from pushdata.shapes import Shape, get_shape
from pushdata.shapes.convex_cover import approximate_convex_decomposition
from pushdata.shapes.polygon import LEGACY_MAX_VERTICES, convex_decomposition, is_convex

FAMILY = sorted((Path(__file__).resolve().parents[2] / "shapes" / "family").glob("*.json"))


def cam_outline(n: int, radius: float = 0.05) -> np.ndarray:
    """A smooth three-lobed cam ``(n, 2)`` (counter-clockwise, m), about 10 mm deep between the lobes."""
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    r = radius * (1.0 + 0.2 * np.cos(3.0 * t) + 0.08 * np.sin(5.0 * t))
    return np.stack([r * np.cos(t), r * np.sin(t)], axis=1)


def gear_outline(teeth: int, per_tooth: int = 8, radius: float = 0.06, height: float = 0.004) -> np.ndarray:
    """A gear with square teeth ``height`` tall (m), counter-clockwise."""
    t = np.linspace(0.0, 2.0 * np.pi, teeth * per_tooth, endpoint=False)
    r = radius + height * (np.sin(teeth * t) > 0)
    return np.stack([r * np.cos(t), r * np.sin(t)], axis=1)


def reach_beyond(pieces: list[np.ndarray], polygon: Polygon, spacing: float = 2e-5) -> float:
    """The farthest any point of the pieces lies outside ``polygon`` (m), by dense sampling of their edges."""
    worst = 0.0
    for piece in pieces:
        ring = shapely.segmentize(Polygon(piece).exterior, spacing)
        worst = max(worst, float(shapely.distance(shapely.points(np.asarray(ring.coords)), polygon).max()))
    return worst


def check_cover(vertices: np.ndarray, tolerance: float) -> list[np.ndarray]:
    """Decompose and assert what a cover promises; returns the pieces."""
    polygon = Polygon(vertices)
    cover = approximate_convex_decomposition(vertices, tolerance)
    own_vertices = {tuple(v) for v in np.asarray(vertices).tolist()}
    for piece in cover.pieces:
        assert is_convex(piece)
        assert Polygon(piece).exterior.is_ccw
        assert {tuple(v) for v in piece.tolist()} <= own_vertices  # corners are the polygon's own vertices
    union = shapely.union_all([Polygon(piece) for piece in cover.pieces])
    assert union.buffer(1e-9).covers(polygon)
    assert reach_beyond(cover.pieces, polygon) <= tolerance * 1.001
    assert len(cover.cuts) == len(cover.pieces) - 1
    for cut in cover.cuts:  # every cut runs through the inside, between two vertices
        assert {tuple(cut[0]), tuple(cut[1])} <= own_vertices
        assert polygon.buffer(1e-12).covers(shapely.LineString(cut))
    return cover.pieces


def test_convex_polygon_is_one_piece_without_cuts() -> None:
    square = np.array([[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]])
    cover = approximate_convex_decomposition(square[::-1], 1e-3)  # clockwise input is accepted
    assert len(cover.pieces) == 1 and cover.cuts == []
    assert Polygon(cover.pieces[0]).equals(Polygon(square))
    assert cover.surface_edges(cover.pieces[0]).all()


@pytest.mark.parametrize("name", ["U", "L", "M"])
def test_deep_concavities_are_resolved_exactly(name: str) -> None:
    """The paper's shapes have centimetre-deep notches: every piece is exact (nothing reaches outside)."""
    vertices = get_shape(name).polygon_body
    pieces = check_cover(vertices, 1e-3)
    assert reach_beyond(pieces, Polygon(vertices)) < 1e-9
    assert sum(Polygon(p).area for p in pieces) == pytest.approx(Polygon(vertices).area, rel=1e-9)
    assert len(pieces) <= len(convex_decomposition(vertices))


def test_smooth_cam_needs_far_fewer_pieces_than_the_exact_decomposition() -> None:
    vertices = np.asarray(Polygon(cam_outline(400)).simplify(5e-4).exterior.coords)[:-1]
    exact = convex_decomposition(vertices)
    assert len(check_cover(vertices, 5e-4)) <= 5 < len(exact)
    assert len(check_cover(vertices, 1e-3)) == 3


def test_greedy_cuts_are_merged_back_where_the_union_is_convex_enough() -> None:
    """A gear: cutting tooth by tooth from the deepest notch would leave many redundant cuts."""
    vertices = np.asarray(Polygon(gear_outline(30)).simplify(5e-4).exterior.coords)[:-1]
    pieces = check_cover(vertices, 5e-4)
    assert len(pieces) <= len(convex_decomposition(vertices)) + 4  # about the exact count: a core and 30 teeth


def test_cut_edges_are_inside_and_all_other_edges_are_surface() -> None:
    vertices = get_shape("U").polygon_body
    cover = approximate_convex_decomposition(vertices, 1e-3)
    outline = Polygon(vertices).exterior
    for piece in cover.pieces:
        mask = cover.surface_edges(piece)
        for a, b, surface in zip(piece, np.roll(piece, -1, axis=0), mask):
            on_outline = outline.distance(shapely.Point((a + b) / 2.0)) < 1e-12
            assert surface == on_outline


@pytest.mark.parametrize("path", FAMILY[:40:4], ids=lambda p: p.stem)
def test_generated_shapes_are_covered_within_the_tolerance(path: Path) -> None:
    check_cover(get_shape(path).polygon_body, 1e-3)


@pytest.mark.parametrize("vertices, message", [
    (np.zeros((2, 2)), "V >= 3"),
    (np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]), "simple polygon"),  # a bow tie
    (np.array([[0.0, 0.0], [1.0, 0.0], [np.nan, 1.0]]), "finite"),
])
def test_bad_polygons_are_refused_with_a_clear_error(vertices: np.ndarray, message: str) -> None:
    with pytest.raises(ShapeError, match=message):
        approximate_convex_decomposition(vertices, 1e-3)


def test_non_positive_tolerance_is_refused() -> None:
    with pytest.raises(ShapeError, match="positive tolerance"):
        approximate_convex_decomposition(get_shape("U").polygon_body, 0.0)


# ------------------------------------------------------------------------------------------ collision body
def test_collision_body_of_a_long_outline_uses_the_cover_and_short_ones_stay_exact() -> None:
    from pushdata.sim.body import COLLISION_CONCAVITY_TOLERANCE_M, COLLISION_MARGIN, collision_pieces, object_prisms

    u_shape = get_shape("U")
    for (piece, surface), exact in zip(collision_pieces(u_shape), convex_decomposition(u_shape.polygon_body)):
        np.testing.assert_array_equal(piece, exact)  # up to LEGACY_MAX_VERTICES: the pieces every dataset used
        assert surface.sum() >= 2
    cam = Shape("cam400", cam_outline(400), thickness=0.03)
    assert len(cam.polygon_body) > LEGACY_MAX_VERTICES
    pieces = collision_pieces(cam)
    assert len(pieces) == 3
    assert reach_beyond([p for p, _ in pieces], Polygon(cam.polygon_body)) <= COLLISION_CONCAVITY_TOLERANCE_M + 5e-4
    inset = object_prisms(cam, inset=COLLISION_MARGIN)
    for (piece, surface), prism in zip(pieces, inset):
        assert prism.is_watertight and prism.is_convex
        footprint = Polygon(prism.vertices[prism.vertices[:, 2] < 0.0][:, :2]).convex_hull
        for a, b, on_surface in zip(piece, np.roll(piece, -1, axis=0), surface):
            gap = footprint.exterior.distance(shapely.Point((a + b) / 2.0))
            # surface faces are moved in by the margin; faces on a cut stay put
            assert gap == pytest.approx(COLLISION_MARGIN, abs=1e-6) if on_surface else gap < 1e-9


def test_outline_still_jagged_after_simplifying_is_refused_when_the_simulator_is_built() -> None:
    from pushdata.sim import PushSim
    from pushdata.sim.body import MAX_COLLISION_VERTICES

    t = np.linspace(0.0, 2.0 * np.pi, 300, endpoint=False)
    r = 0.1 + 8e-4 * (np.arange(len(t)) % 2)  # 0.8 mm zig-zag: nothing a 0.5 mm simplification can remove
    jagged = Shape("jagged", np.stack([r * np.cos(t), r * np.sin(t)], 1), thickness=0.03)
    with pytest.raises(ShapeError, match=f"more than the {MAX_COLLISION_VERTICES} a collision body") as info:
        PushSim(jagged)
    assert "\n" not in str(info.value)

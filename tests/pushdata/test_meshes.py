"""Real CAD-like meshes: robust footprints, fast triangulation and merge, simplification, one real push."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
import trimesh
from shapely.geometry import Polygon
from shapely.ops import unary_union

from pushdata.errors import ShapeError
from pushdata.shapes import Shape, get_shape, shape_from_mesh
from pushdata.shapes.polygon import LEGACY_MAX_VERTICES, _ear_clip, convex_decomposition, is_convex, triangulate
from pushdata.shapes.shape import MAX_VERTICES, MESH_SIMPLIFY_TOLERANCE_M


def cam_outline(n: int, radius: float = 0.05) -> np.ndarray:
    """A smooth, slightly non-convex cam-like outline ``(n, 2)`` (counter-clockwise, metres)."""
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    r = radius * (1.0 + 0.2 * np.cos(3.0 * t) + 0.08 * np.sin(5.0 * t))
    return np.stack([r * np.cos(t), r * np.sin(t)], axis=1)


def _write_stl(path: Path, polygon: Polygon, height: float) -> Path:
    trimesh.creation.extrude_polygon(polygon, height=height).export(path)
    return path


# ---------------------------------------------------------------------------------------------- polygon
@pytest.mark.parametrize("n", [200, 400, 5000])
def test_long_outlines_decompose_into_valid_convex_pieces(n: int) -> None:
    outline = cam_outline(n)
    started = time.perf_counter()
    pieces = convex_decomposition(outline)
    elapsed = time.perf_counter() - started
    assert all(is_convex(piece) for piece in pieces)
    union = unary_union([Polygon(piece) for piece in pieces])
    assert union.geom_type == "Polygon"
    assert union.area == pytest.approx(Polygon(outline).area, rel=1e-9)
    assert sum(Polygon(piece).area for piece in pieces) == pytest.approx(Polygon(outline).area, rel=1e-9)
    assert elapsed < (0.1 if n <= 400 else 2.0)  # was 1.3 s at 200 vertices with the pairwise scan


def test_long_outline_triangulation_is_counter_clockwise_and_exact() -> None:
    outline = cam_outline(300)[::-1].copy()  # clockwise input
    triangles = np.array(triangulate(outline))
    a, b, c = (outline[triangles[:, k]] for k in range(3))
    cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    assert (cross > 0).all()
    assert 0.5 * cross.sum() == pytest.approx(Polygon(outline).area, rel=1e-9)


@pytest.mark.parametrize("name", ["U", "L", "M"])
def test_short_outlines_keep_the_original_decomposition(name: str) -> None:
    polygon = get_shape(name).polygon_body
    assert len(polygon) <= LEGACY_MAX_VERTICES
    assert triangulate(polygon) == _ear_clip(polygon)
    assert len(convex_decomposition(polygon)) == {"U": 3, "L": 2, "M": 10}[name]


# ---------------------------------------------------------------------------------------------- footprints
def test_smooth_cam_mesh_in_millimetres_is_one_piece(tmp_path: Path) -> None:
    path = _write_stl(tmp_path / "cam.stl", Polygon(cam_outline(400, radius=50.0)), height=20.0)  # millimetres
    shape = shape_from_mesh(path, scale=0.001)
    exact = Polygon(cam_outline(400))
    assert abs(shape.area - exact.area) <= exact.length * MESH_SIMPLIFY_TOLERANCE_M  # within the tolerance band
    assert shape.thickness == pytest.approx(0.02)
    assert len(shape.polygon_body) < 100  # simplified from 400 to MESH_SIMPLIFY_TOLERANCE_M
    outline = Polygon(shape.polygon_body).exterior
    offset = np.asarray(exact.centroid.coords[0])
    worst = max(outline.distance(Polygon(cam_outline(400) - offset).exterior.interpolate(d, normalized=True))
                for d in np.linspace(0.0, 1.0, 200, endpoint=False))
    assert worst <= MESH_SIMPLIFY_TOLERANCE_M * 1.01


def test_subdivided_mesh_footprint_is_one_piece(tmp_path: Path) -> None:
    mesh = trimesh.creation.extrude_polygon(Polygon(cam_outline(120)), height=0.03).subdivide().subdivide()
    path = tmp_path / "subdivided.obj"
    mesh.export(path)
    shape = get_shape(path)
    assert shape.area == pytest.approx(Polygon(cam_outline(120)).area, rel=5e-3)


def test_mesh_of_two_separate_parts_is_refused(tmp_path: Path) -> None:
    left = trimesh.creation.extrude_polygon(Polygon(cam_outline(60, radius=0.03)), height=0.02)
    right = left.copy()
    right.apply_translation([0.1, 0.0, 0.0])
    path = tmp_path / "two.stl"
    trimesh.util.concatenate([left, right]).export(path)
    with pytest.raises(ShapeError, match="2 separate parts"):
        get_shape(path)


def test_mesh_with_a_round_hole_is_refused(tmp_path: Path) -> None:
    ring = Polygon(cam_outline(200), holes=[cam_outline(100, radius=0.015)[::-1]])
    path = _write_stl(tmp_path / "washer.stl", ring, height=0.01)
    with pytest.raises(ShapeError, match="1 hole"):
        get_shape(path)


def test_footprint_too_detailed_for_the_vertex_limit_is_refused_in_one_line(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    t = np.linspace(0.0, 2.0 * np.pi, 5000, endpoint=False)
    r = 0.2 + rng.uniform(0.0, 0.01, len(t))  # 10 mm of jagged noise: nothing to simplify away
    path = _write_stl(tmp_path / "jagged.stl", Polygon(np.stack([r * np.cos(t), r * np.sin(t)], 1)), 0.02)
    with pytest.raises(ShapeError, match=f"more than the limit of {MAX_VERTICES}") as info:
        get_shape(path)
    assert "\n" not in str(info.value)


def test_5000_vertex_smooth_outline_is_simplified(tmp_path: Path) -> None:
    path = _write_stl(tmp_path / "fine.stl", Polygon(cam_outline(5000)), height=0.02)
    shape = get_shape(path)
    assert len(shape.polygon_body) <= MAX_VERTICES


# ---------------------------------------------------------------------------------------------- simulation
def test_collision_outline_is_exact_for_short_and_simplified_for_long_outlines() -> None:
    from pushdata.sim.body import COLLISION_SIMPLIFY_TOLERANCE_M, collision_outline

    u_shape = get_shape("U")
    assert collision_outline(u_shape) is u_shape.polygon_body
    long_shape = Shape("cam256", cam_outline(256), thickness=0.03)
    outline = collision_outline(long_shape)
    assert len(outline) < 64
    assert Polygon(outline).hausdorff_distance(Polygon(long_shape.polygon_body)) <= COLLISION_SIMPLIFY_TOLERANCE_M
    assert len(convex_decomposition(outline)) < 16


def test_one_real_push_of_a_mesh_part_in_millimetres(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from pushdata.sim import PushSim

    monkeypatch.setenv("PUSHCTL_CACHE_DIR", str(tmp_path / "cache"))
    path = _write_stl(tmp_path / "cam.stl", Polygon(cam_outline(400, radius=50.0)), height=30.0)
    shape = shape_from_mesh(path, scale=0.001)
    with PushSim(shape) as sim:
        start, _ = sim.reset(seed=0)
        bounds = sim.action_bounds
        index = float(shape.reachable_indices[0])
        sim.push(np.array([index, 0.0, bounds.max_push_length]))
        end = sim.get_state()
    assert np.isfinite(end).all()
    assert np.linalg.norm(end[:2] - start[:2]) > 1e-3  # the part moved

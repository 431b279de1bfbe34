"""Shapes: validation, the clockwise perimeter table, reachability, clouds, user shapes from files."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon

from pushdata import ShapeError, get_shape, list_shapes
from pushdata.shapes import Shape
from pushdata.shapes.polygon import convex_decomposition, signed_area


@pytest.mark.parametrize("name", list_shapes())
def test_builtin_shapes_are_panda_sized_and_centred(name: str) -> None:
    shape = get_shape(name)
    assert 0.1 <= shape.extent.max() <= 0.2
    poly = Polygon(shape.polygon_body)
    assert poly.is_valid
    np.testing.assert_allclose([poly.centroid.x, poly.centroid.y], [0, 0], atol=1e-12)


@pytest.mark.parametrize("name", list_shapes())
def test_perimeter_table_is_clockwise_with_outward_unit_normals(name: str) -> None:
    shape = get_shape(name)
    points, normals = shape.perimeter_points_body, shape.perimeter_normals_body
    assert signed_area(points) < 0  # the points themselves go round clockwise
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0)
    body = Polygon(shape.polygon_body)
    outside = shapely.points(points + 1e-4 * normals)
    inside = shapely.points(points - 1e-4 * normals)
    assert not shapely.contains(body, outside).any()
    assert shapely.contains(body, inside).all()
    assert np.allclose(shapely.distance(body.exterior, shapely.points(points)), 0, atol=1e-12)


def test_point_zero_is_at_the_top_and_numbering_goes_right_first() -> None:
    shape = get_shape("U")
    points = shape.perimeter_points_body
    assert points[0, 1] == pytest.approx(shape.polygon_body[:, 1].max())
    assert points[1, 0] > points[0, 0]  # clockwise from the top-left corner: to the right


def test_points_in_narrow_concavities_are_unreachable() -> None:
    # a comb with a 6 mm slot: a 10 mm pusher cannot enter, so the slot's floor is unreachable
    slot = [(0, 0), (0.1, 0), (0.1, 0.1), (0.053, 0.1), (0.053, 0.04), (0.047, 0.04), (0.047, 0.1), (0, 0.1)]
    shape = Shape("comb", np.array(slot), n_perimeter=200, pusher_radius=0.005)
    floor = np.isclose(shape.perimeter_points_body[:, 1], shape.polygon_body[:, 1].min() + 0.04)
    assert floor.any() and not shape.reachable[floor].any()
    wide = get_shape("U", pusher_radius=0.005)  # the U's 70 mm opening takes the pusher
    inner_floor = np.isclose(wide.perimeter_points_body[:, 1], wide.polygon_body[:, 1].min() + 0.04)
    assert wide.reachable[inner_floor].sum() >= 3


def test_cloud_is_inside_and_deterministic() -> None:
    shape = get_shape("L", n_cloud=200)
    assert shape.cloud_body.shape == (200, 2)
    assert shapely.contains_xy(Polygon(shape.polygon_body), *shape.cloud_body.T).all()
    np.testing.assert_array_equal(shape.cloud_body, get_shape("L", n_cloud=200).cloud_body)


@pytest.mark.parametrize(
    ("vertices", "message"),
    [
        ([(0, 0), (0.1, 0)], "at least 3"),
        ([(0, 0), (0.1, 0), (0.2, 0)], "one straight line"),
        ([(0, 0), (0.1, 0.1), (0.1, 0), (0, 0.1)], "self-intersecting"),
        ([(0, 0), (100, 0), (100, 100), (0, 100)], "millimetres"),
        ([(0, 0), (0.001, 0), (0.001, 0.001)], "zero|outside"),
        ([(0, 0), (np.nan, 0), (0.1, 0.1)], "NaN"),
    ],
)
def test_bad_polygons_are_rejected_with_a_clear_message(vertices: list, message: str) -> None:
    with pytest.raises(ShapeError, match=message):
        Shape("bad", np.array(vertices, dtype=float))


def test_bad_physical_parameters_are_rejected() -> None:
    with pytest.raises(ShapeError, match="mass"):
        get_shape("U", mass=-1.0)


def test_unknown_shape_name_suggests_close_ones() -> None:
    with pytest.raises(ShapeError, match="Did you mean 'U'"):
        get_shape("u")


def test_json_shape_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "tee.json"
    tee = [[0, 0], [40, 0], [40, 80], [80, 80], [80, 110], [-40, 110], [-40, 80], [0, 80]]
    path.write_text(json.dumps({"name": "tee", "vertices": tee, "units": "mm", "mass": 0.25}))
    shape = get_shape(path)
    assert shape.name == "tee" and shape.mass == 0.25
    assert shape.extent == pytest.approx([0.12, 0.11])
    assert Shape.from_dict(shape.to_dict()) == shape


def test_json_shape_errors(tmp_path: Path) -> None:
    path = tmp_path / "bad.json"
    path.write_text("{not json")
    with pytest.raises(ShapeError, match="not valid JSON"):
        get_shape(path)
    path.write_text(json.dumps({"vertices": [[0, 0], [0.1, 0], [0.1, 0.1]], "colour": "red"}))
    with pytest.raises(ShapeError, match="unknown keys"):
        get_shape(path)
    with pytest.raises(ShapeError, match="does not exist"):
        get_shape(tmp_path / "missing.json")


def test_mesh_footprint_becomes_the_polygon(tmp_path: Path) -> None:
    import trimesh

    l_outline = Polygon([(0, 0), (0.12, 0), (0.12, 0.04), (0.04, 0.04), (0.04, 0.1), (0, 0.1)])
    mesh = trimesh.creation.extrude_polygon(l_outline, height=0.03)
    path = tmp_path / "ell.stl"
    mesh.export(path)
    shape = get_shape(path)
    assert shape.area == pytest.approx(l_outline.area, rel=1e-4)
    assert shape.thickness == pytest.approx(0.03)
    assert len(shape.polygon_body) == 6


def test_mesh_with_a_hole_is_rejected(tmp_path: Path) -> None:
    import trimesh

    ring = Polygon([(0, 0), (0.1, 0), (0.1, 0.1), (0, 0.1)], holes=[[(0.03, 0.03), (0.07, 0.03), (0.07, 0.07),
                                                                     (0.03, 0.07)]])
    path = tmp_path / "ring.stl"
    trimesh.creation.extrude_polygon(ring, height=0.02).export(path)
    with pytest.raises(ShapeError, match="hole"):
        get_shape(path)


@pytest.mark.parametrize("name", list_shapes())
def test_convex_decomposition_is_exact(name: str) -> None:
    shape = get_shape(name)
    pieces = convex_decomposition(shape.polygon_body)
    union = shapely.union_all([Polygon(p) for p in pieces])
    assert union.symmetric_difference(Polygon(shape.polygon_body)).area < 1e-12
    assert sum(Polygon(p).area for p in pieces) == pytest.approx(shape.area)
    assert all(Polygon(p).convex_hull.area == pytest.approx(Polygon(p).area) for p in pieces)

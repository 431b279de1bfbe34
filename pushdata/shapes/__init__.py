"""Shapes and planar polygon geometry: what is pushed.

Owns the :class:`Shape` (polygon, clockwise perimeter table with outward normals, reachability, body cloud),
the built-in U, L and M, user shapes from JSON or meshes (:mod:`pushdata.shapes.shape`), polygon
algorithms (:mod:`pushdata.shapes.polygon`; the approximate convex decomposition of long outlines,
:mod:`pushdata.shapes.convex_cover`) and drawing a shape (:mod:`pushdata.shapes.plotting`, which
loads matplotlib only when it draws). Everything is in the body frame: origin at the area centroid, metres.
"""

from pushdata.shapes.shape import (
    MAX_EXTENT_M,
    MIN_EXTENT_M,
    Shape,
    get_shape,
    list_shapes,
    register_shape,
    shape_from_json,
    shape_from_mesh,
)

__all__ = [
    "MAX_EXTENT_M",
    "MIN_EXTENT_M",
    "Shape",
    "get_shape",
    "list_shapes",
    "register_shape",
    "shape_from_json",
    "shape_from_mesh",
]

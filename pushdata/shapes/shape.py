"""Planar rigid bodies: the polygon, its clockwise perimeter look-up table and its body-frame point cloud.

A :class:`Shape` is a simple polygon in its **body frame** (metres, origin at the area centroid) with a
thickness (extrusion height), a mass and a friction coefficient. From it the perimeter look-up table of the
paper is derived: ``n_perimeter`` points spread evenly by arc length, **numbered clockwise** starting from the
top-most vertex (largest ``y``, then smallest ``x``), each with its outward unit normal; points where a
cylindrical pusher of ``pusher_radius`` cannot touch the surface along the normal (inside a concavity narrower
than the pusher) are marked unreachable.

Shapes come from the built-in registry (``U``, ``L``, ``M``), a JSON file of vertices, or any mesh file
trimesh loads (its footprint on the ``z = 0`` plane becomes the polygon).
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.geometry import LinearRing, Polygon

from pushdata.errors import ShapeError, unknown_name_message
from pushdata.shapes.polygon import orient_clockwise, points_at_arc, polygon_centroid, signed_area

__all__ = [
    "Shape",
    "register_shape",
    "list_shapes",
    "get_shape",
    "shape_from_json",
    "shape_from_mesh",
    "MESH_SUFFIXES",
    "SHAPE_FILE_SUFFIXES",
    "MIN_EXTENT_M",
    "MAX_EXTENT_M",
    "MAX_VERTICES",
    "MAX_PERIMETER_POINTS",
    "MAX_CLOUD_POINTS",
    "MAX_SHAPE_FILE_BYTES",
    "MAX_MESH_FILE_BYTES",
    "MESH_SIMPLIFY_TOLERANCE_M",
    "MESH_SIMPLIFY_COARSE_TOLERANCE_M",
    "MESH_UNITS",
    "check_shape_name",
    "builtin_mismatch",
]

MIN_EXTENT_M = 0.02
"""Smallest allowed bounding-box side of a shape (metres); smaller objects slip between Panda and table."""
MAX_EXTENT_M = 0.5
"""Largest allowed bounding-box side (metres); a larger object does not fit the Panda's workspace."""

MAX_VERTICES = 1024
"""Most outline vertices a shape may have (after dropping repeated ones). The collision body of an outline over
``LEGACY_MAX_VERTICES`` vertices is simplified and approximated (:func:`pushdata.sim.body.collision_pieces`),
so a long smooth outline pushes as fast as U; the bound keeps hostile files from allocating without limit."""
MAX_PERIMETER_POINTS = 1024
"""Largest perimeter look-up table ``n_perimeter`` (the paper uses 48)."""
MAX_CLOUD_POINTS = 4096
"""Largest body-frame point cloud ``n_cloud`` (the default is 64)."""
MAX_SHAPE_FILE_BYTES = 1_000_000
"""Largest shape JSON file read (a 1,024-vertex outline takes about 50 kB)."""
MAX_MESH_FILE_BYTES = 200_000_000
"""Largest mesh file read."""
MESH_SIMPLIFY_TOLERANCE_M = 1e-4
"""A mesh's footprint is simplified (Douglas-Peucker, shapely's ``simplify``) to within this distance (m)
before it becomes the shape's polygon (perimeter table, cloud, friction cells): a smooth 400-vertex CAD
outline 0.1 m across keeps about 85 vertices. When that leaves more than ``MAX_VERTICES``, the footprint is
simplified to :data:`MESH_SIMPLIFY_COARSE_TOLERANCE_M` instead. The collision body is approximated further
(to 0.5 mm, :func:`pushdata.sim.body.collision_pieces`), since its cost grows with its convex pieces."""
MESH_SIMPLIFY_COARSE_TOLERANCE_M = 5e-4
"""The coarser footprint tolerance (m) for meshes whose outline is too detailed at
:data:`MESH_SIMPLIFY_TOLERANCE_M`; half the collision margin (1 mm) by which convex corners are rounded."""
_MAX_NAME_LENGTH = 64
_NAME_PATTERN = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.+-]*")

_MIN_AREA_M2 = 1e-5


@dataclass(frozen=True)
class Shape:
    """A planar rigid body and the tables derived from it.

    Args:
        name: identifier stored in datasets and checkpoints.
        polygon_body: ``(V, 2)`` vertices in metres. They are re-centred on the area centroid and put in
            clockwise order; the stored attribute is the cleaned polygon.
        thickness: extrusion height in metres.
        mass: kilograms.
        friction: lateral friction coefficient of the object (PyBullet combines it with the table's and the
            pusher's by multiplication).
        n_perimeter: number of perimeter look-up points ``n_p``.
        pusher_radius: radius (m) of the cylindrical pusher, used to mark unreachable points.
        n_cloud: number of body-frame cloud points.
        cloud_seed: seed of the cloud's sampling (the cloud is part of the shape's identity).

    Derived attributes (computed once, read-only):
        perimeter_points_body ``(n_p, 2)``, perimeter_normals_body ``(n_p, 2)`` (outward, unit),
        reachable ``(n_p,)`` bool, cloud_body ``(n_cloud, 2)``, area (m^2), perimeter (m).
    """

    name: str
    polygon_body: np.ndarray
    thickness: float = 0.05
    mass: float = 0.3
    friction: float = 0.4
    n_perimeter: int = 48
    pusher_radius: float = 0.005
    n_cloud: int = 64
    cloud_seed: int = 0
    perimeter_points_body: np.ndarray = field(init=False, repr=False, compare=False)
    perimeter_normals_body: np.ndarray = field(init=False, repr=False, compare=False)
    reachable: np.ndarray = field(init=False, repr=False, compare=False)
    cloud_body: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        check_shape_name(self.name)
        for attr, low, high in (("thickness", 0.005, 0.3), ("mass", 1e-3, 20.0), ("friction", 0.0, 3.0),
                                ("pusher_radius", 5e-4, 0.05)):
            value = getattr(self, attr)
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
                raise ShapeError(f"shape {self.name!r}: {attr} must be a number, got {value!r}.")
            if not (np.isfinite(value) and low <= value <= high):
                raise ShapeError(f"shape {self.name!r}: {attr}={value!r} is outside [{low}, {high}].")
        for attr, low, high in (("n_perimeter", 4, MAX_PERIMETER_POINTS), ("n_cloud", 3, MAX_CLOUD_POINTS),
                                ("cloud_seed", 0, 2**63 - 1)):
            value = getattr(self, attr)
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
                raise ShapeError(f"shape {self.name!r}: {attr} must be an integer, got {value!r}.")
            if not low <= value <= high:
                raise ShapeError(f"shape {self.name!r}: {attr}={value!r} is outside [{low}, {high}].")
        polygon = _clean_polygon(self.name, self.polygon_body)
        object.__setattr__(self, "polygon_body", polygon)
        points, normals = _perimeter_table(polygon, int(self.n_perimeter))
        reachable = _reachable_points(polygon, points, normals, float(self.pusher_radius))
        if not reachable.any():
            raise ShapeError(f"shape {self.name!r}: no perimeter point is reachable by the pusher.")
        object.__setattr__(self, "perimeter_points_body", points)
        object.__setattr__(self, "perimeter_normals_body", normals)
        object.__setattr__(self, "reachable", reachable)
        object.__setattr__(self, "cloud_body", _sample_cloud(polygon, int(self.n_cloud), int(self.cloud_seed)))
        for arr in (polygon, points, normals, reachable, self.cloud_body):
            arr.setflags(write=False)

    # ------------------------------------------------------------------ derived scalars
    @property
    def area(self) -> float:
        """Area in square metres."""
        return abs(signed_area(self.polygon_body))

    @property
    def perimeter(self) -> float:
        """Perimeter length in metres."""
        return float(np.linalg.norm(np.roll(self.polygon_body, -1, 0) - self.polygon_body, axis=1).sum())

    @property
    def reachable_indices(self) -> np.ndarray:
        """Indices ``p`` of the perimeter points the pusher can reach."""
        return np.flatnonzero(self.reachable)

    @property
    def extent(self) -> np.ndarray:
        """Bounding-box side lengths ``(2,)`` in metres."""
        return self.polygon_body.max(0) - self.polygon_body.min(0)

    # ------------------------------------------------------------------ (de)serialisation
    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON description (everything needed to rebuild the shape exactly)."""
        return {
            "name": self.name,
            "polygon_body": self.polygon_body.tolist(),
            "thickness": float(self.thickness),
            "mass": float(self.mass),
            "friction": float(self.friction),
            "n_perimeter": int(self.n_perimeter),
            "pusher_radius": float(self.pusher_radius),
            "n_cloud": int(self.n_cloud),
            "cloud_seed": int(self.cloud_seed),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Shape:
        """Inverse of :meth:`to_dict`; raises :class:`ShapeError` on missing or bad fields."""
        if not isinstance(data, dict):
            raise ShapeError(f"bad shape description: expected a JSON object, got {type(data).__name__}.")
        try:
            kwargs = dict(data)
            kwargs["polygon_body"] = np.asarray(kwargs["polygon_body"], dtype=float)
            return cls(**kwargs)
        except (KeyError, TypeError, ValueError, OverflowError) as exc:
            raise ShapeError(f"bad shape description ({exc}); expected the keys of Shape.to_dict().") from exc

    def same_geometry(self, other: Shape, atol: float = 1e-9) -> bool:
        """True when both shapes have the same polygon, perimeter table and cloud (within ``atol`` metres)."""
        return (
            self.polygon_body.shape == other.polygon_body.shape
            and self.perimeter_points_body.shape == other.perimeter_points_body.shape
            and self.cloud_body.shape == other.cloud_body.shape
            and bool(np.allclose(self.polygon_body, other.polygon_body, atol=atol))
            and bool(np.allclose(self.perimeter_points_body, other.perimeter_points_body, atol=atol))
            and bool(np.array_equal(self.reachable, other.reachable))
            and bool(np.allclose(self.cloud_body, other.cloud_body, atol=atol))
        )

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Shape) and self.to_dict() == other.to_dict()

    def __hash__(self) -> int:
        return hash(json.dumps(self.to_dict(), sort_keys=True))


# ---------------------------------------------------------------------- validation and derived tables
def check_shape_name(name: Any) -> str:
    """Return ``name`` if it is a safe shape name, else raise :class:`ShapeError`.

    Shape names end up in file names (``U.png``, ``datasets/U.h5``, ``checkpoints/deep-U``), so a name read
    from a file must be one plain path component: 1 to 64 letters, digits, ``_``, ``-``, ``+`` or ``.``, not
    starting with ``.`` or ``-`` (no ``/``, ``..``, absolute paths, spaces or control characters).
    """
    if not isinstance(name, str) or len(name) > _MAX_NAME_LENGTH or not _NAME_PATTERN.fullmatch(name):
        shown = repr(name) if len(repr(name)) <= 80 else repr(name)[:77] + "..."
        raise ShapeError(f"shape name {shown} is not allowed: use 1 to {_MAX_NAME_LENGTH} letters, digits, "
                         "'_', '-', '+' or '.' (it becomes part of file names), e.g. \"my_part\".")
    return name


def builtin_mismatch(shape: Shape) -> str | None:
    """Why ``shape`` may not carry the name of a built-in shape (None when it may).

    A shape named ``"U"``, ``"L"`` or ``"M"`` must have that built-in's polygon: names select pretrained
    models and default file names, so a U geometry labelled L would silently use the wrong model.
    """
    factory = _REGISTRY.get(shape.name)
    if factory is None:
        return None
    reference = factory(n_perimeter=int(shape.n_perimeter), pusher_radius=float(shape.pusher_radius),
                        n_cloud=int(shape.n_cloud), cloud_seed=int(shape.cloud_seed))
    if reference.polygon_body.shape == shape.polygon_body.shape and np.allclose(
            reference.polygon_body, shape.polygon_body, atol=1e-6):
        return None
    return (f"the shape is named {shape.name!r} like the built-in shape but has another outline "
            f"({len(shape.polygon_body)} vertices, {shape.extent[0]:.3f} x {shape.extent[1]:.3f} m); "
            "give it its own name")


def _clean_polygon(name: str, vertices: Any) -> np.ndarray:
    try:
        poly = np.asarray(vertices, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        raise ShapeError(f"shape {name!r}: vertices must be a list of [x, y] pairs in metres ({exc}).") from exc
    if poly.ndim != 2 or poly.shape[1] != 2:
        raise ShapeError(f"shape {name!r}: vertices must have shape (V, 2), got {poly.shape}.")
    if not np.isfinite(poly).all():
        raise ShapeError(f"shape {name!r}: vertices contain NaN or infinity.")
    if len(poly) > 1 and np.allclose(poly[0], poly[-1]):
        poly = poly[:-1]  # a repeated closing vertex is allowed
    keep = np.linalg.norm(poly - np.roll(poly, 1, 0), axis=1) > 1e-9
    poly = poly[keep]
    if len(poly) < 3:
        raise ShapeError(f"shape {name!r}: a polygon needs at least 3 distinct vertices, got {len(poly)}.")
    if len(poly) > MAX_VERTICES:
        raise ShapeError(f"shape {name!r}: {len(poly)} vertices, more than the limit of {MAX_VERTICES}; "
                         "simplify the outline (e.g. shapely's simplify with a 1 mm tolerance).")
    spread = np.linalg.svd(poly - poly.mean(0), compute_uv=False)
    if spread[1] <= 1e-9 * max(1.0, float(spread[0])):
        raise ShapeError(f"shape {name!r}: all {len(poly)} vertices lie on one straight line, so the polygon "
                         "has no area; list the corners of the outline.")
    if not LinearRing(poly).is_simple:
        raise ShapeError(
            f"shape {name!r}: the polygon is self-intersecting; list the vertices in order around the "
            "outline without crossing edges."
        )
    area = abs(signed_area(poly))
    if area < _MIN_AREA_M2:
        raise ShapeError(f"shape {name!r}: area {area:.3g} m^2 is (close to) zero; are the units metres?")
    extent = poly.max(0) - poly.min(0)
    if extent.max() > MAX_EXTENT_M or extent.min() < MIN_EXTENT_M:
        raise ShapeError(
            f"shape {name!r}: size {extent[0]:.3g} x {extent[1]:.3g} m is outside "
            f"[{MIN_EXTENT_M}, {MAX_EXTENT_M}] m per side; vertices are in metres (divide millimetres by 1000)."
        )
    centroid = polygon_centroid(poly)
    if np.abs(centroid).max() > 1e-12:  # leave already-centred polygons bit-identical (file round trips)
        poly = poly - centroid
    poly = orient_clockwise(poly)
    start = int(np.lexsort((poly[:, 0], -poly[:, 1]))[0])  # top-most, then left-most vertex
    return np.roll(poly, -start, axis=0).copy()


def _perimeter_table(polygon: np.ndarray, n_points: int) -> tuple[np.ndarray, np.ndarray]:
    """Points at arc lengths ``(k + 0.5) P / n`` clockwise from vertex 0, with outward edge normals."""
    total = np.cumsum(np.linalg.norm(np.roll(polygon, -1, 0) - polygon, axis=1))[-1]  # cumsum, not sum: the same bits
    return points_at_arc(polygon, (np.arange(n_points) + 0.5) * total / n_points)


def _reachable_points(
    polygon: np.ndarray, points: np.ndarray, normals: np.ndarray, pusher_radius: float
) -> np.ndarray:
    """A point is reachable when a pusher disk touching it from outside along the normal clears the body."""
    body = Polygon(polygon)
    centres = points + normals * (pusher_radius * 1.05)
    distances = shapely.distance(body, shapely.points(centres))
    return np.asarray(distances >= pusher_radius, dtype=bool)


def _sample_cloud(polygon: np.ndarray, n_points: int, seed: int) -> np.ndarray:
    """Area-uniform samples inside the polygon (rejection sampling from the bounding box)."""
    rng = np.random.default_rng(seed)
    body = Polygon(polygon)
    low, high = polygon.min(0), polygon.max(0)
    accepted: list[np.ndarray] = []
    count = 0
    while count < n_points:
        candidates = rng.uniform(low, high, size=(4 * n_points, 2))
        inside = shapely.contains_xy(body, candidates[:, 0], candidates[:, 1])
        accepted.append(candidates[inside])
        count += int(inside.sum())
    return np.concatenate(accepted)[:n_points]


# ---------------------------------------------------------------------- built-in shapes and registry
_REGISTRY: dict[str, Callable[..., Shape]] = {}


def register_shape(name: str) -> Callable[[Callable[..., Shape]], Callable[..., Shape]]:
    """Decorator registering a factory ``f(**options) -> Shape`` under ``name``."""

    def decorator(factory: Callable[..., Shape]) -> Callable[..., Shape]:
        if name in _REGISTRY:
            raise ValueError(f"shape {name!r} is already registered")
        _REGISTRY[name] = factory
        return factory

    return decorator


def list_shapes() -> list[str]:
    """Names of the built-in shapes."""
    return sorted(_REGISTRY)


@register_shape("U")
def _u_shape(**options: Any) -> Shape:
    """A U, 0.15 m wide and 0.12 m tall, walls 0.04 m thick, opening towards +y (gap 0.07 m)."""
    vertices = [(0, 0), (0.15, 0), (0.15, 0.12), (0.11, 0.12), (0.11, 0.04), (0.04, 0.04), (0.04, 0.12), (0, 0.12)]
    return Shape("U", np.array(vertices, dtype=float), **options)


@register_shape("L")
def _l_shape(**options: Any) -> Shape:
    """An L, 0.14 m along x and 0.16 m along y, arms 0.045 m thick."""
    vertices = [(0, 0), (0.14, 0), (0.14, 0.045), (0.045, 0.045), (0.045, 0.16), (0, 0.16)]
    return Shape("L", np.array(vertices, dtype=float), **options)


@register_shape("M")
def _m_shape(**options: Any) -> Shape:
    """A block M with serifs (like the University of Michigan logo), 0.18 m wide and 0.13 m tall."""
    vertices = [
        (0, 0), (0.06, 0), (0.06, 0.025), (0.045, 0.025), (0.045, 0.07), (0.09, 0.03), (0.135, 0.07),
        (0.135, 0.025), (0.12, 0.025), (0.12, 0), (0.18, 0), (0.18, 0.025), (0.165, 0.025), (0.165, 0.105),
        (0.18, 0.105), (0.18, 0.13), (0.13, 0.13), (0.09, 0.09), (0.05, 0.13), (0, 0.13), (0, 0.105),
        (0.015, 0.105), (0.015, 0.025), (0, 0.025),
    ]
    return Shape("M", np.array(vertices, dtype=float), **options)


MESH_SUFFIXES = frozenset({".stl", ".obj", ".ply", ".off", ".glb", ".gltf", ".3mf", ".dae"})
"""File suffixes (lower case) :func:`get_shape` reads as meshes (their footprint becomes the polygon)."""
SHAPE_FILE_SUFFIXES = frozenset({".json"}) | MESH_SUFFIXES
"""Every suffix :func:`get_shape` reads as a shape file: JSON polygons and meshes."""


MESH_UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}
"""Length units a mesh file may be in, with the scale to metres (``shape_from_mesh(path, scale=...)``)."""


def get_shape(spec: str | Path, **options: Any) -> Shape:
    """Resolve a built-in name (``"U"``), a JSON file or a mesh file into a :class:`Shape`.

    Args:
        spec: a name from :func:`list_shapes`, or a path to ``*.json`` or a mesh (STL/OBJ/PLY/...).
        **options: constructor overrides such as ``n_perimeter`` or ``mass``.
    """
    text = str(spec)
    if text in _REGISTRY:
        return _REGISTRY[text](**options)
    path = Path(text)
    if path.suffix.lower() == ".json":
        return shape_from_json(path, **options)
    if path.suffix.lower() in MESH_SUFFIXES:
        return shape_from_mesh(path, **options)
    raise ShapeError(unknown_name_message("shape", text, _REGISTRY) + " Or pass a .json or mesh file path.")


def shape_from_json(path: str | Path, **options: Any) -> Shape:
    """Read ``{"name": ..., "vertices": [[x, y], ...], "units": "m"|"cm"|"mm", "thickness": ..., ...}``.

    ``units`` (default metres) scales vertices and thickness. Other keys are :class:`Shape` arguments.
    """
    path = Path(path)
    data = _read_shape_json(path)
    if not isinstance(data, dict) or "vertices" not in data:
        raise ShapeError(f"shape file {str(path)!r} needs a 'vertices' list of [x, y] pairs.")
    units = data.pop("units", "m")
    scale = {"m": 1.0, "cm": 0.01, "mm": 0.001}.get(units) if isinstance(units, str) else None
    if scale is None:
        raise ShapeError(f"shape file {str(path)!r}: 'units' must be one of 'm', 'cm', 'mm', got {units!r}.")
    vertices = data.pop("vertices")
    if not isinstance(vertices, list) or len(vertices) > 4 * MAX_VERTICES:
        count = f"{len(vertices)} entries" if isinstance(vertices, list) else type(vertices).__name__
        raise ShapeError(f"shape file {str(path)!r}: 'vertices' must be a list of at most {MAX_VERTICES} "
                         f"[x, y] pairs, got {count}.")
    if not all(isinstance(v, list) and len(v) == 2 and all(_is_number(c) for c in v) for v in vertices):
        raise ShapeError(f"shape file {str(path)!r}: 'vertices' must be [x, y] number pairs.")
    vertices = np.asarray(vertices, dtype=float) * scale
    if "thickness" in data:
        if not _is_number(data["thickness"]):
            raise ShapeError(f"shape file {str(path)!r}: thickness must be a number, got {data['thickness']!r}.")
        data["thickness"] = float(data["thickness"]) * scale
    name = data.pop("name", _name_from_stem(path))
    allowed = {"thickness", "mass", "friction", "n_perimeter", "pusher_radius", "n_cloud", "cloud_seed"}
    unknown = set(data) - allowed
    if unknown:
        raise ShapeError(f"shape file {str(path)!r}: unknown keys {sorted(unknown)[:5]}; allowed: {sorted(allowed)}.")
    data.update(options)
    shape = Shape(check_shape_name(name), vertices, **data)
    reserved = builtin_mismatch(shape)
    if reserved:
        raise ShapeError(f"shape file {str(path)!r}: {reserved}.")
    return shape


def _name_from_stem(path: Path) -> str:
    """A file's stem as a shape name, with characters that may not appear in names replaced by ``_``."""
    name = re.sub(r"[^A-Za-z0-9_.+-]", "_", path.stem)[:_MAX_NAME_LENGTH]
    return "_" + name[1:] if name[:1] in {".", "-", "+", ""} else name


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _read_shape_json(path: Path) -> Any:
    """The parsed JSON of a shape file, bounded in size and nesting."""
    if not path.is_file():
        raise ShapeError(f"shape file {str(path)!r} does not exist.")
    size = path.stat().st_size
    if size > MAX_SHAPE_FILE_BYTES:
        raise ShapeError(f"shape file {str(path)!r} is {size / 1e6:.1f} MB, more than the limit of "
                         f"{MAX_SHAPE_FILE_BYTES / 1e6:.0f} MB for a shape description.")
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except RecursionError as exc:
        raise ShapeError(f"shape file {str(path)!r} is nested too deeply to be a shape description.") from exc
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ShapeError(f"shape file {str(path)!r} is not valid JSON: {exc}.") from exc


def shape_from_mesh(path: str | Path, scale: float = 1.0, **options: Any) -> Shape:
    """Use the footprint (projection on the ``z = 0`` plane) of a mesh file as the polygon.

    The footprint is the union of the projected triangles (see :func:`_mesh_footprint`), simplified to
    :data:`MESH_SIMPLIFY_TOLERANCE_M` (or :data:`MESH_SIMPLIFY_COARSE_TOLERANCE_M` where the finer one leaves
    more than ``MAX_VERTICES`` vertices); footprints in several pieces or with holes are refused.

    Args:
        path: any mesh trimesh loads (STL, OBJ, PLY, ...).
        scale: multiply mesh coordinates by this to get metres (``0.001`` for millimetre meshes; see
            :data:`MESH_UNITS`).
        **options: :class:`Shape` overrides; ``thickness`` defaults to the mesh's z extent.
    """
    import trimesh

    path = Path(path)
    if not path.is_file():
        raise ShapeError(f"mesh file {str(path)!r} does not exist.")
    if path.stat().st_size > MAX_MESH_FILE_BYTES:
        raise ShapeError(f"mesh file {str(path)!r} is {path.stat().st_size / 1e6:.0f} MB, more than the limit of "
                         f"{MAX_MESH_FILE_BYTES / 1e6:.0f} MB; decimate the mesh first.")
    try:
        mesh = trimesh.load(str(path), force="mesh")
    except Exception as exc:  # trimesh raises many types for bad files
        raise ShapeError(f"mesh file {str(path)!r} could not be read by trimesh: {exc}.") from exc
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise ShapeError(f"mesh file {str(path)!r} holds no triangles.")
    mesh.apply_scale(scale)
    footprint = _mesh_footprint(mesh)
    if footprint.is_empty:
        raise ShapeError(f"mesh file {str(path)!r} has an empty footprint on the z = 0 plane.")
    if footprint.geom_type == "MultiPolygon":
        raise ShapeError(f"mesh file {str(path)!r}: the footprint has {len(footprint.geoms)} separate parts; "
                         "a shape must be one connected piece.")
    if len(footprint.interiors) > 0:
        raise ShapeError(f"mesh file {str(path)!r}: the footprint has {len(footprint.interiors)} hole(s); "
                         "shapes with holes are not supported.")
    low, high = np.asarray(footprint.bounds[:2]), np.asarray(footprint.bounds[2:])
    if (high - low).max() > MAX_EXTENT_M or (high - low).min() < MIN_EXTENT_M:
        raise ShapeError(f"mesh file {str(path)!r}: the footprint is {high[0] - low[0]:.3g} x {high[1] - low[1]:.3g} m "
                         f"at scale {scale:g}, outside [{MIN_EXTENT_M}, {MAX_EXTENT_M}] m per side; is the scale right "
                         "(scale=0.001, --units mm, for millimetre CAD files)?")
    raw_count = len(footprint.exterior.coords) - 1
    for tolerance in (MESH_SIMPLIFY_TOLERANCE_M, MESH_SIMPLIFY_COARSE_TOLERANCE_M):
        vertices = np.asarray(footprint.simplify(tolerance).exterior.coords)[:-1]
        if len(vertices) <= MAX_VERTICES:
            break
    else:
        raise ShapeError(f"mesh file {str(path)!r}: the footprint has {len(vertices)} vertices after simplifying "
                         f"{raw_count} to {MESH_SIMPLIFY_COARSE_TOLERANCE_M * 1e3:g} mm, more than the limit of "
                         f"{MAX_VERTICES}; decimate or smooth the outline in the CAD tool.")
    options.setdefault("thickness", float(np.clip(mesh.extents[2], 0.005, 0.3)))
    shape = Shape(check_shape_name(options.pop("name", _name_from_stem(path))), vertices, **options)
    reserved = builtin_mismatch(shape)
    if reserved:
        raise ShapeError(f"mesh file {str(path)!r}: {reserved}.")
    return shape



def _mesh_footprint(mesh: Any) -> Any:
    """The silhouette seen from above: the union of the xy projections of the upward-facing triangles.

    For a closed mesh the upward faces cover the silhouette once (the downward ones are used when a mesh has
    none facing up). The union is exact, without grid snapping (snapping cracked smooth parts into pieces);
    slivers left between neighbouring projections are closed by a buffer of ``+e`` then ``-e`` with
    ``e = 1e-6`` times the mesh's size, so parts or holes wider than that stay apart and are refused.
    """
    triangles = mesh.vertices[mesh.faces][:, :, :2]
    normal_z = mesh.face_normals[:, 2]
    facing = normal_z > 1e-6
    if not facing.any():
        facing = normal_z < -1e-6
    union = shapely.union_all(shapely.polygons(triangles[facing]))
    closing = 1e-6 * max(float(np.max(mesh.extents[:2])), 1e-9)
    return union.buffer(closing, join_style="mitre").buffer(-closing, join_style="mitre")

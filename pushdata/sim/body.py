"""PyBullet bodies of the pushed object and the table.

The object's collision geometry is a compound of convex prisms (one convex hull per piece; no V-HACD):

* Outlines of up to ``LEGACY_MAX_VERTICES`` (64) vertices, U, L, M and the generated shapes among them, are
  split into convex pieces exactly (:func:`pushdata.shapes.polygon.convex_decomposition`, no approximation),
  as every dataset so far was simulated with.
* Longer outlines (dense JSON outlines, CAD footprints) are simplified to
  :data:`COLLISION_SIMPLIFY_TOLERANCE_M` (:func:`collision_outline`) and then covered by the approximate convex
  decomposition (:mod:`pushdata.shapes.convex_cover`), whose pieces may bridge pockets shallower than
  :data:`COLLISION_CONCAVITY_TOLERANCE_M` (when that gives fewer pieces than the exact decomposition). Every
  physics step tests each piece, so a smooth 400-vertex part then pushes as fast as U.

Each piece is extruded to the shape's thickness, and the prisms form one compound PyBullet body, written once
to a small OBJ file in the cache folder (PyBullet's compound-of-hulls loader reads one ``o`` group per piece).

Bullet inflates convex hulls by a collision margin (it needs one: with zero margin ray casts fail and
contacts become fragile). So each prism is first inset by :data:`COLLISION_MARGIN` on the faces that lie
on the object's surface (outline edges, top, bottom) and the margin is set to exactly that value: the
simulated surface is the true one, except that convex corners are rounded with a radius of
``COLLISION_MARGIN``.

The body frame's origin is the polygon's centroid at half the thickness, so the base position of the body
is ``[x, y, thickness / 2]`` for a state ``[x, y, theta]``.

The table is a static plane; :class:`SupportFriction` optionally replaces PyBullet's (anisotropic)
object-table friction by the exact Coulomb friction of a uniform pressure distribution.
"""

from __future__ import annotations

import hashlib
import math
import os
import tempfile
from pathlib import Path

import numpy as np
import shapely
import trimesh
from shapely.geometry import Polygon

from pushdata.errors import ShapeError
from pushdata.planar import rotate, yaw_from_quaternion
from pushdata.shapes.convex_cover import approximate_convex_decomposition
from pushdata.shapes.polygon import (
    LEGACY_MAX_VERTICES,
    convex_decomposition,
    orient_clockwise,
    signed_area,
    triangulate,
)
from pushdata.shapes.shape import Shape

__all__ = [
    "COLLISION_MARGIN", "COLLISION_SIMPLIFY_TOLERANCE_M", "COLLISION_CONCAVITY_TOLERANCE_M", "collision_outline",
    "MAX_COLLISION_VERTICES", "collision_pieces", "cache_dir", "write_cached", "object_prisms",
    "planar_inertia_diagonal", "create_object_body",
    "create_table", "SupportFriction", "footprint_cells", "OBJECT_RGBA", "TABLE_RGBA",
]

COLLISION_MARGIN = 1e-3
"""Collision margin (m) of the object's convex pieces, by which they are inset (see the module docstring)."""

COLLISION_SIMPLIFY_TOLERANCE_M = 5e-4
"""Outlines longer than :data:`pushdata.shapes.polygon.LEGACY_MAX_VERTICES` vertices are simplified to within
this distance (m, shapely's topology-preserving ``simplify``) for the collision body only; the shape's own
polygon (perimeter table, cloud, friction cells, inertia) stays exact. Every contact is computed against
each convex piece, so fewer pieces push faster (an exact 256-vertex cam: 58 pieces, 2.6x the time per push
of U). Shorter outlines, U, L, M and the generated shapes among them, are used exactly as before."""

MAX_COLLISION_VERTICES = 256
"""Most vertices the simplified collision outline of a long outline may keep (see :func:`collision_outline`)."""

COLLISION_CONCAVITY_TOLERANCE_M = 1e-3
"""For outlines longer than ``LEGACY_MAX_VERTICES``, a convex piece of the collision body may bridge a pocket
of the (simplified) outline if it then reaches at most this far (m) beyond it
(:func:`pushdata.shapes.convex_cover.approximate_convex_decomposition`). 1 mm is the collision margin, the
radius by which every convex corner is rounded anyway. A smooth 400-vertex cam then has 3 pieces instead of
the exact decomposition's 9 and pushes as fast as U (1.05x). Over 60 random pushes its outcomes moved by
0.17 mm on average (p95 0.60 mm) from the exact geometry, 7x less than between two exact decompositions of the
same outline (1.19 mm: contacts on the faces between pieces differ); ``scripts/bench_meshes.py --part
fidelity``, BENCHMARKS.md "Real meshes". Zero turns the approximation off (exact pieces only)."""

OBJECT_RGBA = (0.15, 0.35, 0.85, 1.0)
"""Colour (RGBA, 0..1) of the pushed object, in the simulator's window and in rendered frames."""
TABLE_RGBA = (0.75, 0.7, 0.6, 1.0)
"""Colour (RGBA) of the table in the simulator's window (rendered frames use a lighter one)."""
_TABLE_VISUAL_THICKNESS = 0.02


def cache_dir() -> Path:
    """The folder for generated files (robot description, object meshes); made on first use.

    ``$PUSHCTL_CACHE_DIR`` if set, else ``<tempdir>/pushctl-cache``.
    """
    path = Path(os.environ.get("PUSHCTL_CACHE_DIR") or Path(tempfile.gettempdir()) / "pushctl-cache")
    path.mkdir(parents=True, exist_ok=True)
    return path


def write_cached(name_prefix: str, suffix: str, text: str) -> Path:
    """Write ``text`` to ``cache_dir()/<prefix>-<hash><suffix>`` once (atomic, safe across processes)."""
    digest = hashlib.sha1(text.encode()).hexdigest()[:16]
    path = cache_dir() / f"{name_prefix}-{digest}{suffix}"
    if not path.is_file():
        tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
        tmp.write_text(text)
        os.replace(tmp, path)
    return path


def collision_outline(shape: Shape) -> np.ndarray:
    """The outline ``(V', 2)`` (m, body frame) the collision body is built from.

    The shape's polygon itself up to ``LEGACY_MAX_VERTICES`` vertices; above, the polygon simplified to
    :data:`COLLISION_SIMPLIFY_TOLERANCE_M`.

    Raises:
        ShapeError: if the simplified outline still has more than :data:`MAX_COLLISION_VERTICES` vertices
            (a jagged outline: every convex piece would cost every physics step).
    """
    polygon = shape.polygon_body
    if len(polygon) <= LEGACY_MAX_VERTICES:
        return polygon
    simplified = Polygon(polygon).simplify(COLLISION_SIMPLIFY_TOLERANCE_M, preserve_topology=True)
    coords = np.asarray(simplified.exterior.coords)[:-1]
    if len(coords) > MAX_COLLISION_VERTICES:
        raise ShapeError(f"shape {shape.name!r}: its {len(polygon)}-vertex outline still has {len(coords)} vertices "
                         f"after simplifying to {COLLISION_SIMPLIFY_TOLERANCE_M * 1e3:g} mm, more than the "
                         f"{MAX_COLLISION_VERTICES} a collision body may have; smooth the outline (it is jagged at "
                         "the millimetre scale).")
    return coords if len(coords) >= 3 else polygon


def collision_pieces(shape: Shape) -> list[tuple[np.ndarray, np.ndarray]]:
    """The convex pieces ``(k, 2)`` (counter-clockwise, m, body frame) of the collision body, each with a
    boolean mask ``(k,)`` of its edges (``piece[i] -> piece[i + 1]``) that lie on the object's surface.

    Up to ``LEGACY_MAX_VERTICES`` vertices: the exact decomposition of the shape's polygon, as every dataset
    so far was simulated with. Longer outlines: :func:`collision_outline`, then the approximate convex
    decomposition to :data:`COLLISION_CONCAVITY_TOLERANCE_M` when it has fewer pieces than the exact one.
    """
    polygon = collision_outline(shape)
    exact = convex_decomposition(polygon)
    if len(shape.polygon_body) > LEGACY_MAX_VERTICES and COLLISION_CONCAVITY_TOLERANCE_M > 0.0:
        cover = approximate_convex_decomposition(polygon, COLLISION_CONCAVITY_TOLERANCE_M)
        if len(cover.pieces) < len(exact):
            return [(piece, cover.surface_edges(piece)) for piece in cover.pieces]
    outline = Polygon(polygon).exterior
    return [(piece, _on_outline(piece, outline)) for piece in exact]


def _on_outline(piece: np.ndarray, outline: shapely.LinearRing) -> np.ndarray:
    """Which edges of an exact piece lie on the outline (the others are diagonals between two pieces)."""
    midpoints = (piece + np.roll(piece, -1, axis=0)) / 2.0
    return np.array([outline.distance(shapely.Point(m)) <= 1e-9 for m in midpoints], dtype=bool)


def object_prisms(shape: Shape, inset: float = 0.0) -> list[trimesh.Trimesh]:
    """The convex pieces of the shape extruded to its thickness, in the body frame.

    Args:
        shape: the shape.
        inset: distance (m) by which the faces on the object's surface (outline edges, top and bottom) are
            moved inwards; faces between two pieces stay where they are.

    Returns:
        One watertight convex prism per piece of :func:`collision_pieces`, spanning ``z`` in
        ``[-thickness / 2 + inset, thickness / 2 - inset]`` (m).
    """
    prisms = []
    height = float(shape.thickness) - 2.0 * inset
    for piece, surface in collision_pieces(shape):
        if inset > 0.0:
            piece = _inset_surface_edges(piece, surface, inset)
        fan = np.array([[0, k, k + 1] for k in range(1, len(piece) - 1)])
        prism = trimesh.creation.extrude_triangulation(piece, fan, height)
        prism.apply_translation([0.0, 0.0, -height / 2.0])
        prisms.append(prism)
    return prisms


def _inset_surface_edges(piece: np.ndarray, surface: np.ndarray, inset: float) -> np.ndarray:
    """Move the edges of a counter-clockwise convex piece marked in ``surface`` inwards by ``inset``."""
    region = Polygon(piece)
    far = 10.0  # m, larger than any shape
    for a, b, on_surface in zip(piece, np.roll(piece, -1, axis=0), surface):
        if not on_surface:
            continue  # an edge between two pieces
        along = (b - a) / np.linalg.norm(b - a)
        inward = np.array([-along[1], along[0]])  # left of a counter-clockwise edge
        base = a + inset * inward
        half_plane = Polygon([base - far * along, base + far * along, base + far * (along + inward),
                              base + far * (inward - along)])
        region = region.intersection(half_plane)
    if region.geom_type != "Polygon" or region.area < 0.25 * Polygon(piece).area:
        return piece  # a sliver thinner than the margin: keep it as it is (at most `inset` too large)
    coords = np.asarray(region.exterior.coords)[:-1]
    return coords if signed_area(coords) > 0 else coords[::-1].copy()


def planar_inertia_diagonal(shape: Shape) -> np.ndarray:
    """Principal-axis inertia ``[I_xx, I_yy, I_zz]`` (kg m^2) of the uniform prism about its centroid.

    ``I_zz`` (the one planar pushing uses) is exact; ``I_xx`` and ``I_yy`` ignore the product of inertia
    ``I_xy`` of asymmetric shapes (roll and pitch are held by the table).
    """
    v = orient_clockwise(shape.polygon_body)[::-1]  # counter-clockwise: positive area terms
    x, y = v[:, 0], v[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = 0.5 * cross.sum()
    second_y = (cross * (y * y + y * yn + yn * yn)).sum() / 12.0  # integral of y^2 dA
    second_x = (cross * (x * x + x * xn + xn * xn)).sum() / 12.0  # integral of x^2 dA
    mass, height = float(shape.mass), float(shape.thickness)
    return np.array([
        mass * (second_y / area + height**2 / 12.0),
        mass * (second_x / area + height**2 / 12.0),
        mass * (second_x + second_y) / area,
    ])


def _obj_text(prisms: list[trimesh.Trimesh]) -> str:
    lines = ["# pushctl object: one convex prism per 'o' group"]
    offset = 1
    for k, prism in enumerate(prisms):
        lines.append(f"o piece{k}")
        lines.extend(f"v {a:.17g} {b:.17g} {c:.17g}" for a, b, c in prism.vertices.tolist())
        lines.extend(f"f {a + offset} {b + offset} {c + offset}" for a, b, c in prism.faces.tolist())
        offset += len(prism.vertices)
    return "\n".join(lines) + "\n"


def create_object_body(shape: Shape, client_id: int, *, visual: bool = True) -> int:
    """Create the object as one compound rigid body in PyBullet client ``client_id``.

    Mass ``shape.mass``, lateral friction ``shape.friction``, no rolling/spinning friction, no damping,
    inertia from :func:`planar_inertia_diagonal`, surface-exact collision prisms. The body is created at
    ``[0, 0, thickness / 2]``; place it with ``resetBasePositionAndOrientation``.

    Returns:
        The PyBullet body id.
    """
    import pybullet as p

    prisms = object_prisms(shape, inset=COLLISION_MARGIN)
    obj_path = write_cached(f"object-{_safe(shape.name)}", ".obj", _obj_text(prisms))
    collision = p.createCollisionShape(p.GEOM_MESH, fileName=str(obj_path), physicsClientId=client_id)
    visual_id = -1
    if visual:
        tris = np.array(triangulate(shape.polygon_body))
        outline = trimesh.creation.extrude_triangulation(shape.polygon_body, tris, float(shape.thickness))
        outline.apply_translation([0.0, 0.0, -float(shape.thickness) / 2.0])
        visual_id = p.createVisualShape(
            p.GEOM_MESH, vertices=outline.vertices.tolist(), indices=outline.faces.reshape(-1).tolist(),
            rgbaColor=OBJECT_RGBA, physicsClientId=client_id,
        )
    body = p.createMultiBody(
        baseMass=float(shape.mass), baseCollisionShapeIndex=collision, baseVisualShapeIndex=visual_id,
        basePosition=[0.0, 0.0, float(shape.thickness) / 2.0], physicsClientId=client_id,
    )
    p.changeDynamics(
        body, -1, mass=float(shape.mass), lateralFriction=float(shape.friction), spinningFriction=0.0,
        rollingFriction=0.0, restitution=0.0, linearDamping=0.0, angularDamping=0.0, collisionMargin=COLLISION_MARGIN,
        localInertiaDiagonal=planar_inertia_diagonal(shape).tolist(),
        activationState=p.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=client_id,
    )
    return body


def create_table(client_id: int, friction: float, low: tuple[float, float], high: tuple[float, float],
                 *, visual: bool = True) -> int:
    """Create the table: a static plane at ``z = 0`` (its extent ``low``..``high`` is only drawn).

    The collision geometry is an infinite plane (the fastest, most stable contact); the simulator treats
    the object's centre leaving ``low``..``high`` as falling off the table.

    Args:
        client_id: PyBullet client.
        friction: lateral friction coefficient of the table surface.
        low: ``(x, y)`` lower corner of the table top (m, world frame).
        high: ``(x, y)`` upper corner (m).

    Returns:
        The PyBullet body id.
    """
    import pybullet as p

    collision = p.createCollisionShape(p.GEOM_PLANE, planeNormal=[0, 0, 1], physicsClientId=client_id)
    visual_id = -1
    centre = [(low[0] + high[0]) / 2.0, (low[1] + high[1]) / 2.0, -_TABLE_VISUAL_THICKNESS / 2.0]
    if visual:
        half = [(high[0] - low[0]) / 2.0, (high[1] - low[1]) / 2.0, _TABLE_VISUAL_THICKNESS / 2.0]
        visual_id = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=TABLE_RGBA,
                                        visualFramePosition=centre, physicsClientId=client_id)
    body = p.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=collision, baseVisualShapeIndex=visual_id,
                             physicsClientId=client_id)
    p.changeDynamics(body, -1, lateralFriction=float(friction), restitution=0.0, physicsClientId=client_id)
    return body


class SupportFriction:
    """Table-object Coulomb friction for a uniform pressure distribution, applied as an external wrench.

    PyBullet's own contact friction is anisotropic: it solves two friction directions fixed to the world
    axes with different effective masses, so the same push turns an object differently depending on its
    heading (bullet3 issue #2590; with the Panda, a centred push on the U turned it 0..2 degrees depending
    on ``theta``). This model replaces it (the table's PyBullet friction is then set to zero): the object's
    footprint is cut into cells of about equal area, each carrying ``mu m g`` times its area share, and each
    step the Coulomb force of every cell opposes that cell's sliding velocity. The summed force (applied at
    the bottom face, below the centroid) and torque about the vertical axis are exact for a uniform pressure
    up to the sampling, and independent of the world orientation. When the friction would reverse the
    motion within one step, the wrench that stops the object exactly is applied instead (static friction).

    Args:
        shape: the object (footprint, mass, thickness).
        client_id: PyBullet client.
        body_id: the object's body.
        mu: object-table friction coefficient.
        gravity: m/s^2.
        time_step: physics step (s).
        n_samples: about how many footprint cells to use.
    """

    def __init__(self, shape: Shape, client_id: int, body_id: int, *, mu: float, gravity: float,
                 time_step: float, n_samples: int = 100) -> None:
        import pybullet as p

        self._p, self._client, self._body = p, client_id, body_id
        self.points_body, weights = footprint_cells(shape, n_samples)
        self._mass = float(shape.mass)
        self._inertia = float(planar_inertia_diagonal(shape)[2])
        self._cell_force = float(mu) * self._mass * float(gravity) * weights  # N per cell at full sliding
        self._dt = float(time_step)
        self._half_thickness = float(shape.thickness) / 2.0

    def apply(self) -> None:
        """Apply this step's friction wrench (PyBullet clears external forces after every step)."""
        p, c, body = self._p, self._client, self._body
        linear, angular = p.getBaseVelocity(body, physicsClientId=c)
        vx, vy, omega = linear[0], linear[1], angular[2]
        if vx == 0.0 and vy == 0.0 and omega == 0.0:
            return
        position, orientation = p.getBasePositionAndOrientation(body, physicsClientId=c)
        offsets = rotate(self.points_body, yaw_from_quaternion(orientation, assume_unit=True))  # cells - centre
        rx, ry = offsets[:, 0], offsets[:, 1]  # world frame
        ux, uy = vx - omega * ry, vy + omega * rx  # sliding velocity of every cell
        speed = np.hypot(ux, uy)
        scale = self._cell_force / np.maximum(speed, 1e-12)
        fx, fy = -scale * ux, -scale * uy
        force_x, force_y = float(fx.sum()), float(fy.sum())
        torque = float((rx * fy - ry * fx).sum())
        # static friction: if the full sliding friction would reverse the motion, stop the object instead
        next_vx, next_vy = vx + force_x * self._dt / self._mass, vy + force_y * self._dt / self._mass
        next_omega = omega + torque * self._dt / self._inertia
        if next_vx * vx + next_vy * vy + (self._inertia / self._mass) * next_omega * omega <= 0.0:
            force_x, force_y = -self._mass * vx / self._dt, -self._mass * vy / self._dt
            torque = -self._inertia * omega / self._dt
        bottom = [position[0], position[1], position[2] - self._half_thickness]
        p.applyExternalForce(body, -1, [force_x, force_y, 0.0], bottom, p.WORLD_FRAME, physicsClientId=c)
        p.applyExternalTorque(body, -1, [0.0, 0.0, torque], p.WORLD_FRAME, physicsClientId=c)


def footprint_cells(shape: Shape, n_samples: int) -> tuple[np.ndarray, np.ndarray]:
    """Cut the footprint into square cells of about ``area / n_samples``.

    Returns:
        ``(centroids_body (K, 2), weights (K,))``: each cell's area centroid (m, body frame) and its share
        of the area (summing to one). The weighted centroid is the body origin.
    """
    body = Polygon(shape.polygon_body)
    side = math.sqrt(body.area / max(int(n_samples), 1))
    low, high = shape.polygon_body.min(0), shape.polygon_body.max(0)
    centroids, areas = [], []
    for x in np.arange(low[0], high[0], side):
        for y in np.arange(low[1], high[1], side):
            cell = body.intersection(shapely.box(x, y, x + side, y + side))
            if cell.area > 0.0:
                centroids.append([cell.centroid.x, cell.centroid.y])
                areas.append(cell.area)
    weights = np.array(areas) / np.sum(areas)
    return np.array(centroids), weights


def _safe(name: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in name)[:40] or "shape"

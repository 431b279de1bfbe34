"""A seeded procedural generator of pushable simple polygons, in six families.

Families (:data:`FAMILIES`):

- ``convex``: the convex hull of 5-14 random points on a jittered ellipse.
- ``star``: a star-shaped outline, radius alternating between an outer and an inner value (5-8 arms, inner
  radius 55-85 % of the outer, so the notches stay wide enough for the 10 mm rod at most points).
- ``letter``: rectilinear letters L, T, U, E and H with random proportions and stroke widths 0.025-0.05 m.
- ``cam``: smooth rounded outlines, ``r(a) = 1 + c2 cos(2a + f2) + c3 cos(3a + f3)`` sampled at 48 angles
  (cams, eggs, rounded triangles).
- ``bar``: thin bars, a rectangle of aspect 2.5-5 with optionally chamfered or rounded ends.
- ``notched``: notched blocks (brackets, clips, slotted parts): a rectangle of aspect 1-2 with notches cut into
  one to four of its sides, one or two per side, each rectangular, V-shaped or trapezoidal, its mouth 20-60 %
  of the side and its depth 10-60 % of the block across, leaving a wall of at least 15 % where notches face
  each other. These are the concave channels (a rod pushing between two walls, or into a V) the other families
  have few of.

Every shape is scaled so that its longer bounding-box side is drawn uniformly in ``[0.08, 0.22]`` m, passes the
same validation as a user's shape (:class:`~pushdata.shapes.shape.Shape`, built from the JSON file it is
written to), and keeps at least :data:`MIN_REACHABLE_FRACTION` of its perimeter points reachable by the rod;
a draw that fails these checks is redrawn from the same stream. Shape ``i`` of a family set with seed ``s``
comes from ``SeedSequence([s, i])`` and the family is ``families[i % len(families)]``, so a set is the same for
the same seed whatever ``count`` is (the first ``n`` shapes of a larger set are the smaller set).

All coordinates are body-frame metres (the :class:`Shape` re-centres them on the area centroid).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from pushdata.errors import ConfigError, ShapeError
from pushdata.planar import rotation_matrix
from pushdata.shapes.shape import MAX_EXTENT_M, Shape

__all__ = ["FAMILIES", "SIZE_RANGE_M", "MIN_REACHABLE_FRACTION", "MAX_COUNT", "random_shape", "random_shapes",
           "write_shape_files"]

SIZE_RANGE_M = (0.08, 0.22)
"""Range (m) of the longer bounding-box side of a generated shape."""
MIN_REACHABLE_FRACTION = 0.5
"""Smallest fraction of perimeter points the rod must reach for a generated shape to be kept."""
MAX_COUNT = 100_000
"""Most shapes one call generates."""
_MAX_REDRAWS = 50


def _convex(rng: np.random.Generator) -> np.ndarray:
    n = int(rng.integers(5, 15))
    angles = np.sort(rng.uniform(0, 2 * math.pi, n))
    aspect = rng.uniform(0.5, 1.0)
    radius = rng.uniform(0.8, 1.0, n)
    points = np.stack([radius * np.cos(angles), aspect * radius * np.sin(angles)], axis=1)
    return _convex_hull(points)


def _star(rng: np.random.Generator) -> np.ndarray:
    arms = int(rng.integers(5, 9))
    inner = rng.uniform(0.55, 0.85)
    angles = np.arange(2 * arms) * math.pi / arms + rng.uniform(0, math.pi)
    radius = np.where(np.arange(2 * arms) % 2 == 0, 1.0, inner) * rng.uniform(0.92, 1.0, 2 * arms)
    return np.stack([radius * np.cos(angles), radius * np.sin(angles)], axis=1)


def _letter(rng: np.random.Generator) -> np.ndarray:
    letter = str(rng.choice(["L", "T", "U", "E", "H"]))
    w, h = rng.uniform(0.10, 0.20), rng.uniform(0.10, 0.20)
    t = rng.uniform(0.025, 0.05)
    t = min(t, 0.3 * w, 0.3 * h)
    if letter == "L":
        outline = [(0, 0), (w, 0), (w, t), (t, t), (t, h), (0, h)]
    elif letter == "T":
        x0 = 0.5 * (w - t)
        outline = [(x0, 0), (x0 + t, 0), (x0 + t, h - t), (w, h - t), (w, h), (0, h), (0, h - t), (x0, h - t)]
    elif letter == "U":
        outline = [(0, 0), (w, 0), (w, h), (w - t, h), (w - t, t), (t, t), (t, h), (0, h)]
    elif letter == "E":
        m = 0.5 * (h - t)
        outline = [(0, 0), (w, 0), (w, t), (t, t), (t, m), (0.8 * w, m), (0.8 * w, m + t), (t, m + t),
                   (t, h - t), (w, h - t), (w, h), (0, h)]
    else:  # H
        m = 0.5 * (h - t)
        outline = [(0, 0), (t, 0), (t, m), (w - t, m), (w - t, 0), (w, 0), (w, h), (w - t, h), (w - t, m + t),
                   (t, m + t), (t, h), (0, h)]
    return np.array(outline, dtype=float)


def _cam(rng: np.random.Generator) -> np.ndarray:
    angles = np.arange(48) * 2 * math.pi / 48
    c2, c3 = rng.uniform(0.0, 0.25), rng.uniform(0.0, 0.12)
    f2, f3 = rng.uniform(0, 2 * math.pi, 2)
    radius = 1.0 + c2 * np.cos(2 * angles + f2) + c3 * np.cos(3 * angles + f3)
    return np.stack([radius * np.cos(angles), radius * np.sin(angles)], axis=1)


def _bar(rng: np.random.Generator) -> np.ndarray:
    length = 1.0
    width = length / rng.uniform(2.5, 5.0)
    ends = str(rng.choice(["square", "chamfer", "round"]))
    if ends == "square":
        return np.array([(0, 0), (length, 0), (length, width), (0, width)], dtype=float)
    if ends == "chamfer":
        c = rng.uniform(0.15, 0.4) * width
        return np.array([(c, 0), (length - c, 0), (length, c), (length, width - c), (length - c, width),
                         (c, width), (0, width - c), (0, c)], dtype=float)
    r = 0.5 * width
    right = [(length - r + r * math.cos(a), r + r * math.sin(a)) for a in np.linspace(-math.pi / 2, math.pi / 2, 9)]
    left = [(r + r * math.cos(a), r + r * math.sin(a)) for a in np.linspace(math.pi / 2, 3 * math.pi / 2, 9)]
    return np.array(right + left, dtype=float)


_NOTCH_PROFILES = ("rect", "v", "trapezoid")


def _notched(rng: np.random.Generator) -> np.ndarray:
    width, height = 1.0, rng.uniform(0.5, 1.0)
    corners = np.array([(0.0, 0.0), (width, 0.0), (width, height), (0.0, height)])
    n_sides = int(rng.integers(1, 5))
    sides = set(rng.choice(4, size=n_sides, replace=False).tolist())
    depth_of_side: dict[int, float] = {}
    for side in sorted(sides):  # opposite notches together leave a wall of at least 15 % of the block
        across = height if side % 2 == 0 else width
        opposite = depth_of_side.get((side + 2) % 4, 0.0)
        depth_of_side[side] = min(rng.uniform(0.1, 0.6) * across, 0.85 * across - opposite)
    outline: list[np.ndarray] = []
    for side in range(4):  # counter-clockwise: bottom, right, top, left; notches go inwards (to the left)
        start, end = corners[side], corners[(side + 1) % 4]
        along = end - start
        length = float(np.linalg.norm(along))
        tangent = along / length
        inward = np.array([-tangent[1], tangent[0]])
        outline.append(start)
        if side not in sides:
            continue
        n_notches = 2 if length > 0.7 and rng.uniform() < 0.3 else 1
        slots = np.linspace(0.0, 1.0, n_notches + 1)
        for k in range(n_notches):
            mouth = rng.uniform(0.2, 0.6) * length / n_notches
            low, high = slots[k] * length + 0.1 * length / n_notches, slots[k + 1] * length - 0.1 * length / n_notches
            centre = rng.uniform(low + 0.5 * mouth, max(low + 0.5 * mouth, high - 0.5 * mouth))
            depth = depth_of_side[side] * (rng.uniform(0.6, 1.0) if n_notches > 1 else 1.0)
            profile = str(rng.choice(_NOTCH_PROFILES))
            if profile == "rect":
                local = [(-0.5 * mouth, 0.0), (-0.5 * mouth, depth), (0.5 * mouth, depth), (0.5 * mouth, 0.0)]
            elif profile == "v":
                local = [(-0.5 * mouth, 0.0), (0.0, depth), (0.5 * mouth, 0.0)]
            else:
                floor = rng.uniform(0.2, 0.6) * mouth
                local = [(-0.5 * mouth, 0.0), (-0.5 * floor, depth), (0.5 * floor, depth), (0.5 * mouth, 0.0)]
            outline += [start + (centre + u) * tangent + v * inward for u, v in local]
    return np.array(outline, dtype=float)


FAMILIES: dict[str, Callable[[np.random.Generator], np.ndarray]] = {
    "convex": _convex, "star": _star, "letter": _letter, "cam": _cam, "bar": _bar, "notched": _notched,
}
"""Family name -> outline sampler (unit-sized outline; scaled afterwards)."""


def _convex_hull(points: np.ndarray) -> np.ndarray:
    """Andrew's monotone chain; counter-clockwise hull vertices of ``(N, 2)`` points."""
    order = np.lexsort((points[:, 1], points[:, 0]))
    pts = points[order]

    def half(sequence: np.ndarray) -> list[np.ndarray]:
        chain: list[np.ndarray] = []
        for p in sequence:
            while len(chain) >= 2 and _cross(chain[-1] - chain[-2], p - chain[-2]) <= 0:
                chain.pop()
            chain.append(p)
        return chain

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def _cross(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _check_families(families: Sequence[str] | None) -> list[str]:
    chosen = list(FAMILIES) if families is None else list(families)
    unknown = [f for f in chosen if f not in FAMILIES]
    if unknown or not chosen:
        raise ConfigError(f"unknown shape families {unknown or chosen}; choose from {', '.join(FAMILIES)}.")
    return chosen


def random_shape(family: str, rng: np.random.Generator, *, name: str, **options: Any) -> Shape:
    """Draw one pushable shape of ``family`` from ``rng`` (see the module docstring).

    Args:
        family: one of :data:`FAMILIES`.
        rng: the generator to draw from (redraws continue on the same stream).
        name: the shape's name.
        **options: :class:`Shape` overrides (``n_perimeter``, ``mass``, ...).

    Raises:
        ConfigError: unknown family.
        ShapeError: no valid draw in 50 tries (does not happen for the built-in families).
    """
    sampler = FAMILIES[_check_families([family])[0]]
    for _ in range(_MAX_REDRAWS):
        outline = sampler(rng)
        outline = outline @ rotation_matrix(rng.uniform(0, 2 * math.pi)).T
        size = rng.uniform(*SIZE_RANGE_M)
        outline = outline * (size / float((outline.max(0) - outline.min(0)).max()))
        try:
            shape = Shape(name, outline, **options)
        except ShapeError:
            continue
        if shape.reachable.mean() >= MIN_REACHABLE_FRACTION and shape.extent.max() <= MAX_EXTENT_M:
            return shape
    raise ShapeError(f"could not draw a pushable {family!r} shape in {_MAX_REDRAWS} tries.")


def random_shapes(count: int, seed: int, *, families: Sequence[str] | None = None, **options: Any) -> list[Shape]:
    """``count`` shapes, shape ``i`` of family ``families[i % len(families)]`` drawn from ``SeedSequence([seed, i])``.

    Names are ``<family>-s<seed>-<i:04d>`` (letters, digits and dashes only).
    """
    chosen = _check_families(families)
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or not 1 <= count <= MAX_COUNT:
        raise ConfigError(f"count={count!r} must be an integer in [1, {MAX_COUNT}].")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**63:
        raise ConfigError(f"seed={seed!r} must be an integer in [0, 2**63).")
    shapes = []
    for i in range(int(count)):
        family = chosen[i % len(chosen)]
        rng = np.random.default_rng(np.random.SeedSequence([int(seed), i]))
        shapes.append(random_shape(family, rng, name=f"{family}-s{int(seed)}-{i:04d}", **options))
    return shapes


def write_shape_files(shapes: Sequence[Shape], folder: str | Path, *, overwrite: bool = False) -> list[Path]:
    """Write each shape as ``<folder>/<name>.json`` (the user shape format: vertices in metres).

    Every target is checked before anything is written, so a refusal leaves the folder as it was.

    Raises:
        ShapeError: a file exists (and ``overwrite`` is False) or a name is not a plain file name.
    """
    folder = Path(folder)
    targets = []
    for shape in shapes:
        if not shape.name or Path(shape.name).name != shape.name or shape.name.startswith("."):
            raise ShapeError(f"shape name {shape.name!r} is not a plain file name.")
        target = folder / f"{shape.name}.json"
        if target.exists() and not overwrite:
            raise ShapeError(f"{str(target)!r} already exists; choose another --out folder or pass --overwrite.")
        targets.append(target)
    folder.mkdir(parents=True, exist_ok=True)
    for shape, target in zip(shapes, targets):
        data = {"name": shape.name, "units": "m", "vertices": shape.polygon_body.tolist(),
                **{k: v for k, v in shape.to_dict().items() if k not in ("name", "polygon_body")}}
        target.write_text(json.dumps(data, indent=1) + "\n")
    return targets

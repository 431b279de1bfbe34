"""Benchmark real-mesh handling: triangulation and merge, loading a 50,000-face CAD mesh, pushing a mesh part.

Usage::

    python scripts/bench_meshes.py                   # all three parts
    python scripts/bench_meshes.py --part polygon    # triangulation and merge, old and new, U / M / 200 vertices
    python scripts/bench_meshes.py --part load       # 50,000-face STL in millimetres -> Shape -> PushSim
    python scripts/bench_meshes.py --part push --pushes 60 --rounds 3   # ms per push: U against a 400-vertex cam

``polygon`` times the original ear clipping and pairwise Hertel-Mehlhorn merge (still used up to
``LEGACY_MAX_VERTICES`` vertices) against mapbox-earcut and the edge-adjacency merge on the same outlines.
``load`` writes a cam-like part (1,000-vertex outline, 24 layers of side wall, 49,996 faces, millimetres) to a
temporary STL and times ``shape_from_mesh(path, scale=0.001)`` and ``PushSim(shape)`` plus its first
``reset``. ``push`` times random valid pushes (as ``scripts/bench_sim.py`` does) on U and on a 400-vertex cam
extruded to an STL. Wall times; the machine is shared, so compare numbers from one run.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import trimesh
from shapely.geometry import Polygon

from pushdata.errors import SimulationError
from pushdata.shapes import Shape, get_shape, shape_from_mesh
from pushdata.shapes.polygon import _ear_clip, _earcut, _merge_by_adjacency, _merge_pairwise
from pushdata.sim import PushSim


def cam_outline(n: int, radius: float = 0.05) -> np.ndarray:
    """A smooth, slightly non-convex cam-like outline ``(n, 2)`` (counter-clockwise, in ``radius``'s units)."""
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    r = radius * (1.0 + 0.2 * np.cos(3.0 * t) + 0.08 * np.sin(5.0 * t))
    return np.stack([r * np.cos(t), r * np.sin(t)], axis=1)


def layered_cam_mesh(n: int = 1000, layers: int = 24, radius: float = 50.0, height: float = 30.0) -> trimesh.Trimesh:
    """A closed extruded cam whose side wall is cut into ``layers`` rings: ``2 n layers + 2 (n - 2)`` faces."""
    ring = cam_outline(n, radius)
    z = np.linspace(0.0, height, layers + 1)
    wall = np.concatenate([np.column_stack([ring, np.full(n, zk)]) for zk in z])
    faces = []
    for layer in range(layers):
        low, high = layer * n, (layer + 1) * n
        for i in range(n):
            j = (i + 1) % n
            faces += [[low + i, low + j, high + j], [low + i, high + j, high + i]]
    cap_2d, cap_faces = trimesh.creation.triangulate_polygon(Polygon(ring), engine="earcut")
    bottom = np.column_stack([cap_2d, np.zeros(len(cap_2d))])
    top = np.column_stack([cap_2d, np.full(len(cap_2d), height)])
    vertices = np.concatenate([wall, bottom, top])
    base_bottom, base_top = len(wall), len(wall) + len(cap_2d)
    all_faces = np.concatenate([np.array(faces), cap_faces[:, ::-1] + base_bottom, cap_faces + base_top])
    return trimesh.Trimesh(vertices, all_faces, process=True)


def _best_of(fn, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        started = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - started)
    return best


def bench_polygon() -> None:
    outlines = {"U": get_shape("U").polygon_body, "M": get_shape("M").polygon_body, "cam-200": cam_outline(200)}
    print(f"{'outline':>8} {'V':>4} | {'old tri ms':>10} {'old merge ms':>12} | {'new tri ms':>10} "
          f"{'new merge ms':>12} | pieces old/new")
    for name, v in outlines.items():
        _bench_outline(name, v)


def _bench_outline(name: str, v: np.ndarray) -> None:
    repeats = 3 if len(v) > 100 else 20
    old_tri = [list(t) for t in _ear_clip(v)]
    new_tri = [list(t) for t in _earcut(v)]
    t_old_tri = _best_of(lambda: _ear_clip(v), repeats)
    t_old_merge = _best_of(lambda: _merge_pairwise(v, [t[:] for t in old_tri]), repeats)
    t_new_tri = _best_of(lambda: _earcut(v), repeats)
    t_new_merge = _best_of(lambda: _merge_by_adjacency(v, [t[:] for t in new_tri]), repeats)
    pieces_old = len(_merge_pairwise(v, [t[:] for t in old_tri]))
    pieces_new = len(_merge_by_adjacency(v, [t[:] for t in new_tri]))
    print(f"{name:>8} {len(v):>4} | {1e3 * t_old_tri:>10.2f} {1e3 * t_old_merge:>12.2f} | "
          f"{1e3 * t_new_tri:>10.3f} {1e3 * t_new_merge:>12.3f} | {pieces_old}/{pieces_new}")


def bench_load() -> None:
    mesh = layered_cam_mesh()
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "cam_50k_mm.stl"
        mesh.export(path)
        started = time.perf_counter()
        shape = shape_from_mesh(path, scale=0.001)
        loaded = time.perf_counter()
        with PushSim(shape) as sim:
            built = time.perf_counter()
            sim.reset(seed=0)
            reset = time.perf_counter()
    print(f"mesh: {len(mesh.faces)} faces, {len(mesh.vertices)} vertices; footprint -> {len(shape.polygon_body)} "
          f"vertices, area {shape.area * 1e4:.2f} cm^2")
    print(f"shape_from_mesh {loaded - started:.3f} s, PushSim() {built - loaded:.3f} s, first reset "
          f"{reset - built:.3f} s; total {reset - started:.3f} s (target < 2 s)")


def _ms_per_push(shape: Shape, n_pushes: int, seed: int) -> tuple[float, float, int]:
    """Wall and CPU milliseconds per push, and the number of failed pushes."""
    rng = np.random.default_rng(seed)
    failed = 0
    with PushSim(shape) as sim:
        sim.reset(seed=seed)
        bounds = sim.action_bounds
        started, cpu_started = time.perf_counter(), time.process_time()
        for k in range(n_pushes):
            if k % 10 == 0:
                sim.reset(seed=int(rng.integers(2**31)))
            action = np.array([float(rng.choice(shape.reachable_indices)),
                               rng.uniform(-bounds.max_phi, bounds.max_phi),
                               rng.uniform(bounds.min_push_length, bounds.max_push_length)])
            try:
                sim.push(action)
            except SimulationError:
                failed += 1
                sim.reset(seed=int(rng.integers(2**31)))
        wall, cpu = time.perf_counter() - started, time.process_time() - cpu_started
        return 1e3 * wall / n_pushes, 1e3 * cpu / n_pushes, failed


def bench_push(n_pushes: int, seed: int, rounds: int) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "cam400.stl"
        trimesh.creation.extrude_polygon(Polygon(cam_outline(400, 50.0)), 30.0).export(path)
        cam = shape_from_mesh(path, scale=0.001)
    shapes = {"U": get_shape("U"), f"cam400 ({len(cam.polygon_body)} vertices)": cam}
    numbers: dict[str, list[tuple[float, float, int]]] = {label: [] for label in shapes}
    for _ in range(rounds):  # interleaved, so that the shared machine's load falls on both alike
        for label, shape in shapes.items():
            numbers[label].append(_ms_per_push(shape, n_pushes, seed))
    for label, runs in numbers.items():
        wall = np.median([r[0] for r in runs])
        cpu = np.median([r[1] for r in runs])
        print(f"{label:>22}: median of {rounds} rounds of {n_pushes} pushes: {wall:.1f} ms wall, {cpu:.1f} ms CPU "
              f"per push ({sum(r[2] for r in runs)} failed in all)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--part", choices=["polygon", "load", "push", "all"], default="all")
    parser.add_argument("--pushes", type=int, default=60)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds of the push timing")
    args = parser.parse_args()
    if args.part in ("polygon", "all"):
        bench_polygon()
    if args.part in ("load", "all"):
        bench_load()
    if args.part in ("push", "all"):
        bench_push(args.pushes, args.seed, args.rounds)


if __name__ == "__main__":
    main()

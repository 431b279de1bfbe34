"""Benchmark real-mesh handling: triangulation and merge, loading a 50,000-face CAD mesh, pushing a mesh part.

Usage::

    python scripts/bench_meshes.py                   # all three parts
    python scripts/bench_meshes.py --part polygon    # triangulation and merge, old and new, U / M / 200 vertices
    python scripts/bench_meshes.py --part load       # 50,000-face STL in millimetres -> Shape -> PushSim
    python scripts/bench_meshes.py --part push --pushes 60 --rounds 3   # ms per push: U, M, a 400-vertex cam
    python scripts/bench_meshes.py --part fidelity --pushes 60   # what the approximate collision body changes

``polygon`` times the original ear clipping and pairwise Hertel-Mehlhorn merge (still used up to
``LEGACY_MAX_VERTICES`` vertices) against mapbox-earcut and the edge-adjacency merge on the same outlines.
``load`` writes a cam-like part (1,000-vertex outline, 24 layers of side wall, 49,996 faces, millimetres) to a
temporary STL and times ``shape_from_mesh(path, scale=0.001)`` and ``PushSim(shape)`` plus its first
``reset``. ``push`` times random valid pushes (as ``scripts/bench_sim.py`` does) on U, M and a 400-vertex cam
(extruded to a millimetre STL, and as an outline). ``fidelity`` pushes the cam STL from the same starts with
the same actions under the shipped approximate collision body and two exact decompositions, and prints how
far the outcomes move. Wall and CPU times; the machine is shared, so compare numbers from one run.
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
from pushdata.sim import ActionBounds, PushSim, body
from pushdata.sim.body import collision_pieces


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


def _random_action(rng: np.random.Generator, shape: Shape, bounds: ActionBounds) -> np.ndarray:
    """A uniformly random valid action ``[p, phi, l]`` (reachable index, rad, m)."""
    return np.array([float(rng.choice(shape.reachable_indices)), rng.uniform(-bounds.max_phi, bounds.max_phi),
                     rng.uniform(bounds.min_push_length, bounds.max_push_length)])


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
            action = _random_action(rng, shape, bounds)
            try:
                sim.push(action)
            except SimulationError:
                failed += 1
                sim.reset(seed=int(rng.integers(2**31)))
        wall, cpu = time.perf_counter() - started, time.process_time() - cpu_started
        return 1e3 * wall / n_pushes, 1e3 * cpu / n_pushes, failed


def _cam_shapes() -> dict[str, Shape]:
    """The 400-vertex cam as a millimetre STL (through ``shape_from_mesh``) and as a JSON-style outline."""
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "cam400.stl"
        trimesh.creation.extrude_polygon(Polygon(cam_outline(400, 50.0)), 30.0).export(path)
        stl = shape_from_mesh(path, scale=0.001)
    return {"cam400 STL (mm)": stl, "cam400 outline": Shape("cam400", cam_outline(400), thickness=0.03)}


def bench_push(n_pushes: int, seed: int, rounds: int) -> None:
    shapes = {"U": get_shape("U"), "M": get_shape("M"), **_cam_shapes()}
    numbers: dict[str, list[tuple[float, float, int]]] = {label: [] for label in shapes}
    for _ in range(rounds):  # interleaved, so that the shared machine's load falls on all alike
        for label, shape in shapes.items():
            numbers[label].append(_ms_per_push(shape, n_pushes, seed))
    u_cpu = float(np.median([r[1] for r in numbers["U"]]))
    print(f"{'shape':>16} | {'vertices':>8} | {'pieces':>6} | {'wall ms/push':>12} | {'CPU ms/push':>11} | CPU / U")
    for label, runs in numbers.items():
        shape = shapes[label]
        wall = float(np.median([r[0] for r in runs]))
        cpu = float(np.median([r[1] for r in runs]))
        print(f"{label:>16} | {len(shape.polygon_body):>8} | {len(collision_pieces(shape)):>6} | {wall:>12.1f} | "
              f"{cpu:>11.1f} | {cpu / u_cpu:.2f}x   (median of {rounds} rounds of {n_pushes} pushes, "
              f"{sum(r[2] for r in runs)} failed)")


def _outcomes(shape: Shape, n_pushes: int, seed: int) -> np.ndarray:
    """Body displacement ``state_after - state_before`` ``(n, 3)`` of one random push from each of n starts."""
    rng = np.random.default_rng(seed)
    rows = []
    with PushSim(shape) as sim:
        bounds = sim.action_bounds
        for k in range(n_pushes):
            sim.reset(seed=seed + k)
            try:
                result = sim.push(_random_action(rng, shape, bounds))
                rows.append(result.state_after - result.state_before)
            except SimulationError:
                rows.append(np.full(3, np.nan))
    return np.array(rows)


def bench_fidelity(n_pushes: int, seed: int) -> None:
    """How far the approximate collision body moves push outcomes, against two exact decompositions."""
    cam = _cam_shapes()["cam400 STL (mm)"]
    shipped = body.COLLISION_CONCAVITY_TOLERANCE_M
    variants = {"exact (Hertel-Mehlhorn)": 0.0, "exact (cover, tolerance 1e-9)": 1e-9,
                f"shipped ({shipped * 1e3:g} mm)": shipped}
    outcomes = {}
    try:
        for label, tolerance in variants.items():
            body.COLLISION_CONCAVITY_TOLERANCE_M = tolerance  # the module constant collision_pieces reads
            outcomes[label] = (len(collision_pieces(cam)), _outcomes(cam, n_pushes, seed))
    finally:
        body.COLLISION_CONCAVITY_TOLERANCE_M = shipped
    reference_label = "exact (cover, tolerance 1e-9)"
    reference = outcomes[reference_label][1]
    print(f"{n_pushes} random pushes of the cam400 STL; outcome differences against '{reference_label}':")
    for label, (pieces, rows) in outcomes.items():
        if label == reference_label:
            continue
        position = 1e3 * np.hypot(*(rows[:, :2] - reference[:, :2]).T)
        angle = np.degrees(np.abs(rows[:, 2] - reference[:, 2]))
        print(f"  {label:>26} ({pieces} pieces): position mean {np.nanmean(position):.3f} mm, p95 "
              f"{np.nanpercentile(position, 95):.3f} mm; angle mean {np.nanmean(angle):.3f} deg, p95 "
              f"{np.nanpercentile(angle, 95):.3f} deg")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--part", choices=["polygon", "load", "push", "fidelity", "all"], default="all")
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
    if args.part in ("fidelity", "all"):
        bench_fidelity(args.pushes, args.seed)


if __name__ == "__main__":
    main()

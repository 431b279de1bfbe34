"""The procedural shape family: seeded, valid as user shapes, pushable by the rod."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pushdata import PushSim, get_shape
from pushdata.errors import ConfigError, ShapeError
from pushdata.shapes.generate import (
    FAMILIES,
    MIN_REACHABLE_FRACTION,
    SIZE_RANGE_M,
    random_shapes,
    write_shape_files,
)


def test_every_family_gives_valid_shapes_in_the_size_range() -> None:
    shapes = random_shapes(100, seed=3)
    assert {s.name.split("-")[0] for s in shapes} == set(FAMILIES)
    for shape in shapes:
        assert SIZE_RANGE_M[0] - 1e-9 <= shape.extent.max() <= SIZE_RANGE_M[1] + 1e-9, shape.name
        assert shape.reachable.mean() >= MIN_REACHABLE_FRACTION, shape.name
    assert len({len(s.polygon_body) for s in shapes}) > 5  # the families differ in outline, not only in size


def test_same_seed_same_shapes_and_prefixes_agree() -> None:
    first, second = random_shapes(12, seed=7), random_shapes(12, seed=7)
    assert [s.to_dict() for s in first] == [s.to_dict() for s in second]
    assert [s.to_dict() for s in random_shapes(5, seed=7)] == [s.to_dict() for s in first[:5]]
    assert [s.to_dict() for s in random_shapes(5, seed=8)] != [s.to_dict() for s in first[:5]]


def test_shape_files_load_back_as_the_same_user_shapes(tmp_path: Path) -> None:
    shapes = random_shapes(10, seed=0)
    paths = write_shape_files(shapes, tmp_path / "shapes")
    for shape, path in zip(shapes, paths):
        assert json.loads(path.read_text())["units"] == "m"
        assert get_shape(path) == shape
    with pytest.raises(ShapeError, match="already exists"):
        write_shape_files(shapes, tmp_path / "shapes")


def test_notched_blocks_are_blocks_with_notches_cut_in() -> None:
    from shapely.geometry import Polygon

    shapes = random_shapes(30, seed=4, families=["notched"])
    for shape in shapes:
        outline = Polygon(shape.polygon_body)
        assert shape.area < 0.97 * outline.convex_hull.area, shape.name  # at least one notch, not a rectangle
        assert shape.area > 0.35 * outline.convex_hull.area, shape.name  # walls are left between the notches
    assert len({len(s.polygon_body) for s in shapes}) > 4  # one to four sides notched, three notch profiles


@pytest.mark.slow
@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_each_family_is_pushable_in_the_simulator(family: str) -> None:
    shape = random_shapes(1, seed=11, families=[family])[0]
    with PushSim(shape) as sim:
        state, _ = sim.reset(seed=0)
        rng = np.random.default_rng(0)
        for _ in range(3):
            p = int(rng.choice(shape.reachable_indices))
            result = sim.push([p, 0.0, 0.04])
            moved = np.linalg.norm(np.asarray(result.state_after[:2]) - np.asarray(result.state_before[:2]))
            assert moved > 0.01, (shape.name, p)


def test_bad_requests_are_refused() -> None:
    with pytest.raises(ConfigError, match="unknown shape families"):
        random_shapes(3, seed=0, families=["blob"])
    with pytest.raises(ConfigError, match="count"):
        random_shapes(0, seed=0)
    with pytest.raises(ConfigError, match="seed"):
        random_shapes(3, seed=-1)

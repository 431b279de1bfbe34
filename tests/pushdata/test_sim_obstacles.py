"""Physical box obstacles in the real PyBullet simulator: they block the object, refuse the rod, persist, replay."""

from __future__ import annotations

import numpy as np
import pytest
from shapely.geometry import Polygon

from pushdata.errors import ConfigError, SimulationError
from pushdata.format import schema
from pushdata.planar import body_to_world
from pushdata.shapes import Shape, get_shape
from pushdata.sim import FAILURE_REASONS, PushSim

START = np.array([0.55, 0.0, 0.0])


@pytest.fixture(scope="module")
def shape() -> Shape:
    return get_shape("U")


@pytest.fixture()
def sim(shape: Shape):
    with PushSim(shape) as simulator:
        yield simulator


def _middle_of_bottom(shape: Shape) -> int:
    """The reachable point on the outer bottom edge (outward normal -y) nearest below the centroid."""
    on_edge = np.flatnonzero(np.isclose(shape.perimeter_normals_body[:, 1], -1.0) & shape.reachable)
    return int(on_edge[np.argmin(np.abs(shape.perimeter_points_body[on_edge, 0]))])


def _top(shape: Shape) -> float:
    return float(shape.polygon_body[:, 1].max())


def test_a_box_in_the_way_stops_the_object(sim: PushSim, shape: Shape) -> None:
    push = [_middle_of_bottom(shape), 0.0, 0.1]
    sim.set_state(START)
    free = sim.push(push).state_after
    assert free[1] - START[1] > 0.08  # unobstructed, the object moves about l = 0.1 m along +y
    face = START[1] + _top(shape) + 0.03  # the box's near face, 3 cm beyond the object's top edge
    box = sim.add_obstacle((0.55, face + 0.02), (0.25, 0.04))
    assert box.body_id >= 0 and sim.obstacles == (box,)
    sim.set_state(START)
    blocked = sim.push(push).state_after
    reach = blocked[1] + _top(shape)  # the object's top edge, heading nearly unchanged
    assert reach == pytest.approx(face, abs=3e-3)  # stopped at the box ...
    assert blocked[1] < free[1] - 0.05  # ... well short of where it went without it
    footprint = Polygon(body_to_world(shape.polygon_body, blocked))
    assert footprint.intersection(box.footprint()).area < 1e-6  # and not inside it


def test_the_rod_may_not_hit_a_box_and_the_refusal_changes_nothing(sim: PushSim, shape: Shape) -> None:
    bottom = START[1] + float(shape.polygon_body[:, 1].min())
    sim.add_obstacle((0.55, bottom - 0.02), (0.25, 0.02))  # right where the rod starts a push on the bottom
    sim.set_state(START)
    with pytest.raises(SimulationError, match="hits obstacle 0") as refused:
        sim.push([_middle_of_bottom(shape), 0.0, 0.05])
    assert refused.value.reason == "obstacle_collision"
    np.testing.assert_array_equal(sim.get_state(), START)
    on_right = np.flatnonzero(np.isclose(shape.perimeter_normals_body[:, 0], 1.0) & shape.reachable)
    right = int(on_right[np.argmin(np.abs(shape.perimeter_points_body[on_right, 1]))])
    moved = sim.push([right, 0.0, 0.03]).state_after  # a push from the other side is fine
    assert moved[0] < START[0] - 0.02


def test_a_box_lower_than_the_rod_tip_lets_the_rod_pass(sim: PushSim, shape: Shape) -> None:
    bottom = START[1] + float(shape.polygon_body[:, 1].min())
    sim.add_obstacle((0.55, bottom - 0.02), (0.25, 0.02), height=0.01)  # below the rod's tip (2 cm)
    sim.set_state(START)
    assert sim.push([_middle_of_bottom(shape), 0.0, 0.03]).state_after[1] > START[1] + 0.02


def test_obstacles_persist_and_pushes_replay_bit_for_bit(shape: Shape) -> None:
    push = [_middle_of_bottom(shape), 0.2, 0.1]
    box = dict(centre_xy=(0.57, START[1] + _top(shape) + 0.04), size_xy=(0.12, 0.05), yaw=0.3)
    outcomes = []
    with PushSim(shape) as first, PushSim(shape) as second:
        first.add_obstacle(**box)
        second.add_obstacle(**box)
        first.reset(seed=3)
        first.push([_middle_of_bottom(shape), -0.4, 0.05])  # some history in the first simulator
        for simulator in (first, second, first):
            simulator.reset(options={"state": START})
            outcomes.append(simulator.push(push).state_after)
        assert len(first.obstacles) == 1  # reset and set_state keep the boxes
        first.clear_obstacles()
        assert first.obstacles == ()
        first.set_state(START)
        unobstructed = first.push(push).state_after
    np.testing.assert_array_equal(outcomes[0], outcomes[1])
    np.testing.assert_array_equal(outcomes[0], outcomes[2])
    assert unobstructed[1] > outcomes[0][1] + 0.02  # without the box the same push goes further


def test_the_object_cannot_be_placed_inside_a_box(sim: PushSim) -> None:
    sim.set_state(START)
    sim.add_obstacle(START[:2], (0.05, 0.05))  # over the object where it lies now
    with pytest.raises(SimulationError, match="obstacle was added over the object") as stale:
        sim.push([0, 0.0, 0.01])
    assert stale.value.reason == "obstacle_collision"
    with pytest.raises(ConfigError, match="inside obstacle 0"):
        sim.set_state(START)
    sim.set_state([0.40, -0.25, 0.0])  # elsewhere is fine
    state, _ = sim.reset(seed=0)  # random starts avoid the box
    assert not Polygon(body_to_world(sim.shape.polygon_body, state)).intersects(sim.obstacles[0].footprint())


@pytest.mark.parametrize("kwargs, match", [
    (dict(centre_xy=(0.5, 0.0), size_xy=(0.0, 0.1)), "size_xy"),
    (dict(centre_xy=(0.5,), size_xy=(0.1, 0.1)), "centre_xy"),
    (dict(centre_xy=(0.5, 0.0), size_xy=(0.1, 0.1), height=0.5), "fingers"),
    (dict(centre_xy=(0.5, float("nan")), size_xy=(0.1, 0.1)), "finite"),
])
def test_bad_obstacles_are_refused(sim: PushSim, kwargs: dict, match: str) -> None:  # type: ignore[type-arg]
    with pytest.raises(ConfigError, match=match):
        sim.add_obstacle(**kwargs)
    assert sim.obstacles == ()


def test_the_new_failure_reason_is_a_dataset_status() -> None:
    assert "obstacle_collision" in FAILURE_REASONS
    assert schema.FAILURE_REASONS == FAILURE_REASONS and "obstacle_collision" in schema.STATUS_VALUES

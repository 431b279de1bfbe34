"""Push geometry (paper eq. (1)-(2)) checked by hand on a square, action validation and action bounds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pushdata.errors import ActionError, ConfigError
from pushdata.shapes import Shape, get_shape
from pushdata.sim.actions import push_direction_body, push_path_world, validate_action
from pushdata.sim.config import ActionBounds, SimConfig


@pytest.fixture(scope="module")
def square() -> Shape:
    """A 0.1 m square with 8 perimeter points, 0.05 m apart, numbered clockwise from the top-left corner."""
    return Shape("square", np.array([[0, 0], [0.1, 0], [0.1, 0.1], [0, 0.1]]), n_perimeter=8)


def test_square_perimeter_table_is_what_the_hand_computation_uses(square: Shape) -> None:
    # clockwise from the top-left corner (-0.05, 0.05): two points on the top edge, then the right edge
    np.testing.assert_allclose(square.perimeter_points_body[0], [-0.025, 0.05], atol=1e-12)
    np.testing.assert_allclose(square.perimeter_points_body[2], [0.05, 0.025], atol=1e-12)
    np.testing.assert_allclose(square.perimeter_normals_body[2], [1.0, 0.0], atol=1e-12)


def test_inward_push_on_the_right_edge_of_a_rotated_square(square: Shape) -> None:
    state = np.array([1.0, 2.0, math.pi / 2])  # body x axis points along world +y
    start, end, direction = push_path_world(square, state, [2, 0.0, 0.03])
    # eq (1): R(pi/2) [0.05, 0.025] + [1, 2] = [-0.025, 0.05] + [1, 2]
    np.testing.assert_allclose(start, [0.975, 2.05], atol=1e-12)
    # psi = atan2(0, 1) = 0, phi_B = 0; eq (2): R(pi/2) [0.05 - 0.03, 0.025] + [1, 2]
    np.testing.assert_allclose(end, [0.975, 2.02], atol=1e-12)
    # inward normal (-1, 0) in the body frame is world -y
    np.testing.assert_allclose(direction, [0.0, -1.0], atol=1e-12)


def test_oblique_push_turns_the_direction_counter_clockwise(square: Shape) -> None:
    state = np.array([0.5, 0.0, 0.0])
    phi, length = math.pi / 4, 0.04
    start, end, direction = push_path_world(square, state, [2, phi, length])
    # phi_B = pi/4 + 0; direction -(cos, sin) = (-0.7071, -0.7071): the inward normal (-1, 0) turned +45 deg
    c = math.cos(math.pi / 4)
    np.testing.assert_allclose(direction, [-c, -c], atol=1e-12)
    np.testing.assert_allclose(start, [0.55, 0.025], atol=1e-12)
    np.testing.assert_allclose(end, [0.55 - length * c, 0.025 - length * c], atol=1e-12)
    assert np.linalg.norm(end - start) == pytest.approx(length)


def test_top_edge_normal_gives_psi_of_90_degrees(square: Shape) -> None:
    # point 0: normal (0, 1), psi = pi/2; with phi = -pi/6 the push heads down and to the left
    direction = push_direction_body(square, 0, -math.pi / 6)
    expected = -np.array([math.cos(-math.pi / 6 + math.pi / 2), math.sin(-math.pi / 6 + math.pi / 2)])
    np.testing.assert_allclose(direction, expected, atol=1e-12)
    assert direction[0] < 0 and direction[1] < 0


def test_zero_length_push_ends_where_it_starts(square: Shape) -> None:
    start, end, _ = push_path_world(square, [0.3, -0.1, 1.0], [5, 0.3, 0.0])
    np.testing.assert_array_equal(start, end)


@pytest.mark.parametrize(
    ("action", "needle"),
    [
        ([1, 0.0], "3 numbers"),
        ([1, 0.0, 0.05, 1.0], "3 numbers"),
        ([[1, 0.0, 0.05]], "3 numbers"),
        ([1, float("nan"), 0.05], "NaN"),
        ([1, 0.0, float("inf")], "NaN or infinity"),
        ([1.5, 0.0, 0.05], "p=1.5"),
        ([-1, 0.0, 0.05], "p=-1"),
        ([48, 0.0, 0.05], "p=48"),
        ([1, 1.7, 0.05], "phi=1.7"),
        ([1, -1.6, 0.05], "phi=-1.6"),
        ([1, 0.0, -0.01], "l=-0.01"),
        ([1, 0.0, 0.2], "l=0.2"),
    ],
)
def test_bad_actions_raise_action_error_quoting_the_value(action: list, needle: str) -> None:
    shape = get_shape("U")
    with pytest.raises(ActionError) as info:
        validate_action(shape, action, ActionBounds())
    assert needle in str(info.value)


def test_unreachable_point_is_rejected_with_advice() -> None:
    shape = get_shape("U")
    blocked = int(np.flatnonzero(~shape.reachable)[0])
    with pytest.raises(ActionError, match="not reachable") as info:
        validate_action(shape, [blocked, 0.0, 0.05], ActionBounds())
    assert f"p={blocked}" in str(info.value) and "reachable_indices" in str(info.value)


def test_valid_action_is_parsed_and_bounds_are_inclusive() -> None:
    shape = get_shape("U")
    bounds = ActionBounds(max_phi=1.0, max_push_length=0.08, min_push_length=0.01)
    p = int(shape.reachable_indices[0])
    assert validate_action(shape, np.array([float(p), 1.0, 0.08]), bounds) == (p, 1.0, 0.08)
    assert validate_action(shape, (p, -1.0, 0.01), bounds)[1:] == (-1.0, 0.01)
    with pytest.raises(ActionError, match="outside"):
        validate_action(shape, [p, 0.0, 0.005], bounds)


def test_action_bounds_low_high_and_round_trip() -> None:
    bounds = ActionBounds(max_phi=1.2, max_push_length=0.07)
    np.testing.assert_allclose(bounds.low(48), [0.0, -1.2, 0.0])
    np.testing.assert_allclose(bounds.high(48), [47.0, 1.2, 0.07])
    assert ActionBounds.from_dict(bounds.to_dict()) == bounds
    with pytest.raises(ConfigError, match="max_phi=2.0"):
        ActionBounds(max_phi=2.0)
    with pytest.raises(ConfigError, match="min_push_length"):
        ActionBounds(max_push_length=0.05, min_push_length=0.06)
    with pytest.raises(ConfigError, match="did you mean 'max_phi'"):
        ActionBounds.from_dict({"max_ph": 1.0})


def test_sim_config_round_trips_through_json_and_validates() -> None:
    import json

    config = SimConfig(push_speed=0.2, bounds=ActionBounds(max_push_length=0.05), workspace_low=(0.35, -0.3))
    again = SimConfig.from_dict(json.loads(json.dumps(config.to_dict())))
    assert again == config and isinstance(again.bounds, ActionBounds) and again.workspace_low == (0.35, -0.3)
    with pytest.raises(ConfigError, match="push_speed=-1"):
        SimConfig(push_speed=-1)
    with pytest.raises(ConfigError, match="solver_iterations=2.5"):
        SimConfig(solver_iterations=2.5)
    with pytest.raises(ConfigError, match="start box"):
        SimConfig(start_low=(0.2, -0.1))
    with pytest.raises(ConfigError, match="did you mean 'push_speed'"):
        SimConfig.from_dict({"push_sped": 0.2})

"""The PyBullet pushing simulator, on the real engine with the real Panda.

The U shape is built with ``n_perimeter=70`` so its perimeter points on the outer bottom edge lie every
centimetre, one of them exactly below the centroid.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest
import shapely
from shapely.geometry import Polygon

from pushdata.errors import ActionError, ConfigError, SimulationError
from pushdata.planar import body_to_world, rotation_matrix
from pushdata.shapes import Shape, get_shape
from pushdata.sim import FAILURE_REASONS, PushResult, PushSim
from pushdata.sim.actions import push_path_world
from pushdata.sim.body import COLLISION_MARGIN
from pushdata.sim.config import SimConfig

CENTRE = np.array([0.55, 0.0, 0.0])


@pytest.fixture(scope="module")
def shape() -> Shape:
    return get_shape("U", n_perimeter=70)


@pytest.fixture(scope="module")
def sim(shape: Shape):
    with PushSim(shape) as simulator:
        yield simulator


def _bottom_edge(shape: Shape) -> tuple[np.ndarray, np.ndarray]:
    """Indices and body-frame x of the perimeter points on the outer bottom edge (outward normal -y)."""
    on_edge = np.flatnonzero(np.isclose(shape.perimeter_normals_body[:, 1], -1.0))
    return on_edge, shape.perimeter_points_body[on_edge, 0]


def _right_edge(shape: Shape) -> int:
    """A perimeter point on the outer right edge (outward normal +x), a little below the centroid."""
    on_edge = np.flatnonzero(np.isclose(shape.perimeter_normals_body[:, 0], 1.0)
                             & (shape.perimeter_points_body[:, 0] > 0.07))
    return int(on_edge[np.argmin(np.abs(shape.perimeter_points_body[on_edge, 1]))])


def _middle_of_bottom(shape: Shape) -> int:
    indices, xs = _bottom_edge(shape)
    best = int(indices[np.argmin(np.abs(xs))])
    assert abs(shape.perimeter_points_body[best, 0]) < 1e-9  # the fixture's table has an exact middle
    return best


# ---------------------------------------------------------------------- push physics
@pytest.mark.parametrize("theta", [0.0, 0.7, 2.2, -2.9])
def test_centred_inward_push_moves_the_object_about_l_without_turning(sim: PushSim, shape: Shape,
                                                                      theta: float) -> None:
    length = 0.05
    p_mid = _middle_of_bottom(shape)
    start = np.array([0.55, 0.0, theta])
    sim.set_state(start)
    result = sim.push([p_mid, 0.0, length])
    inward_world = rotation_matrix(theta) @ -shape.perimeter_normals_body[p_mid]
    moved = result.state_after[:2] - start[:2]
    along = float(moved @ inward_world)
    across = float(moved @ np.array([-inward_world[1], inward_world[0]]))
    turn = math.degrees(math.remainder(result.state_after[2] - theta, 2 * math.pi))
    assert along == pytest.approx(length, abs=1e-3)  # the README's claim: 0.0500 m for l = 0.05
    assert abs(across) < 0.02 * length
    assert abs(turn) < 0.1  # symmetric push, isotropic friction: no measurable turn
    np.testing.assert_array_equal(sim.get_state(), result.state_after)


def test_push_outcome_in_the_body_frame_does_not_depend_on_the_heading(sim: PushSim, shape: Shape) -> None:
    action = [_middle_of_bottom(shape) - 3, 0.4, 0.06]
    outcomes = []
    for theta in (0.0, 0.8, -2.3):
        start = np.array([0.55, 0.02, theta])
        sim.set_state(start)
        after = sim.push(action).state_after
        moved_body = rotation_matrix(theta).T @ (after[:2] - start[:2])
        outcomes.append([*moved_body, math.remainder(after[2] - theta, 2 * math.pi)])
    outcomes = np.array(outcomes)
    assert np.abs(outcomes[:, :2] - outcomes[0, :2]).max() < 5e-4
    assert np.degrees(np.abs(outcomes[:, 2] - outcomes[0, 2]).max()) < 0.3


def test_bullet_friction_model_also_pushes(shape: Shape) -> None:
    with PushSim(shape, SimConfig(friction_model="bullet")) as simulator:
        simulator.set_state(CENTRE)
        after = simulator.push([_middle_of_bottom(shape), 0.0, 0.04]).state_after
    assert after[1] - CENTRE[1] == pytest.approx(0.04, rel=0.15)


def test_zero_length_push_only_touches_the_object(sim: PushSim, shape: Shape) -> None:
    sim.set_state(CENTRE)
    result = sim.push([_middle_of_bottom(shape), 0.0, 0.0])
    assert np.linalg.norm(result.state_after[:2] - CENTRE[:2]) < 2e-3


def _torque_sign(shape: Shape, p_index: int, phi: float) -> float:
    """Sign of the z torque about the centroid of a force along the push direction at point p (body frame)."""
    _, _, direction = push_path_world(shape, [0.0, 0.0, 0.0], [p_index, phi, 0.05])
    lever = shape.perimeter_points_body[p_index]
    return float(np.sign(lever[0] * direction[1] - lever[1] * direction[0]))


@pytest.mark.parametrize("case", ["right_of_centre", "left_of_centre", "phi_positive", "phi_negative"])
def test_off_centre_and_oblique_pushes_turn_the_way_the_torque_says(sim: PushSim, shape: Shape, case: str) -> None:
    indices, xs = _bottom_edge(shape)
    p_mid = _middle_of_bottom(shape)
    p_index, phi = {
        "right_of_centre": (int(indices[np.argmin(np.abs(xs - 0.05))]), 0.0),
        "left_of_centre": (int(indices[np.argmin(np.abs(xs + 0.05))]), 0.0),
        "phi_positive": (p_mid, 0.6),
        "phi_negative": (p_mid, -0.6),
    }[case]
    expected = _torque_sign(shape, p_index, phi)
    assert expected != 0.0
    sim.set_state(CENTRE)
    result = sim.push([p_index, phi, 0.05])
    turn = math.degrees(math.remainder(result.state_after[2] - CENTRE[2], 2 * math.pi))
    assert np.sign(turn) == expected
    assert abs(turn) > 2.0


def test_observe_cloud_matches_the_simulated_body(sim: PushSim, shape: Shape) -> None:
    sim.set_state(CENTRE)
    result = sim.push([_middle_of_bottom(shape) - 4, 0.3, 0.06])
    state = result.state_after
    cloud = sim.observe_cloud(state)
    assert cloud.shape == (shape.n_cloud, 2)
    np.testing.assert_allclose(cloud, body_to_world(shape.cloud_body, state), atol=1e-12)
    # every cloud point lies on the simulated object: a vertical ray through it hits the body
    starts = [[x, y, 0.3] for x, y in cloud]
    ends = [[x, y, 0.001] for x, y in cloud]
    hits = p.rayTestBatch(starts, ends, physicsClientId=sim.client_id)
    assert all(hit[0] == sim.object_id for hit in hits)
    # and a ray just outside the footprint misses it
    outside = body_to_world(np.array([[0.0, -0.06], [0.0, 0.0]]), state)  # below the U and inside its slot
    misses = p.rayTestBatch([[x, y, 0.3] for x, y in outside], [[x, y, 0.001] for x, y in outside],
                            physicsClientId=sim.client_id)
    assert all(hit[0] != sim.object_id for hit in misses)


def test_collision_geometry_is_the_exact_polygon_up_to_rounded_corners(sim: PushSim, shape: Shape) -> None:
    sim.set_state(CENTRE)
    probe_shape = p.createCollisionShape(p.GEOM_SPHERE, radius=0.004, physicsClientId=sim.client_id)
    probe = p.createMultiBody(0.0, probe_shape, basePosition=[0, 0, 5], physicsClientId=sim.client_id)
    try:
        footprint = Polygon(body_to_world(shape.polygon_body, CENTRE))
        corner_rounding = COLLISION_MARGIN * (math.sqrt(2.0) - 1.0) + 1e-5  # largest error at a square corner
        probes = [([0.0, -0.06], 2e-5), ([0.09, 0.02], 2e-5), ([0.0, 0.03], 2e-5), ([0.02, -0.005], 2e-5),
                  ([0.0, 0.10], corner_rounding), ([-0.08, 0.08], corner_rounding)]
        for body_xy, tolerance in probes:
            xy = body_to_world(np.array(body_xy), CENTRE)
            p.resetBasePositionAndOrientation(probe, [xy[0], xy[1], 0.025], [0, 0, 0, 1],
                                              physicsClientId=sim.client_id)
            points = p.getClosestPoints(probe, sim.object_id, 0.1, physicsClientId=sim.client_id)
            simulated = min(pt[8] for pt in points)
            exact = float(shapely.distance(footprint, shapely.points(xy))) - 0.004
            assert simulated == pytest.approx(exact, abs=tolerance)
    finally:
        p.removeBody(probe, physicsClientId=sim.client_id)


# ---------------------------------------------------------------------- failures
def test_push_out_of_the_workspace_is_reported(shape: Shape) -> None:
    right = _right_edge(shape)
    with PushSim(shape) as simulator:
        simulator.set_state([0.34, 0.0, 0.0])
        state, reward, terminated, truncated, info = simulator.step([right, 0.0, 0.1])
        assert terminated and not truncated and reward == 0.0
        assert info["failure"] == "out_of_workspace" and "workspace" in info["message"]
        assert state[0] < simulator.config.workspace_low[0]
        with pytest.raises(SimulationError, match="reset") as again:
            simulator.push([right, 0.0, 0.01])
        assert again.value.reason == "out_of_workspace"
        simulator.reset(seed=1)
        assert isinstance(simulator.push([right, 0.0, 0.01]), PushResult)


def test_falling_off_a_small_table_is_reported(shape: Shape) -> None:
    config = SimConfig(table_low=(0.30, -0.35), table_high=(0.80, 0.35))  # the table is just the workspace
    right = _right_edge(shape)
    with PushSim(shape, config) as simulator:
        simulator.set_state([0.34, 0.0, 0.0])
        with pytest.raises(SimulationError) as failure:
            simulator.push([right, 0.0, 0.1])
        assert failure.value.reason == "off_table" and failure.value.reason in FAILURE_REASONS


def test_a_tall_post_pushed_near_its_top_tips_over() -> None:
    post = Shape("post", np.array([[0, 0], [0.03, 0], [0.03, 0.03], [0, 0.03]]), thickness=0.1, n_perimeter=8)
    with PushSim(post, SimConfig(pusher_height=0.085)) as simulator:
        simulator.set_state(CENTRE)
        with pytest.raises(SimulationError, match="tipped over") as failure:
            simulator.push([5, 0.0, 0.05])  # a point on the bottom edge, pushed along +y at 8.5 cm height
    assert failure.value.reason == "tipped"


def _colliding_approach(shape: Shape) -> np.ndarray:
    """A valid action whose stand-off rod disk overlaps the U (found by plain geometry)."""
    footprint = Polygon(shape.polygon_body)
    radius, gap = shape.pusher_radius, SimConfig().standoff
    for p_index in shape.reachable_indices:
        for phi in (-1.5, 1.5):
            start, _, direction = push_path_world(shape, [0.0, 0.0, 0.0], [p_index, phi, 0.05])
            centre = start + radius * shape.perimeter_normals_body[p_index] - gap * direction
            if shapely.distance(footprint, shapely.points(centre)) < 0.5 * radius:
                return np.array([float(p_index), phi, 0.05])
    raise AssertionError("no colliding approach found")


def test_approach_collision_is_detected_before_anything_moves(sim: PushSim, shape: Shape) -> None:
    sim.set_state(CENTRE)
    with pytest.raises(SimulationError, match="overlaps") as failure:
        sim.push(_colliding_approach(shape))
    assert failure.value.reason == "approach_collision"
    np.testing.assert_array_equal(sim.get_state(), CENTRE)
    sim.push([_middle_of_bottom(shape), 0.0, 0.02])  # the state is still usable


def test_unreachable_push_line_is_ik_failed(sim: PushSim, shape: Shape) -> None:
    far = np.array([0.79, 0.0, 0.0])  # the right edge is at x = 0.865: beyond the arm's reach
    sim.set_state(far)
    with pytest.raises(SimulationError, match="base axis") as failure:
        sim.push([_right_edge(shape), 0.0, 0.03])
    assert failure.value.reason == "ik_failed"
    np.testing.assert_array_equal(sim.get_state(), far)


def test_invalid_action_raises_action_error_and_keeps_the_state(sim: PushSim, shape: Shape) -> None:
    sim.set_state(CENTRE)
    with pytest.raises(ActionError, match="phi=2.0"):
        sim.push([_middle_of_bottom(shape), 2.0, 0.05])
    with pytest.raises(ActionError, match="not an integer"):
        sim.step([10.5, 0.0, 0.05])
    np.testing.assert_array_equal(sim.get_state(), CENTRE)


def test_bad_states_and_options_raise_config_error(sim: PushSim) -> None:
    with pytest.raises(ConfigError, match="outside the workspace"):
        sim.set_state([0.1, 0.0, 0.0])
    with pytest.raises(ConfigError, match="three finite numbers"):
        sim.reset(options={"state": [0.5, 0.0]})
    with pytest.raises(ConfigError, match="unknown reset options"):
        sim.reset(options={"pose": [0.5, 0.0, 0.0]})


def test_too_thick_object_for_the_rod_is_refused() -> None:
    thick = get_shape("U", thickness=0.15)
    with pytest.raises(ConfigError, match="pusher_length"):
        PushSim(thick)


# ---------------------------------------------------------------------- determinism and API
def _random_actions(shape: Shape, n: int, seed: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [np.array([float(rng.choice(shape.reachable_indices)), rng.uniform(-1.2, 1.2), rng.uniform(0.0, 0.06)])
            for _ in range(n)]


def _rollout(simulator: PushSim, actions: list[np.ndarray]) -> tuple[list[np.ndarray], list[str]]:
    states, failures = [simulator.get_state()], []
    for action in actions:
        state, _, terminated, _, info = simulator.step(action)
        states.append(state)
        if terminated:
            failures.append(info["failure"])
            break
    return states, failures


def test_two_simulators_with_the_same_seed_and_actions_agree_bit_for_bit(shape: Shape) -> None:
    actions = _random_actions(shape, 6, seed=4)
    with PushSim(shape) as first, PushSim(shape) as second:
        first.reset(seed=11)
        second.reset(seed=11)
        (a, failures_a), (b, failures_b) = _rollout(first, actions), _rollout(second, actions)
    assert len(a) == len(b) > 3 and failures_a == failures_b
    assert all(np.array_equal(x, y) for x, y in zip(a, b))


def test_a_push_depends_only_on_the_state_and_the_action(sim: PushSim, shape: Shape) -> None:
    sim.reset(seed=12)
    results = [sim.push(action) for action in _random_actions(shape, 3, seed=5)[:3]]
    with PushSim(shape) as fresh:
        for result in results[1:]:
            fresh.set_state(result.state_before)
            replay = fresh.push(result.action)
            np.testing.assert_array_equal(replay.state_after, result.state_after)


def test_reset_is_reproducible_and_respects_the_start_box(sim: PushSim) -> None:
    first, info = sim.reset(seed=3)
    second, _ = sim.reset(seed=3)
    other, _ = sim.reset(seed=4)
    assert info == {"seed": 3}
    np.testing.assert_array_equal(first, second)
    assert not np.array_equal(first, other)
    low, high = sim.config.start_low, sim.config.start_high
    assert low[0] <= first[0] <= high[0] and low[1] <= first[1] <= high[1] and -math.pi < first[2] <= math.pi
    placed, _ = sim.reset(options={"state": [0.5, 0.1, 4.0]})
    np.testing.assert_array_equal(placed, [0.5, 0.1, 4.0 - 2 * math.pi])
    position, _ = p.getBasePositionAndOrientation(sim.object_id, physicsClientId=sim.client_id)
    np.testing.assert_allclose(position[:2], [0.5, 0.1], atol=1e-12)


def test_step_result_and_stats(sim: PushSim, shape: Shape) -> None:
    sim.set_state(CENTRE)
    before = sim.stats.sim_steps
    state, reward, terminated, truncated, info = sim.step([_middle_of_bottom(shape), 0.0, 0.03])
    result = info["result"]
    assert (reward, terminated, truncated) == (0.0, False, False)
    np.testing.assert_array_equal(state, result.state_after)
    np.testing.assert_array_equal(result.state_before, CENTRE)
    assert result.sim_steps == sim.stats.sim_steps - before > 0
    assert result.sim_seconds == pytest.approx(result.sim_steps * sim.config.time_step)
    assert np.linalg.norm(result.push_end_world - result.push_start_world) == pytest.approx(0.03)
    assert 0.0 < sim.stats.step_share < 1.0 and sim.stats.pushes > 0
    assert sim.action_bounds is sim.config.bounds


# ---------------------------------------------------------------------- building blocks
def test_trapezoid_profile_reaches_the_end_at_rest() -> None:
    from pushdata.sim.panda import TrapezoidProfile

    long = TrapezoidProfile(0.1, speed=0.25, acceleration=2.5)
    assert long.duration == pytest.approx(0.1 / 0.25 + 0.25 / 2.5)
    assert long.at(long.duration) == pytest.approx((0.1, 0.0))
    assert long.at(long.duration / 2) == pytest.approx((0.05, 0.25))
    short = TrapezoidProfile(0.01, speed=0.25, acceleration=2.5)  # never reaches cruise speed
    assert short.speed == pytest.approx(math.sqrt(0.01 * 2.5)) and short.at(short.duration)[0] == pytest.approx(0.01)
    assert TrapezoidProfile(0.0, speed=0.25, acceleration=2.5).duration == 0.0


def test_footprint_cells_cover_the_area_around_the_centroid(shape: Shape) -> None:
    from pushdata.sim.body import footprint_cells

    points, weights = footprint_cells(shape, 100)
    assert 80 <= len(points) <= 160 and weights.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(weights @ points, [0.0, 0.0], atol=1e-12)
    footprint = Polygon(shape.polygon_body)
    assert all(footprint.covers(shapely.Point(xy)) for xy in points)

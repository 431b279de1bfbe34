"""The planar kernel: the numpy module and its torch twin agree, and the pose algebra holds."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

import pushdata.planar as npl
import pushmodels.planar as tpl

RNG = np.random.default_rng(8)
POSES = np.concatenate([RNG.uniform(-2.0, 2.0, (256, 2)), RNG.uniform(-12.0, 12.0, (256, 1))], axis=1)
OTHER = np.concatenate([RNG.uniform(-2.0, 2.0, (256, 2)), RNG.uniform(-12.0, 12.0, (256, 1))], axis=1)
POINTS = RNG.uniform(-0.1, 0.1, (256, 2))
CLOUD = RNG.uniform(-0.1, 0.1, (40, 2))
QUATERNIONS = RNG.normal(size=(256, 4))
QUATERNIONS /= np.linalg.norm(QUATERNIONS, axis=1, keepdims=True)

T = torch.from_numpy
NAMES = sorted(set(npl.__all__))


def test_the_twins_have_the_same_names() -> None:
    assert sorted(npl.__all__) == sorted(tpl.__all__)
    for name in NAMES:
        assert callable(getattr(npl, name)) and callable(getattr(tpl, name))


CASES = {
    "wrap_angle": (POSES[:, 2] * 3.0,),
    "rotation_matrix": (POSES[:, 2],),
    "rotate": (POINTS, POSES[:, 2]),
    "compose": (POSES, OTHER),
    "invert": (POSES,),
    "relative_pose": (POSES, OTHER),
    "body_to_world": (POINTS, POSES),
    "world_to_body": (POINTS, POSES),
    "clouds_world": (CLOUD, POSES),
    "yaw_from_quaternion": (QUATERNIONS,),
    "mean_point_distance": (CLOUD, POSES, OTHER),
}


def test_every_name_has_an_agreement_case() -> None:
    assert sorted(CASES) == NAMES


@pytest.mark.parametrize("name", NAMES)
def test_numpy_and_torch_agree_on_random_inputs(name: str) -> None:
    args = CASES[name]
    expected = np.asarray(getattr(npl, name)(*args))
    got = getattr(tpl, name)(*(T(a) for a in args))
    assert isinstance(got, torch.Tensor) and got.dtype == torch.float64
    assert got.shape == expected.shape
    np.testing.assert_allclose(got.numpy(), expected, rtol=0.0, atol=1e-12)
    got32 = getattr(tpl, name)(*(T(a).float() for a in args))
    np.testing.assert_allclose(got32.double().numpy(), expected, rtol=0.0, atol=2e-5)


def test_numpy_and_torch_agree_to_the_last_bits() -> None:
    # wrap_angle is IEEE arithmetic only: the same bits. The others go through sin/cos (and atan2), which numpy
    # and torch take from different vectorised libraries: on an AMD EPYC machine 1-2 of 512 values differ in
    # the last bit, so they are held to two units in the last place of their intermediates (order 1).
    args = CASES["wrap_angle"]
    np.testing.assert_array_equal(tpl.wrap_angle(*(T(a) for a in args)).numpy(), npl.wrap_angle(*args))
    for name in ("rotate", "compose", "invert", "relative_pose", "body_to_world", "world_to_body", "clouds_world"):
        args = CASES[name]
        got, expected = getattr(tpl, name)(*(T(a) for a in args)).numpy(), np.asarray(getattr(npl, name)(*args))
        scale = np.maximum(np.abs(expected), 1.0)  # rounding of intermediates of order 1 (cos, sin, radians)
        assert (np.abs(got - expected) <= 2.0 * np.spacing(scale)).all(), name


def test_broadcasting_over_leading_dimensions() -> None:
    grid = POSES.reshape(16, 16, 3)
    assert npl.compose(grid, OTHER[0]).shape == (16, 16, 3)
    assert npl.body_to_world(CLOUD, POSES[0]).shape == (40, 2)
    assert npl.body_to_world(POINTS, POSES).shape == (256, 2)
    np.testing.assert_array_equal(npl.clouds_world(CLOUD, POSES), npl.body_to_world(CLOUD[None], POSES[:, None]))
    assert npl.mean_point_distance(CLOUD, grid, OTHER[0]).shape == (16, 16)
    assert isinstance(npl.mean_point_distance(CLOUD, POSES[0], OTHER[0]), float)
    assert tpl.mean_point_distance(T(CLOUD), T(grid), T(OTHER[0])).shape == (16, 16)
    assert npl.rotation_matrix(0.3).shape == (2, 2) and npl.rotation_matrix(POSES[:, 2]).shape == (256, 2, 2)


def test_rotation_matrix_is_what_rotate_and_body_to_world_apply() -> None:
    rotated = np.einsum("nij,nj->ni", npl.rotation_matrix(POSES[:, 2]), POINTS)
    np.testing.assert_allclose(npl.rotate(POINTS, POSES[:, 2]), rotated, atol=1e-15)
    np.testing.assert_allclose(npl.body_to_world(POINTS, POSES), rotated + POSES[:, :2], atol=1e-15)


def test_compose_of_relative_pose_is_the_other_pose() -> None:
    back = npl.compose(POSES, npl.relative_pose(POSES, OTHER))
    np.testing.assert_allclose(back[:, :2], OTHER[:, :2], atol=1e-12)
    np.testing.assert_allclose(npl.wrap_angle(back[:, 2] - OTHER[:, 2]), 0.0, atol=1e-12)
    delta = np.concatenate([POINTS, RNG.uniform(-3.0, 3.0, (256, 1))], axis=1)
    np.testing.assert_allclose(npl.relative_pose(POSES, npl.compose(POSES, delta)), delta, atol=1e-12)
    twin = tpl.relative_pose(T(POSES), tpl.compose(T(POSES), T(delta)))
    torch.testing.assert_close(twin, T(delta), atol=1e-12, rtol=0.0)


def test_invert_undoes_a_pose() -> None:
    np.testing.assert_allclose(npl.compose(POSES, npl.invert(POSES)), 0.0, atol=1e-12)
    np.testing.assert_allclose(npl.relative_pose(POSES, np.zeros(3)), npl.invert(POSES), atol=1e-12)
    twice = npl.invert(npl.invert(POSES))
    np.testing.assert_allclose(twice[:, :2], POSES[:, :2], atol=1e-12)
    np.testing.assert_allclose(npl.wrap_angle(twice[:, 2] - POSES[:, 2]), 0.0, atol=1e-12)


def test_world_to_body_inverts_body_to_world() -> None:
    np.testing.assert_allclose(npl.world_to_body(npl.body_to_world(POINTS, POSES), POSES), POINTS, atol=1e-12)
    world = tpl.body_to_world(T(POINTS), T(POSES))
    torch.testing.assert_close(tpl.world_to_body(world, T(POSES)), T(POINTS), atol=1e-12, rtol=0.0)


@settings(max_examples=200, deadline=None)
@given(st.floats(-1e4, 1e4, allow_nan=False))
def test_wrap_range_and_congruence(angle: float) -> None:
    wrapped = npl.wrap_angle(angle)
    assert isinstance(wrapped, float)
    assert -math.pi < wrapped <= math.pi
    assert math.isclose(math.remainder(wrapped - angle, 2 * math.pi), 0.0, abs_tol=1e-9)
    assert float(tpl.wrap_angle(torch.tensor(angle, dtype=torch.float64))) == wrapped


def test_wrap_edges_and_dtypes() -> None:
    assert npl.wrap_angle(math.pi) == math.pi and npl.wrap_angle(-math.pi) == math.pi
    assert npl.wrap_angle(3 * math.pi) == pytest.approx(math.pi)
    assert npl.wrap_angle(np.float32([4.0])).dtype == np.float32
    assert npl.wrap_angle(np.arange(3)).dtype == np.float64


@settings(max_examples=100, deadline=None)
@given(st.floats(-math.pi, math.pi), st.floats(-1.0, 1.0), st.floats(-1.0, 1.0))
def test_yaw_from_quaternion_reads_the_heading_under_tilt(yaw: float, roll: float, pitch: float) -> None:
    # q = q_yaw * q_tilt: tilting first about the body axes then yawing keeps the heading of a small tilt.
    q = _quaternion_zyx(yaw, 0.0, 0.0)
    assert npl.yaw_from_quaternion(q) == pytest.approx(yaw, abs=1e-12) or abs(abs(yaw) - math.pi) < 1e-9
    tilted = _quaternion_zyx(yaw, pitch * 0.1, roll * 0.1)
    heading = npl.yaw_from_quaternion(tilted)
    assert abs(npl.wrap_angle(heading - yaw)) < 0.02
    assert npl.yaw_from_quaternion(2.0 * np.asarray(tilted)) == pytest.approx(heading, abs=1e-12)


def test_yaw_from_quaternion_batch_equals_one_at_a_time() -> None:
    batch = npl.yaw_from_quaternion(QUATERNIONS)
    np.testing.assert_array_equal(batch, [npl.yaw_from_quaternion(q) for q in QUATERNIONS])
    unit = npl.yaw_from_quaternion(QUATERNIONS, assume_unit=True)
    np.testing.assert_allclose(unit, batch, atol=1e-12)
    with pytest.raises(ValueError, match="shape"):
        npl.yaw_from_quaternion([0.0, 0.0, 1.0])


def _quaternion_zyx(yaw: float, pitch: float, roll: float) -> tuple[float, float, float, float]:
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy)


def test_mean_point_distance_properties() -> None:
    d = npl.mean_point_distance(CLOUD, POSES, OTHER)
    assert (d >= 0).all()
    np.testing.assert_allclose(npl.mean_point_distance(CLOUD, POSES, POSES), 0.0, atol=0.0)
    np.testing.assert_allclose(npl.mean_point_distance(CLOUD, OTHER, POSES), d, atol=1e-15)
    shifted = POSES + np.array([0.0, 0.0, 2 * math.pi])
    np.testing.assert_allclose(npl.mean_point_distance(CLOUD, shifted, OTHER), d, atol=1e-12)
    # invariant to moving both poses by one rigid motion: compare in the body frame of a third pose
    frame = np.array([0.3, -0.2, 1.1])
    body = npl.mean_point_distance(CLOUD, npl.relative_pose(frame, POSES), npl.relative_pose(frame, OTHER))
    np.testing.assert_allclose(body, d, atol=1e-12)
    # the definition, point by point
    a, b = npl.clouds_world(CLOUD, POSES), npl.clouds_world(CLOUD, OTHER)
    np.testing.assert_allclose(d, np.linalg.norm(a - b, axis=-1).mean(axis=1), atol=1e-12)


def test_mean_point_distance_gradient_is_finite_at_zero() -> None:
    pose = torch.tensor([[0.1, 0.2, 0.3]], dtype=torch.float64, requires_grad=True)
    tpl.mean_point_distance(T(CLOUD), pose, pose.detach()).sum().backward()
    assert pose.grad is not None and torch.isfinite(pose.grad).all()


def test_mean_point_distance_takes_one_cloud_per_pose() -> None:
    clouds = RNG.uniform(-0.1, 0.1, (8, 40, 2))
    per_row = npl.mean_point_distance(clouds, POSES[:8], OTHER[:8])
    np.testing.assert_array_equal(per_row, [npl.mean_point_distance(c, a, b)
                                            for c, a, b in zip(clouds, POSES[:8], OTHER[:8])])
    twin = tpl.mean_point_distance(T(clouds), T(POSES[:8]), T(OTHER[:8]))
    np.testing.assert_allclose(twin.numpy(), per_row, rtol=0.0, atol=1e-12)

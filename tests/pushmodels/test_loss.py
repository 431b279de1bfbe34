"""The pose loss (3), mean over the cloud points, in metres."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from pushdata.shapes import get_shape
from pushmodels.loss import point_errors, pose_loss
from pushmodels.planar import relative_pose


@pytest.fixture(scope="module")
def cloud() -> torch.Tensor:
    return torch.tensor(get_shape("U").cloud_body, dtype=torch.float64)


def _poses(n: int, seed: int) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    poses = torch.rand(n, 3, generator=g, dtype=torch.float64) - 0.5
    poses[:, 2] *= 2 * math.pi
    return poses


def test_zero_for_identical_poses_with_finite_gradient(cloud: torch.Tensor) -> None:
    pose = _poses(8, 0).requires_grad_(True)
    loss = pose_loss(pose, pose.detach().clone(), cloud)
    assert loss.item() == 0.0
    loss.backward()
    assert torch.isfinite(pose.grad).all()


def test_invariant_to_theta_wrap(cloud: torch.Tensor) -> None:
    a, b = _poses(16, 1), _poses(16, 2)
    wrapped = a.clone()
    wrapped[:, 2] += 2 * math.pi
    torch.testing.assert_close(point_errors(wrapped, b, cloud), point_errors(a, b, cloud))
    assert point_errors(wrapped, a, cloud).max().item() < 1e-12


def test_matches_a_hand_computation() -> None:
    points = torch.tensor([[0.1, 0.0], [-0.1, 0.0], [0.0, 0.2]], dtype=torch.float64)
    zero = torch.zeros(1, 3, dtype=torch.float64)
    # pure translation by (3, 4) cm: every point moves 5 cm
    moved = torch.tensor([[0.03, 0.04, 0.0]], dtype=torch.float64)
    assert point_errors(moved, zero, points).item() == pytest.approx(0.05)
    # rotation by pi about the origin: each point moves twice its radius; mean of (0.2, 0.2, 0.4)
    turned = torch.tensor([[0.0, 0.0, math.pi]], dtype=torch.float64)
    assert point_errors(turned, zero, points).item() == pytest.approx((0.2 + 0.2 + 0.4) / 3)
    # a general pose against numpy, point by point
    a = torch.tensor([[0.01, -0.02, 0.3]], dtype=torch.float64)
    b = torch.tensor([[-0.005, 0.01, -0.1]], dtype=torch.float64)

    def world(pose: np.ndarray) -> np.ndarray:
        c, s = np.cos(pose[2]), np.sin(pose[2])
        return points.numpy() @ np.array([[c, -s], [s, c]]).T + pose[:2]

    expected = np.linalg.norm(world(a[0].numpy()) - world(b[0].numpy()), axis=1).mean()
    assert point_errors(a, b, points).item() == pytest.approx(expected, rel=1e-12)


def test_body_frame_loss_equals_world_frame_loss(cloud: torch.Tensor) -> None:
    """The trainer compares displacements in the frame of x_t; the loss is invariant to that change."""
    state, pred, true = _poses(20, 3), _poses(20, 4), _poses(20, 5)
    world = point_errors(pred, true, cloud)
    body = point_errors(relative_pose(state, pred), relative_pose(state, true), cloud)
    torch.testing.assert_close(body, world)


def test_is_a_mean_not_a_sum_over_points(cloud: torch.Tensor) -> None:
    a, b = _poses(4, 6), _poses(4, 7)
    doubled = torch.cat([cloud, cloud])
    torch.testing.assert_close(point_errors(a, b, doubled), point_errors(a, b, cloud))

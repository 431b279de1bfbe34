"""The network input (paper layout, theta as cos/sin), p^W, the action check, and the pose algebra."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from pushdata.errors import ActionError, ConfigError
from pushdata.planar import body_to_world
from pushdata.shapes import get_shape
from pushmodels.features import (
    check_actions,
    check_states,
    continuous_features,
    input_names,
    paper_input,
    perimeter_points_world,
    point_index,
)
from pushmodels.planar import compose, relative_pose


@pytest.fixture(scope="module")
def table() -> torch.Tensor:
    return torch.tensor(get_shape("U").perimeter_points_body, dtype=torch.float64)


def test_push_point_world_matches_a_hand_computation(table: torch.Tensor) -> None:
    state = torch.tensor([[0.5, -0.1, math.pi / 2]], dtype=torch.float64)
    p = torch.tensor([5])
    px, py = table[5].tolist()
    # R(pi/2) [px, py] = [-py, px]
    expected = [0.5 - py, -0.1 + px]
    np.testing.assert_allclose(perimeter_points_world(state, p, table)[0].numpy(), expected, atol=1e-12)
    # and pushdata's own body_to_world agrees for an arbitrary pose
    state = torch.tensor([[0.31, 0.07, -2.4]], dtype=torch.float64)
    expected = body_to_world(table[[17]].numpy(), state[0].numpy())[0]
    np.testing.assert_allclose(perimeter_points_world(state, torch.tensor([17]), table)[0].numpy(), expected)


def test_paper_input_layout(table: torch.Tensor) -> None:
    state = torch.tensor([[0.4, 0.2, 0.3]], dtype=torch.float64)
    action = torch.tensor([[7.0, -0.25, 0.04]], dtype=torch.float64)
    row = paper_input(state, action, table)[0]
    names = input_names(48)
    assert len(names) == row.shape[0] == 56
    values = dict(zip(names, row.tolist()))
    assert values["x"] == pytest.approx(0.4) and values["y"] == pytest.approx(0.2)
    assert values["cos_theta"] == pytest.approx(math.cos(0.3)) and values["sin_theta"] == pytest.approx(math.sin(0.3))
    assert values["l"] == pytest.approx(0.04) and values["phi"] == pytest.approx(-0.25)
    onehot = [values[f"b_{i}"] for i in range(48)]
    assert onehot[7] == 1.0 and sum(onehot) == 1.0
    push = body_to_world(table[[7]].numpy(), state[0].numpy())[0]
    assert [values["p_x_W"], values["p_y_W"]] == pytest.approx(push.tolist())
    features, p = continuous_features(state, action, table)
    assert features.shape == (1, 8) and p.tolist() == [7]


def test_point_index_rounds_and_wraps_around_the_closed_perimeter() -> None:
    action = torch.tensor([[3.4, 0, 0], [3.6, 0, 0], [47.0, 0, 0], [48.0, 0, 0], [-1.0, 0, 0]])
    assert point_index(action, 48).tolist() == [3, 4, 47, 0, 47]


def test_check_actions_accepts_valid_and_refuses_bad_rows() -> None:
    shape = get_shape("U")
    good = check_actions([[0, 0.1, 0.03], [47, -0.2, 0.05]], 48)
    assert good.shape == (2, 3) and good.dtype == np.float64
    assert check_actions(torch.tensor([3.0, 0.0, 0.02]), 48).shape == (1, 3)
    with pytest.raises(ActionError, match=r"p=2\.5 is not an integer"):
        check_actions([[1, 0, 0.02], [2.5, 0, 0.02]], 48)
    with pytest.raises(ActionError, match=r"p=48 is outside \[0, 47\]"):
        check_actions([[48, 0, 0.02]], 48)
    with pytest.raises(ActionError, match="outside"):
        check_actions([[-1, 0, 0.02]], 48)
    with pytest.raises(ActionError, match="not finite"):
        check_actions([[1, float("nan"), 0.02]], 48)
    with pytest.raises(ActionError, match=r"shape \(B, 3\)"):
        check_actions([[1, 0]], 48)
    unreachable = int(np.flatnonzero(~shape.reachable)[0])
    with pytest.raises(ActionError, match="not reachable"):
        check_actions([[unreachable, 0, 0.02]], 48, reachable=shape.reachable)
    with pytest.raises(ConfigError, match="not finite"):
        check_states([[0.0, float("inf"), 0.0]])


def test_compose_and_relative_pose_are_inverse() -> None:
    g = torch.Generator().manual_seed(0)
    state = torch.rand(50, 3, generator=g, dtype=torch.float64) * 2 - 1
    state[:, 2] *= math.pi
    delta = torch.rand(50, 3, generator=g, dtype=torch.float64) * 0.1 - 0.05
    delta[:, 2] *= 20
    nxt = compose(state, delta)
    assert (nxt[:, 2] > -math.pi).all() and (nxt[:, 2] <= math.pi).all()
    torch.testing.assert_close(relative_pose(state, nxt), delta)
    # a hand case: facing +y, moving 1 cm "forward" in the body frame moves +y in the world
    out = compose(torch.tensor([[0.0, 0.0, math.pi / 2]], dtype=torch.float64),
                  torch.tensor([[0.01, 0.0, 0.0]], dtype=torch.float64))
    np.testing.assert_allclose(out[0].numpy(), [0.0, 0.01, math.pi / 2], atol=1e-12)

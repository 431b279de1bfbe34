"""Planning with an invariant model's displacements tabulated over the action space."""

from __future__ import annotations

import math

import pytest
import torch

import pushmodels
from pushcontrol.action_space import push_action_space
from pushcontrol.costs import TaskCost
from pushcontrol.mppi import MPPI, MPPIConfig
from pushdata import ActionBounds, ConfigError, get_shape
from pushdata.tasks import get_task
from pushmodels.tabulated import TabulatedDisplacement


@pytest.fixture(scope="module")
def geo_u() -> pushmodels.DynamicsModel:
    return pushmodels.load_pretrained("geo-U")


def test_the_table_matches_the_network_to_a_hundredth_of_a_millimetre(geo_u) -> None:
    table = TabulatedDisplacement(geo_u)
    error = table.max_error(n=5000)
    assert error["mean_point_error_m"] < 5e-5 and error["max_point_error_m"] < 1e-3
    action = torch.tensor([[7.0, 0.3, 0.05], [30.0, -1.2, 0.09]])
    state = torch.tensor([[0.5, 0.1, 2.0], [0.4, -0.2, -1.0]])
    expected = geo_u(state, action)
    assert torch.allclose(table(state, action), expected, atol=2e-4)
    at_grid = torch.tensor([[5.0, table.phi_range[0], table.l_range[1]]])  # a grid node is exact
    assert torch.allclose(table.displacement(at_grid), geo_u.displacement(at_grid), atol=1e-6)


def test_only_invariant_models_are_tabulated() -> None:
    with pytest.raises(ConfigError, match="invariant"):
        TabulatedDisplacement(pushmodels.load_pretrained("deep-U"))
    with pytest.raises(ConfigError, match="n_phi"):
        TabulatedDisplacement(pushmodels.load_pretrained("geo-U"), n_phi=1)


def test_mppi_plans_the_same_first_push_with_the_table(geo_u) -> None:
    shape = get_shape("U")
    space = push_action_space(shape, ActionBounds(max_phi=math.pi / 3, max_push_length=0.1))
    task = get_task("forward")
    cost = TaskCost(task, shape)
    config = MPPIConfig(noise_sigma=(4.0, 0.3, 0.05), num_samples=400, horizon=4, lambda_=0.01, seed=3)
    state = torch.tensor(task.start, dtype=torch.float32)
    with torch.no_grad():
        exact = MPPI(geo_u, cost, space, config, terminal_cost=cost.terminal).command(state)
        table = TabulatedDisplacement(geo_u, max_phi=math.pi / 3)
        tabulated = MPPI(table, cost, space, config, terminal_cost=cost.terminal).command(state)
    assert int(exact[0]) == int(tabulated[0])
    assert abs(float(exact[1] - tabulated[1])) < 0.05 and abs(float(exact[2] - tabulated[2])) < 0.005

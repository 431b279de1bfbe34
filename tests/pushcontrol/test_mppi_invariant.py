"""MPPI's batched rollout for invariant models gives the sequential rollout's plans, with the real geo models."""

from __future__ import annotations

import math
from typing import Any

import pytest
import torch

import pushmodels
from pushcontrol import MPPI, MPPIConfig, TaskCost, get_task, push_action_space
from pushcontrol.mppi import compose_horizon
from pushdata import ActionBounds, ConfigError, get_shape
from pushmodels.planar import compose


def test_compose_horizon_equals_composing_step_by_step() -> None:
    g = torch.Generator().manual_seed(0)
    start = torch.rand(50, 3, generator=g, dtype=torch.float64) * 2 - 1
    start[:, 2] *= math.pi
    delta = (torch.rand(12, 50, 3, generator=g, dtype=torch.float64) * 2 - 1) * torch.tensor([0.05, 0.05, 1.5])
    state, expected = start, []
    for t in range(12):
        state = compose(state, delta[t])
        expected.append(state)
    poses = compose_horizon(start, delta)
    assert poses.shape == (12, 50, 3)
    torch.testing.assert_close(poses, torch.stack(expected), atol=1e-12, rtol=0)
    assert (poses[..., 2] > -math.pi).all() and (poses[..., 2] <= math.pi).all()


def _controller(model: Any, task_name: str, invariant: bool | None, seed: int) -> tuple[MPPI, torch.Tensor]:
    shape = get_shape("U")
    task = get_task(task_name)
    cost = TaskCost(task, shape)
    space = push_action_space(shape, ActionBounds(max_phi=math.pi / 3, max_push_length=0.1))
    config = MPPIConfig(noise_sigma=(4.0, 0.3, 0.05), num_samples=400, horizon=6, lambda_=0.01, seed=seed)
    return MPPI(model, cost, space, config, terminal_cost=cost.terminal, invariant=invariant), torch.tensor(task.start)


@pytest.mark.parametrize("name", ["U", "L", "M"])
def test_one_batched_call_composed_along_the_horizon_gives_the_sequential_trajectories(name: str) -> None:
    """What the fast path computes: the same (T, K, 3) poses as T calls of the model on its own outputs."""
    model = pushmodels.load_pretrained(f"geo-{name}")
    g = torch.Generator().manual_seed(1)
    k, t = 300, 10
    actions = torch.stack([torch.randint(0, model.n_points, (t, k), generator=g).float(),
                           (torch.rand(t, k, generator=g) * 2 - 1) * math.pi / 2, torch.rand(t, k, generator=g) * 0.1],
                          dim=-1)  # (T, K, 3)
    start = torch.tensor([[0.55, -0.1, 2.5]]).expand(k, 3)
    with torch.inference_mode():
        batched = compose_horizon(start, model.displacement(actions.reshape(t * k, 3)).reshape(t, k, 3))
        state, sequential = start, []
        for step in range(t):
            state = model(state, actions[step])
            sequential.append(state)
    torch.testing.assert_close(batched, torch.stack(sequential), atol=2e-6, rtol=0)


@pytest.mark.parametrize("task_name", ["forward", "obstacle"])
@pytest.mark.parametrize("seed", [0, 1])
def test_batched_and_sequential_rollouts_plan_the_same_pushes_for_geo(task_name: str, seed: int) -> None:
    model = pushmodels.load_pretrained("geo-U")
    fast, start = _controller(model, task_name, None, seed)
    slow, _ = _controller(model, task_name, False, seed)
    assert fast.invariant_rollout and not slow.invariant_rollout
    state_fast = state_slow = start.float()
    for step in range(5):  # a short closed loop on the model itself: the plans and the states they lead to agree
        action_fast, action_slow = fast.command(state_fast), slow.command(state_slow)
        if step == 0:  # the same samples from the same seed: the two rollouts' costs agree to float rounding
            assert torch.equal(fast.last_actions, slow.last_actions)  # type: ignore[arg-type]
            torch.testing.assert_close(fast.last_costs, slow.last_costs, atol=1e-5, rtol=1e-5)
        gap = (fast.last_actions - slow.last_actions).abs()  # type: ignore[operator]
        same = (gap <= 1e-4).all(dim=2).all(dim=1)
        # the samples are drawn from the same generator around nominals that differ in the last bits; a
        # categorical draw of p may flip there, so a rare sample differs
        assert same.float().mean() > 0.99
        costs_fast, costs_slow = fast.last_costs, slow.last_costs
        assert costs_fast is not None and costs_slow is not None
        torch.testing.assert_close(costs_fast[same], costs_slow[same], atol=1e-5, rtol=1e-3)
        torch.testing.assert_close(action_fast, action_slow, atol=1e-4, rtol=0)
        with torch.inference_mode():
            state_fast = model(state_fast[None], action_fast[None])[0]
            state_slow = model(state_slow[None], action_slow[None])[0]
    torch.testing.assert_close(state_fast, state_slow, atol=1e-4, rtol=0)


def test_the_batched_rollout_is_for_invariant_models_only() -> None:
    deep = pushmodels.load_pretrained("deep-U")
    controller, _ = _controller(deep, "forward", None, 0)
    assert not controller.invariant_rollout
    with pytest.raises(ConfigError, match="invariant"):
        _controller(deep, "forward", True, 0)
    with pytest.raises(ConfigError, match="invariant"):
        _controller(lambda s, a: s, "forward", True, 0)
    assert _controller(pushmodels.load_pretrained("geo-U"), "forward", True, 0)[0].invariant_rollout

"""MPPI on an analytic point robot with a discrete, circular heading: goals, integers, bounds, seeds."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from pushcontrol import DISCRETE_STRATEGIES, MPPI, ActionSpace, MPPIConfig
from pushcontrol.action_space import nearest_allowed
from pushcontrol.discrete import nearest_allowed_table
from pushdata.errors import ConfigError

N_DIRECTIONS = 8
MAX_SPEED = 0.1
DISALLOWED = (2,)  # heading 90 degrees may never be used
GOAL = torch.tensor([0.5, 0.3])


def step(state: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
    """Single integrator: move ``speed`` along heading ``2 pi d / 8``; state ``(K, 2)``, action ``(K, 2)``."""
    angle = 2.0 * math.pi * action[:, 0] / N_DIRECTIONS
    return state + action[:, 1:2] * torch.stack([torch.cos(angle), torch.sin(angle)], dim=1)


def goal_cost(state: torch.Tensor, action: torch.Tensor, t: int) -> torch.Tensor:
    return torch.linalg.vector_norm(state - GOAL, dim=1)


class RecordingDynamics:
    """Wraps :func:`step` and keeps every action batch it was given."""

    def __init__(self) -> None:
        self.actions: list[torch.Tensor] = []

    def __call__(self, state: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        self.actions.append(action.clone())
        return step(state, action)


def make_space() -> ActionSpace:
    allowed = tuple(d not in DISALLOWED for d in range(N_DIRECTIONS))
    return ActionSpace(low=(0, 0.0), high=(N_DIRECTIONS - 1, MAX_SPEED), discrete=(0,), circular=(0,),
                       allowed={0: allowed})


def make_config(strategy: str, **changes: object) -> MPPIConfig:
    options: dict[str, object] = dict(noise_sigma=(1.5, 0.04), num_samples=256, horizon=8, lambda_=0.02,
                                      discrete_strategy=strategy, seed=3)
    options.update(changes)
    return MPPIConfig(**options)  # type: ignore[arg-type]


def run(controller: MPPI, start: torch.Tensor, steps: int) -> tuple[torch.Tensor, list[float], list[torch.Tensor]]:
    state, distances, actions = start.clone(), [], []
    for _ in range(steps):
        action = controller.command(state)
        actions.append(action)
        state = step(state[None], action[None])[0]
        distances.append(float(torch.linalg.vector_norm(state - GOAL)))
    return state, distances, actions


@pytest.mark.parametrize("strategy", DISCRETE_STRATEGIES)
def test_reaches_the_goal_and_drives_the_cost_down(strategy: str) -> None:
    controller = MPPI(step, goal_cost, make_space(), make_config(strategy))
    start = torch.zeros(2)
    _, distances, _ = run(controller, start, steps=20)
    # 0.58 m away at 0.1 m per step: at least 6 steps; allow about twice that.
    assert min(distances[:14]) < 0.05, distances
    assert distances[-1] < 0.05
    assert distances[5] < 0.5 * float(torch.linalg.vector_norm(GOAL))


@pytest.mark.parametrize("strategy", DISCRETE_STRATEGIES)
def test_dynamics_only_ever_sees_allowed_integers_inside_the_bounds(strategy: str) -> None:
    space = make_space()
    dynamics = RecordingDynamics()
    # A huge sigma pushes the Gaussian far outside the bounds, so rounding and clipping are exercised.
    controller = MPPI(dynamics, goal_cost, space, make_config(strategy, noise_sigma=(20.0, 1.0)))
    _, _, returned = run(controller, torch.zeros(2), steps=4)
    seen = torch.cat(dynamics.actions)
    assert len(seen) == 4 * 8 * 256
    p = seen[:, 0]
    assert torch.equal(p, torch.round(p)), "a fractional index reached the dynamics"
    assert p.min() >= 0 and p.max() <= N_DIRECTIONS - 1
    assert not torch.isin(p, torch.tensor(DISALLOWED, dtype=p.dtype)).any()
    assert seen[:, 1].min() >= 0.0 and seen[:, 1].max() <= MAX_SPEED
    assert len(torch.unique(p)) == N_DIRECTIONS - len(DISALLOWED)  # and it does explore every allowed value
    for action in returned:
        assert space.contains(action.numpy())
        exact = space.clip(action.numpy())  # float64, inside the float64 bounds
        assert exact.dtype == np.float64 and space.contains(exact)
        np.testing.assert_allclose(exact, action.numpy(), atol=1e-6)
    assert space.contains(controller.nominal.numpy())


@pytest.mark.parametrize("strategy", DISCRETE_STRATEGIES)
def test_same_seed_same_actions_and_reset_reseeds(strategy: str) -> None:
    first = MPPI(step, goal_cost, make_space(), make_config(strategy, seed=11))
    second = MPPI(step, goal_cost, make_space(), make_config(strategy, seed=11))
    other = MPPI(step, goal_cost, make_space(), make_config(strategy, seed=12))
    a = torch.stack(run(first, torch.zeros(2), 3)[2])
    b = torch.stack(run(second, torch.zeros(2), 3)[2])
    c = torch.stack(run(other, torch.zeros(2), 3)[2])
    assert torch.equal(a, b)
    assert not torch.equal(first.last_costs, other.last_costs)
    assert not torch.equal(a, c) or not torch.equal(first.last_actions, other.last_actions)
    first.reset(seed=11)
    assert torch.equal(torch.stack(run(first, torch.zeros(2), 3)[2]), a)


def test_the_global_rng_is_never_touched() -> None:
    torch.manual_seed(0)
    before = torch.get_rng_state()
    run(MPPI(step, goal_cost, make_space(), make_config("categorical")), torch.zeros(2), 2)
    run(MPPI(step, goal_cost, make_space(), make_config("round")), torch.zeros(2), 2)
    assert torch.equal(before, torch.get_rng_state())


def test_softmin_weights_favour_the_lowest_cost() -> None:
    controller = MPPI(step, goal_cost, make_space(), make_config("round"))
    controller.command(torch.zeros(2))
    costs, weights = controller.last_costs, controller.last_weights
    assert weights is not None and costs is not None
    assert int(weights.argmax()) == int(costs.argmin())
    assert math.isclose(float(weights.sum()), 1.0, rel_tol=1e-5)
    assert 1.0 <= controller.effective_sample_size() <= 256


def test_terminal_cost_is_used() -> None:
    """With only a terminal cost pulling towards the goal, the plan still heads there."""
    zero = lambda x, u, t: torch.zeros(x.shape[0])  # noqa: E731
    terminal = lambda x: 10.0 * torch.linalg.vector_norm(x - GOAL, dim=1)  # noqa: E731
    controller = MPPI(step, zero, make_space(), make_config("categorical"), terminal_cost=terminal)
    state, _, _ = run(controller, torch.zeros(2), 8)
    assert float(torch.linalg.vector_norm(state - GOAL)) < 0.2


def test_categorical_distribution_keeps_a_floor_and_never_gives_mass_to_disallowed_values() -> None:
    controller = MPPI(step, goal_cost, make_space(), make_config("categorical", categorical_floor=0.1))
    run(controller, torch.zeros(2), 3)
    probs = controller._strategy.probabilities[0]  # (T, n)
    assert torch.allclose(probs.sum(1), torch.ones(8))
    assert torch.all(probs[:, list(DISALLOWED)] == 0)
    allowed = [d for d in range(N_DIRECTIONS) if d not in DISALLOWED]
    assert torch.all(probs[:, allowed] >= 0.1 / len(allowed) - 1e-7)


def test_continuous_only_space_works() -> None:
    space = ActionSpace(low=(-0.1, -0.1), high=(0.1, 0.1))
    controller = MPPI(lambda x, u: x + u, goal_cost, space, MPPIConfig(noise_sigma=(0.05, 0.05), num_samples=128,
                                                                        horizon=6, lambda_=0.01))
    state = torch.zeros(2)
    for _ in range(10):
        state = state + controller.command(state)
    assert float(torch.linalg.vector_norm(state - GOAL)) < 0.05


def test_nearest_allowed_table_wraps_for_circular_dimensions() -> None:
    mask = np.array([False, True, True, False, False, False, False, False])
    np.testing.assert_array_equal(nearest_allowed_table(mask, circular=False), [1, 1, 2, 2, 2, 2, 2, 2])
    np.testing.assert_array_equal(nearest_allowed_table(mask, circular=True), [1, 1, 2, 2, 2, 2, 1, 1])


def test_nearest_allowed_is_one_rule_for_any_batch_of_offsets() -> None:
    mask = np.array([True, False, False, True, False, False])
    assert nearest_allowed(4, mask, circular=False) == 3
    assert nearest_allowed(5, mask, circular=True) == 0  # around the circle: 5 neighbours 0
    assert nearest_allowed(np.array([[1, 2], [4, 5]]), mask, circular=False).tolist() == [[0, 3], [3, 3]]
    # offset 2 is as far from 1 as from 3: the tie goes to the lower one
    assert nearest_allowed(np.arange(6), np.array([False, True, False, True, False, False]), False).tolist() == [
        1, 1, 1, 3, 3, 3]


def test_clip_gives_float64_actions_on_allowed_integers() -> None:
    space = make_space()  # headings 0..7, heading 2 disallowed, circular
    clipped = space.clip(np.array([[7.6, 0.2], [2.2, -1.0], [1.5, np.float32(0.1)]], dtype=np.float32))
    assert clipped.dtype == np.float64
    # 7.6 is clipped to 7; 2.2 rounds to the disallowed 2 whose nearest allowed values are 1 and 3 (ties go
    # low); 1.5 rounds (half to even) to 2 as well.
    np.testing.assert_array_equal(clipped[:, 0], [7.0, 1.0, 1.0])
    np.testing.assert_array_equal(clipped[:, 1], [0.1, 0.0, 0.1])
    assert space.contains(clipped)


def test_without_the_nominal_sample_it_still_reaches_the_goal() -> None:
    controller = MPPI(step, goal_cost, make_space(), make_config("categorical", include_nominal=False))
    _, distances, _ = run(controller, torch.zeros(2), steps=20)
    assert distances[-1] < 0.05


def test_config_validation_and_round_trip() -> None:
    config = make_config("categorical", init=(0, 0.05))
    assert MPPIConfig.from_dict(config.to_dict()) == config
    with pytest.raises(ConfigError, match="discrete_strategy"):
        make_config("average")
    with pytest.raises(ConfigError, match="lambda_"):
        make_config("round", lambda_=0.0)
    with pytest.raises(ConfigError, match="unknown [A-Za-z]*Config keys"):
        MPPIConfig.from_dict({**config.to_dict(), "temperature": 1.0})
    with pytest.raises(ConfigError, match="noise_sigma has 3 entries"):
        MPPI(step, goal_cost, make_space(), make_config("round", noise_sigma=(1.0, 1.0, 1.0)))
    with pytest.raises(ConfigError, match="integer bounds"):
        ActionSpace(low=(0.5,), high=(3,), discrete=(0,))
    with pytest.raises(ConfigError, match="allows no value"):
        ActionSpace(low=(0,), high=(3,), discrete=(0,), allowed={0: (False,) * 4})
    space = make_space()
    assert ActionSpace.from_dict(space.to_dict()) == space


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")
@pytest.mark.parametrize("strategy", DISCRETE_STRATEGIES)
def test_runs_on_the_gpu(strategy: str) -> None:
    goal = GOAL.cuda()
    controller = MPPI(step, lambda x, u, t: torch.linalg.vector_norm(x - goal, dim=1), make_space(),
                      make_config(strategy, device="cuda"))
    state = torch.zeros(2, device="cuda")
    for _ in range(12):
        action = controller.command(state)
        assert action.device.type == "cuda"
        state = step(state[None], action[None])[0]
    assert float(torch.linalg.vector_norm(state - goal)) < 0.1


@pytest.mark.parametrize("strategy", ["round", "categorical"])
def test_weights_are_exactly_the_softmin_of_the_costs(strategy: str) -> None:
    config = make_config(strategy)
    controller = MPPI(step, goal_cost, make_space(), config)
    controller.command(torch.zeros(2))
    costs, weights = controller.last_costs, controller.last_weights
    assert costs is not None and weights is not None
    expected = torch.softmax(-(costs - costs.min()) / config.lambda_, dim=0)
    torch.testing.assert_close(weights, expected)


def test_categorical_returns_phi_l_averaged_over_the_samples_of_the_chosen_point() -> None:
    controller = MPPI(step, goal_cost, make_space(), make_config("categorical", include_nominal=False))
    action = controller.command(torch.zeros(2))
    samples, weights = controller.last_actions, controller.last_weights
    assert samples is not None and weights is not None
    chosen = samples[:, 0, 0] == action[0]
    assert chosen.any() and not chosen.all()  # a real conditional mean, not the plain one
    conditional = (weights[chosen] * samples[chosen, 0, 1]).sum() / weights[chosen].sum()
    torch.testing.assert_close(action[1], conditional.to(action.dtype), rtol=1e-5, atol=1e-6)

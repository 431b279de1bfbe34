"""Any policy plugs into the closed loop: run_episode on PushEnv with the task's wrappers (real PyBullet)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pushcontrol import Policy, closed_loop_env, get_task, run_episode
from pushdata import get_shape
from pushdata.sim import PushSim
from pushdata.sim.env import PushEnv


class CentredPush:
    """A user's script: always push the bottom edge's middle point straight in (the object moves along +y)."""

    def __init__(self, shape) -> None:  # type: ignore[no-untyped-def]
        normals, points = shape.perimeter_normals_body, shape.perimeter_points_body
        bottom = [i for i in shape.reachable_indices if normals[i][1] < -0.99]
        self.p = int(min(bottom, key=lambda i: abs(points[i][0])))
        self.seen: list[str] = []

    def act(self, observation: np.ndarray, info: dict) -> dict:  # type: ignore[type-arg]
        self.seen.append(info["outcome"])
        return {"p": self.p, "push": np.array([0.0, 0.1])}


class Unreachable:
    def act(self, observation: np.ndarray, info: dict) -> list[float]:  # type: ignore[type-arg]
        return [float(np.flatnonzero(info["action_mask"] == 0)[0]), 0.0, 0.05]


@pytest.fixture(scope="module")
def sim_u() -> PushSim:
    with PushSim(get_shape("U")) as sim:
        yield sim


def test_a_scripted_policy_reaches_the_forward_goal(sim_u: PushSim) -> None:
    task = get_task("forward")
    policy = CentredPush(sim_u.shape)
    assert isinstance(policy, Policy)
    result = run_episode(closed_loop_env(PushEnv(task=task, sim=sim_u)), policy, seed=0)
    assert result.success and result.reason == "success" and 3 <= result.steps <= 4  # 0.30 m in 0.1 m pushes
    assert policy.seen[0] == "start" and set(policy.seen[1:]) == {"pushed"}
    assert result.states.shape == (result.steps + 1, 3) and result.actions[0].tolist() == [policy.p, 0.0, 0.1]
    assert result.final_error.distance <= task.tolerance and result.refused == 0


def test_refused_pushes_use_up_the_budget() -> None:
    task = dataclasses.replace(get_task("forward"), max_steps=3)
    with PushEnv("L", task) as env:
        result = run_episode(closed_loop_env(env), Unreachable(), seed=0)
    assert result.reason == "budget" and result.steps == result.refused == 3 and not result.success
    np.testing.assert_array_equal(result.states, np.repeat(np.array([task.start]), 4, axis=0))

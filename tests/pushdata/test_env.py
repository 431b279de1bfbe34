"""PushEnv, the simulator as a Gymnasium environment, in the real PyBullet simulator."""

from __future__ import annotations

import subprocess
import sys
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import pushdata
from pushdata.errors import ActionError, ConfigError
from pushdata.sim import PushSim
from pushdata.sim.env import LOSSES, OUTCOMES, REFUSALS, PushEnv
from pushdata.tasks import Task, get_task


@pytest.fixture(scope="module")
def env() -> PushEnv:
    made = gymnasium.make("pushctl/Push-v0", shape="L", task="forward", render_mode="rgb_array")
    yield made
    made.close()


def _plain(value: object) -> bool:
    if isinstance(value, np.ndarray):
        return value.size <= 4096 and value.dtype.kind in "biuf"
    return isinstance(value, (bool, int, float, str))


def test_check_env_passes() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Gymnasium advises normalised Box spaces; ours are in physical units
        with PushEnv("L", "forward", render_mode="rgb_array") as direct:
            check_env(direct)  # spaces, seeding, step determinism, fresh data, rgb_array rendering
        made = gymnasium.make("pushctl/Push-v0", shape="L", task="forward")
        check_env(made.unwrapped, skip_render_check=True)  # its spec would also open the GUI ("human")
        made.close()


def test_registration_is_cheap_and_make_builds_the_task(env: gymnasium.Env) -> None:
    code = ("import sys, gymnasium, pushdata; assert 'pushctl/Push-v0' in gymnasium.registry; "
            "assert 'pybullet' not in sys.modules and 'torch' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)
    assert pushdata.ENV_ID == "pushctl/Push-v0"
    unwrapped = env.unwrapped
    assert isinstance(unwrapped, PushEnv) and unwrapped.shape.name == "L" and unwrapped.task == get_task("forward")
    assert env.action_space["p"].n == len(unwrapped.shape.perimeter_points_body)
    assert env.observation_space.shape == (6,)


def test_random_actions_never_raise_and_info_is_plain(env: gymnasium.Env) -> None:
    env.action_space.seed(1)
    observation, info = env.reset(seed=1)
    outcomes = []
    for _ in range(50):
        action = env.action_space.sample()
        observation, reward, terminated, truncated, info = env.step(action)
        assert observation in env.observation_space and np.isfinite(reward)
        assert all(_plain(v) for v in info.values()), info
        assert info["outcome"] in OUTCOMES and info["action_mask"].dtype == np.int8
        assert reward == pytest.approx(-info["distance"] - (0.1 if info["outcome"] in REFUSALS else 0.0)) \
            or info["outcome"] in LOSSES
        outcomes.append(info["outcome"])
        if info["refused"]:
            assert not terminated
        if terminated or truncated:
            observation, info = env.reset()
    assert "pushed" in outcomes and set(outcomes) & set(REFUSALS)  # both kinds happen in 50 random pushes


def test_an_unreachable_point_is_refused_and_the_state_stays(env: gymnasium.Env) -> None:
    _, info = env.reset(seed=0)
    p = int(np.flatnonzero(info["action_mask"] == 0)[0])  # the L has a point in its inner corner
    observation, reward, terminated, _, after = env.step({"p": p, "push": np.array([0.0, 0.05])})
    assert after["outcome"] == after["refused"] == "unreachable" and not terminated
    np.testing.assert_array_equal(after["state"], info["state"])
    assert reward == pytest.approx(-info["distance"] - 0.1)
    with pytest.raises(ActionError, match="integer in 0..47"):
        env.step([48, 0.0, 0.05])
    with pytest.raises(ActionError):
        env.step({"p": 3})


def test_same_seed_same_trajectory() -> None:
    def trajectory(seed: int) -> list[np.ndarray]:
        with PushEnv("U", "forward", start_noise=(0.01, 0.1)) as noisy:
            noisy.action_space.seed(seed)
            observation, _ = noisy.reset(seed=seed)
            states = [observation]
            for _ in range(3):
                states.append(noisy.step(noisy.action_space.sample())[0])
        return states

    first, again, other = trajectory(7), trajectory(7), trajectory(8)
    np.testing.assert_array_equal(np.array(first), np.array(again))
    assert not np.array_equal(first[0], other[0])  # the start noise comes from the seeded np_random


def test_time_limit_truncates_at_the_task_budget() -> None:
    short = Task("short", start=(0.55, -0.15, 0.0), goal=(0.55, 0.15, 0.0), max_steps=3)
    made = gymnasium.make("pushctl/Push-v0", shape="U", task=short)
    made.reset(seed=0)
    ends = [made.step({"p": 0, "push": np.array([0.0, 0.0])})[2:4] for _ in range(3)]  # l = 0: nothing moves
    assert ends == [(False, False), (False, False), (False, True)]
    made.close()


def test_rgb_array_render_and_obstacles_and_the_cloud() -> None:
    with PushSim(pushdata.get_shape("U")) as sim:
        env = PushEnv(task="obstacle", sim=sim, render_mode="rgb_array", observe_cloud=True)
        observation, info = env.reset(seed=0)
        image = env.render()
        assert isinstance(image, np.ndarray) and image.shape == (360, 480, 3) and image.dtype == np.uint8
        assert image.std() > 5  # not a blank frame
        assert len(sim.obstacles) == 1 and sim.obstacles[0].box == env.task.obstacles[0]
        n = len(sim.shape.cloud_body)
        assert observation.shape == (6 + 2 * n,) and observation in env.observation_space
        np.testing.assert_allclose(observation[6:].reshape(n, 2), sim.observe_cloud(info["state"]))
        env.close()
        assert sim.get_state().shape == (3,)  # a borrowed simulator stays open
        virtual = PushEnv(task="obstacle", sim=sim, physical_obstacles=False)
        virtual.reset()
        assert sim.obstacles == ()
    with pytest.raises(ConfigError, match="not the simulator's shape"), PushSim(pushdata.get_shape("U")) as sim:
        PushEnv("L", sim=sim)


def test_flat_actions_for_single_box_agents() -> None:
    from pushdata.sim.wrappers import FlatPushAction

    env = FlatPushAction(gymnasium.make("pushctl/Push-v0", shape="L", task="forward"))
    shape = env.unwrapped.shape
    assert env.action_space.shape == (3,) and env.action_space.dtype == np.float32
    np.testing.assert_array_equal(env.action([-1.0, -1.0, -1.0]), [shape.reachable_indices[0], -np.pi / 2, 0.0])
    np.testing.assert_array_equal(env.action([1.0, 1.0, 1.0]), [shape.reachable_indices[-1], np.pi / 2, 0.1])
    env.action_space.seed(0)
    env.reset(seed=0)
    for _ in range(5):
        info = env.step(env.action_space.sample())[4]
        assert info["outcome"] != "unreachable"
    env.close()

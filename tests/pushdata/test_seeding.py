"""The start pose and the actions of a trajectory come from independent random streams."""

from __future__ import annotations

import numpy as np

from pushdata.collect.trajectory import action_generator, trajectory_seed


def test_start_pose_and_first_action_are_uncorrelated() -> None:
    poses, actions = [], []
    for index in range(400):
        poses.append(np.random.default_rng(trajectory_seed(0, index)).uniform(size=3))  # what reset draws
        actions.append(action_generator(0, index).uniform(size=3))  # what the first action draws
    corr = np.corrcoef(np.array(poses).T, np.array(actions).T)[:3, 3:]
    assert np.abs(corr).max() < 0.2


def test_streams_depend_on_seed_and_index() -> None:
    assert trajectory_seed(0, 1) != trajectory_seed(0, 2) != trajectory_seed(1, 1)
    assert action_generator(0, 1).random() == action_generator(0, 1).random()
    assert action_generator(0, 1).random() != action_generator(0, 2).random()

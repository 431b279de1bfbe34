"""Open-loop rollouts of held-out trajectories, and their figure (predicted against simulated poses)."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure

import pushmodels
from pushdata.errors import ConfigError
from pushmodels.evaluate import rollouts
from pushmodels.rollout_plot import plot_rollouts


def test_rollouts_start_at_the_simulated_pose_and_follow_the_recorded_pushes() -> None:
    checkpoint = pushmodels.resolve_checkpoint("deep-U")
    found = rollouts(checkpoint, count=3)
    assert [r.trajectory for r in found] == sorted(checkpoint.validation_trajectories)[:3]  # held out only
    for rollout in found:
        n = len(rollout.actions)
        assert rollout.simulated.shape == rollout.predicted.shape == (n + 1, 3) and n >= 1
        np.testing.assert_array_equal(rollout.predicted[0], rollout.simulated[0])
        one = checkpoint.model.predict(rollout.simulated[:1], rollout.actions[:1])[0]
        np.testing.assert_allclose(rollout.predicted[1], one)
        assert rollout.point_error_mm.shape == (n,) and (rollout.point_error_mm >= 0).all()
    with pytest.raises(ConfigError, match="positive number"):
        rollouts(checkpoint, count=0)


def test_plot_rollouts_draws_one_panel_per_trajectory_into_a_given_figure() -> None:
    checkpoint = pushmodels.resolve_checkpoint("baseline-L")
    found = rollouts(checkpoint, count=2)
    own = Figure()
    assert plot_rollouts(found, checkpoint.shape, fig=own) is own
    visible = [ax for ax in own.axes if ax.get_visible()]
    assert len(visible) == 2 and visible[0].get_title().startswith(f"trajectory {found[0].trajectory}:")
    assert isinstance(plot_rollouts(found[:1], checkpoint.shape), Figure)

"""Gymnasium wrappers of :class:`pushdata.sim.env.PushEnv` that the closed loop adds: the task's collision rule.

:class:`ObstacleContact` tests the measured footprint against the task's boxes after every push, exactly
(the separating-axis penetration of :meth:`pushcontrol.costs.TaskCost.penetration`, boxes grown by
:data:`CONTACT_TOLERANCE`): a footprint touching a box is a collision, which fails the task. The simulator's
physical boxes stop the object at their faces, so the object may touch them without passing through;
without physical boxes (``PushEnv(physical_obstacles=False)``) only this test sees them.
:func:`closed_loop_env` stacks what :func:`pushcontrol.run.run_task` runs against.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
import torch

from pushcontrol.costs import CostWeights, TaskCost
from pushdata.sim.env import PushEnv

__all__ = ["CONTACT_TOLERANCE", "ObstacleContact", "closed_loop_env"]

CONTACT_TOLERANCE = 1e-3
"""A measured footprint closer than this (m) to an obstacle touches it: a collision."""


class ObstacleContact(gymnasium.Wrapper[np.ndarray, Any, np.ndarray, Any]):
    """Adds ``info["collision"]`` (the footprint touches a task box) and, with ``stop``, ends the episode there.

    A stopping collision sets ``terminated``, ``info["outcome"] = "collision"`` and ``info["is_success"] =
    False`` (touching the obstacle fails the task, even at the goal). Steps that lost the object are not
    tested. The reward is left as it is.

    Args:
        env: a :class:`~pushdata.sim.env.PushEnv`, possibly wrapped.
        stop: end the episode at a collision (else only count it in ``info``).
        tolerance: distance (m) within which a footprint touches a box.
    """

    def __init__(self, env: gymnasium.Env[np.ndarray, Any], *, stop: bool = True,
                 tolerance: float = CONTACT_TOLERANCE) -> None:
        super().__init__(env)
        base = env.unwrapped
        if not isinstance(base, PushEnv):
            raise TypeError(f"ObstacleContact wraps a PushEnv, got {type(base).__name__}.")
        self.stop = bool(stop)
        self._exact = (TaskCost(base.task, base.shape, CostWeights(obstacle_margin=tolerance), dtype=torch.float64)
                       if base.task.obstacles else None)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        observation, info = self.env.reset(seed=seed, options=options)
        info["collision"] = False
        return observation, info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        observation, reward, terminated, truncated, info = self.env.step(action)
        collided = (self._exact is not None and not info["failure"]
                    and float(self._exact.penetration(torch.as_tensor(info["state"])[None])) > 0)
        info["collision"] = bool(collided)
        if collided and self.stop:
            terminated = True
            info.update(outcome="collision", is_success=False)
        return observation, float(reward), bool(terminated), bool(truncated), info


def closed_loop_env(env: PushEnv, *, stop_on_collision: bool = True) -> gymnasium.Env[np.ndarray, Any]:
    """``env`` with the task's collision rule (:class:`ObstacleContact`) and its step budget (``TimeLimit``)."""
    contact = ObstacleContact(env, stop=stop_on_collision)
    return gymnasium.wrappers.TimeLimit(contact, max_episode_steps=env.task.max_steps)

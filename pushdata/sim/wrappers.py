"""Wrappers of :class:`~pushdata.sim.env.PushEnv` for agents that need another action space.

:class:`FlatPushAction` turns the ``Dict`` action into one normalised ``Box(-1, 1, (3,))``, the form that
stable-baselines3's PPO, SAC, TD3 and most continuous-control code take::

    env = FlatPushAction(gymnasium.make("pushctl/Push-v0", shape="L", task="forward"))
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from pushdata.sim.env import PushEnv

__all__ = ["FlatPushAction"]


class FlatPushAction(gymnasium.ActionWrapper[np.ndarray, np.ndarray, Any]):
    """Actions ``a = [a_p, a_phi, a_l]`` in ``[-1, 1]^3`` (float32), mapped to the push ``[p, phi, l]``.

    ``a_p`` picks a *reachable* point: ``[-1, 1]`` is cut into ``R`` equal bins, one per reachable index in
    perimeter order (so no flat action is refused as unreachable); ``phi = a_phi * max_phi``;
    ``l = min_l + (a_l + 1) / 2 * (max_l - min_l)``. Values outside ``[-1, 1]`` are clipped first.
    """

    def __init__(self, env: gymnasium.Env[np.ndarray, Any]) -> None:
        super().__init__(env)
        base = env.unwrapped
        if not isinstance(base, PushEnv):
            raise TypeError(f"FlatPushAction wraps a PushEnv, got {type(base).__name__}.")
        self._reachable = np.asarray(base.shape.reachable_indices, dtype=np.int64)
        bounds = base.sim.action_bounds
        self._max_phi, self._min_l, self._max_l = bounds.max_phi, bounds.min_push_length, bounds.max_push_length
        self.action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)

    def action(self, action: np.ndarray) -> np.ndarray:
        """The push ``[p, phi, l]`` (float64) for the flat action ``a``."""
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(3), -1.0, 1.0)
        count = len(self._reachable)
        p = self._reachable[min(count - 1, int((a[0] + 1.0) / 2.0 * count))]
        length = self._min_l + (a[2] + 1.0) / 2.0 * (self._max_l - self._min_l)
        return np.array([float(p), a[1] * self._max_phi, min(self._max_l, max(self._min_l, length))])

"""Who chooses the pushes in the closed loop: the :class:`Policy` protocol and MPPI as one (:class:`MPPIPolicy`).

A policy maps what :class:`pushdata.sim.env.PushEnv` returns to the next push::

    action = policy.act(observation, info)     # observation (6,) [x, y, theta, goal...], info as the env's

:func:`pushcontrol.run.run_episode` runs any policy against the environment and records a
:class:`~pushcontrol.run.RunResult`, so a user's script or a learned agent goes where MPPI is. A
stable-baselines3 agent, for example (its action space must then be one SB3 supports)::

    class AgentPolicy:
        def __init__(self, agent): self.agent = agent
        def act(self, observation, info): return self.agent.predict(observation, deterministic=True)[0]
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

import numpy as np
import torch

from pushcontrol.action_space import push_action_space
from pushcontrol.costs import CostWeights, TaskCost
from pushcontrol.mppi import MPPI, MPPIConfig
from pushcontrol.navigation import PlannerCost
from pushdata.shapes import Shape
from pushdata.sim.config import ActionBounds
from pushdata.sim.scene import Workspace
from pushdata.tasks import Task

__all__ = ["Policy", "MPPIPolicy", "RefusalPenalty"]


@runtime_checkable
class Policy(Protocol):
    """Anything with ``act(observation, info) -> action``, called once per step of an episode.

    ``observation`` and ``info`` are what :class:`~pushdata.sim.env.PushEnv` returned last (``reset`` first,
    then ``step``); ``info["refused"]`` says whether the previous push was refused, ``info["action_mask"]``
    which points are reachable. The action is anything ``PushEnv.step`` takes: ``{"p": int, "push": [phi,
    l]}`` or ``[p, phi, l]``. Make a new policy (or reset your own state) for every episode.
    """

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> Any:
        """The next push for this observation."""
        ...


class RefusalPenalty:
    """A planner cost: the task cost plus ``penalty`` for first actions at push points refused from the current pose.

    Refusals are geometric (the arm cannot reach, the rod would start inside the object or hit a box): from
    the same pose the same point would most likely be refused again. An ``approach_collision`` (the rod at its
    stand-off point overlaps the object) depends on the shape, ``p`` and ``phi`` alone, not on the pose, and
    in practice on ``p`` (points beside a notch collide at almost any ``phi``): such a point stays penalised
    for the whole episode (:meth:`add_for_episode`).
    """

    def __init__(self, cost: TaskCost | PlannerCost, penalty: float) -> None:
        self._cost, self._penalty = cost, float(penalty)
        self._refused: torch.Tensor | None = None
        self._fixed: torch.Tensor | None = None  # points of approach collisions

    def add(self, point: int) -> None:
        """Penalise perimeter point ``point`` as a first action from now on."""
        point_tensor = torch.tensor([float(point)], dtype=self._cost.dtype, device=self._cost.device)
        self._refused = point_tensor if self._refused is None else torch.cat([self._refused, point_tensor])

    def add_for_episode(self, point: int) -> None:
        """Penalise perimeter point ``point`` as a first action for the rest of the episode."""
        row = torch.tensor([float(point)], dtype=self._cost.dtype, device=self._cost.device)
        self._fixed = row if self._fixed is None else torch.cat([self._fixed, row])

    def clear(self) -> None:
        """Forget the points refused from the last pose (the object moved)."""
        self._refused = None

    def __call__(self, state: torch.Tensor, action: torch.Tensor, t: int) -> torch.Tensor:
        """Running cost ``(K,)`` of ``state`` ``(K, 3)`` and ``action`` ``(K, 3)`` at horizon step ``t``."""
        total = self._cost(state, action, t)
        if t == 0 and self._refused is not None:
            total = total + self._penalty * torch.isin(action[:, 0], self._refused).to(total.dtype)
        if t == 0 and self._fixed is not None:
            total = total + self._penalty * torch.isin(action[:, 0], self._fixed).to(total.dtype)
        return total


class MPPIPolicy:
    """MPPI over a dynamics model and the task cost, as a :class:`Policy` for :class:`~pushdata.sim.env.PushEnv`.

    Plans from the measured pose ``observation[:3]`` and returns the first action ``[p, phi, l]`` (float64,
    ``p`` a reachable index, inside ``bounds``). After a refused push (``info["refused"]``) it penalises that
    point as a first action (:class:`RefusalPenalty`) until the object moves, and resets its plan so that the
    next one explores afresh; a push that moved nothing (``info["null_push"]``, from
    :class:`~pushcontrol.navigation.NullPushes`) is treated the same way.

    Args:
        model: dynamics ``(state (K, 3), action (K, 3)) -> next_state (K, 3)`` on ``mppi.device``.
        task: the task (goal, obstacles) the cost is built from.
        shape: the pushed shape.
        mppi: controller settings (seeded by ``mppi.seed``).
        weights: cost weights.
        bounds: the actions the planner may choose (at most the simulator's).
        workspace: the region the cost keeps the object's centre in.
        refusal_penalty: cost added to a first action at a refused point (metres of goal distance).
        cost: the planner's cost (:class:`~pushcontrol.navigation.PlannerCost`: the task cost with the
            obstacle field's detour and the short-push penalty); ``None``: the task cost alone.
    """

    def __init__(self, model: Callable[[torch.Tensor, torch.Tensor], torch.Tensor], task: Task, shape: Shape, *,
                 mppi: MPPIConfig, weights: CostWeights, bounds: ActionBounds, workspace: Workspace,
                 refusal_penalty: float, cost: PlannerCost | None = None) -> None:
        self.space = push_action_space(shape, bounds)
        dtype = torch.float64 if mppi.dtype == "float64" else torch.float32
        planner_cost: TaskCost | PlannerCost = cost if cost is not None else TaskCost(
            task, shape, weights, device=mppi.device, dtype=dtype, workspace=workspace)
        self._refusals = RefusalPenalty(planner_cost, refusal_penalty)
        self.controller = MPPI(model, self._refusals, self.space, mppi, terminal_cost=planner_cost.terminal)
        self._last: np.ndarray | None = None

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """The first action of the plan from the pose ``observation[:3]``."""
        if self._last is not None:
            if info.get("refused") or info.get("null_push"):
                self._refusals.add(int(self._last[0]))
                if info.get("refused") == "approach_collision":
                    self._refusals.add_for_episode(int(self._last[0]))
                self.controller.reset()
            else:
                self._refusals.clear()
        state = torch.as_tensor(np.array(observation[:3], dtype=float))
        self._last = self.space.clip(self.controller.command(state).cpu().numpy())
        return self._last

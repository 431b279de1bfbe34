"""Seeded collection of random pushing trajectories, on one or several local worker processes.

Trajectory ``i`` of a build with seed ``s`` draws its start pose from ``SeedSequence([s, i])`` and its
actions from the independent stream ``SeedSequence([s, i, 1])``, and every push depends only on (state,
action), so the data does not depend on how trajectories are split across workers.

Actions are sampled uniformly: ``p`` over the reachable perimeter points, ``phi`` over
``[-max_phi, max_phi]`` and ``l`` over ``[min_push_length, max_push_length]``. An action is redrawn (up to
``max_redraws`` times) when it is infeasible by geometry alone, before anything is simulated: its nominal
outcome (the object's centre moved by ``l`` along the push direction) would leave the workspace shrunk by
half the object's size, the rod would start inside the object (a narrow notch), or the rod's path would
leave the Panda's reach. Failures that remain (tipping, leaving the table, IK) end the trajectory and are
recorded in its status.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from pushdata.config import check_config_keys
from pushdata.errors import ConfigError, SimulationError
from pushdata.format.records import TrajectoryRecord
from pushdata.format.schema import STATUS_OK
from pushdata.shapes.shape import Shape
from pushdata.sim.actions import approach_is_clear, push_path_world, rod_line_world
from pushdata.sim.simulator import REACH_M

_REACH_MARGIN_M = 0.02
_REACH_M = (round(REACH_M[0] + _REACH_MARGIN_M, 6), round(REACH_M[1] - _REACH_MARGIN_M, 6))  # (0.29, 0.78)
"""Radial distances (m) from the Panda's base axis that the sampler keeps the rod within: 2 cm inside
:data:`pushdata.sim.REACH_M`, so sampled pushes do not fail with ``ik_failed`` (rounded to the micrometre, so
the bounds are exactly the decimals the shipped datasets were sampled with)."""

__all__ = ["CollectConfig", "trajectory_seed", "action_generator", "sample_action", "collect_trajectory"]


@dataclass(frozen=True)
class CollectConfig:
    """How many random trajectories to collect, and how.

    Attributes:
        trajectories: number of trajectories (the paper: 200 per shape).
        steps: pushes per trajectory (the paper: 10).
        seed: the build's seed; trajectory ``i`` uses ``SeedSequence([seed, i])``.
        workers: local worker processes (one PyBullet client each). Does not change the data.
        max_redraws: redraws of an action whose nominal outcome leaves the start region.
    """

    trajectories: int = 200
    steps: int = 10
    seed: int = 0
    workers: int = 1
    max_redraws: int = 20

    def __post_init__(self) -> None:
        for name, low, high in (("trajectories", 1, 10_000_000), ("steps", 1, 10_000), ("workers", 1, 1024),
                                ("max_redraws", 0, 10_000)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not low <= value <= high:
                raise ConfigError(f"{name} must be an integer in [{low}, {high}], got {value!r}.")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or not 0 <= self.seed < 2**63:
            raise ConfigError(f"seed must be an integer in [0, 2**63 - 1], got {self.seed!r}.")

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (stored in the dataset as ``collect_config``)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> CollectConfig:
        """Inverse of :meth:`to_dict`; unknown keys raise :class:`ConfigError` listing the valid ones."""
        check_config_keys(cls, data)
        return cls(**data)


def trajectory_seed(seed: int, index: int) -> int:
    """The 63-bit seed of trajectory ``index`` in a build with ``seed`` (stored in the dataset).

    The start pose is drawn by ``sim.reset(seed=trajectory_seed(...))``; the actions come from a separate
    stream, :func:`action_generator`, so that pose and first action are independent.
    """
    return int(np.random.SeedSequence([int(seed), int(index)]).generate_state(2, np.uint32).view(np.uint64)[0]
               >> np.uint64(1))


def action_generator(seed: int, index: int) -> np.random.Generator:
    """The generator of trajectory ``index``'s actions: ``SeedSequence([seed, index, 1])``."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(index), 1]))


def sample_action(shape: Shape, state: np.ndarray, sim_config: Any, rng: np.random.Generator,
                  max_redraws: int = 20) -> np.ndarray:
    """Draw a random action ``[p, phi, l]`` for ``state`` (world frame), see the module docstring."""
    bounds = sim_config.bounds
    workspace = sim_config.workspace
    reach_low, reach_high = _REACH_M
    reachable = shape.reachable_indices
    margin = 0.5 * float(shape.extent.max())  # keep the whole object, not just its centre, in the workspace
    action = np.zeros(3)
    for _ in range(max_redraws + 1):
        action = np.array([
            float(rng.choice(reachable)),
            rng.uniform(-bounds.max_phi, bounds.max_phi),
            rng.uniform(bounds.min_push_length, bounds.max_push_length),
        ])
        _, _, direction_world = push_path_world(shape, state, action)
        nominal = state[:2] + action[2] * direction_world
        rod_start, rod_end = rod_line_world(shape, state, action, sim_config.standoff)
        reach = np.linalg.norm(np.stack([rod_start, rod_end]), axis=1)
        if (workspace.contains(nominal, margin)
                and ((reach > reach_low) & (reach < reach_high)).all()
                and approach_is_clear(shape, state, action, sim_config.standoff)):
            break
    return action


def collect_trajectory(sim: Any, index: int, config: CollectConfig) -> TrajectoryRecord:
    """Run trajectory ``index`` of a build on ``sim`` (a :class:`pushdata.sim.PushSim`).

    A simulator failure ends the trajectory: the states and actions before it are kept and the failure
    reason becomes the trajectory's status.
    """
    seed = trajectory_seed(config.seed, index)
    rng = action_generator(config.seed, index)  # not the reset's stream: pose and actions stay independent
    state, _ = sim.reset(seed=seed)
    states, actions, status = [np.asarray(state, float)], [], STATUS_OK
    for _ in range(config.steps):
        action = sample_action(sim.shape, states[-1], sim.config, rng, config.max_redraws)
        try:
            result = sim.push(action)
        except SimulationError as failure:
            status = failure.reason
            break
        states.append(np.asarray(result.state_after, float))
        actions.append(action)
    return TrajectoryRecord(
        states=np.array(states), actions=np.array(actions).reshape(-1, 3), status=status, seed=seed, index=index
    )

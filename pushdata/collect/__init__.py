"""Collecting datasets: seeded random trajectories, on local processes or Ray, written shard by shard.

- :mod:`~pushdata.collect.trajectory`: :class:`CollectConfig`, per-trajectory seeds, the action sampler and
  one trajectory on one simulator.
- :mod:`~pushdata.collect.backends`: many trajectories on worker processes or Ray actors, in index order.
- :mod:`~pushdata.collect.build`: a resumable build into one file or a folder of shards.
- :mod:`~pushdata.collect.lock`: one build per output at a time (the lock names its holder).
"""

from pushdata.collect.backends import BACKENDS, collect
from pushdata.collect.build import DEFAULT_SHARD_SIZE, build_dataset
from pushdata.collect.trajectory import CollectConfig, action_generator, collect_trajectory, trajectory_seed

__all__ = [
    "BACKENDS",
    "DEFAULT_SHARD_SIZE",
    "CollectConfig",
    "action_generator",
    "build_dataset",
    "collect",
    "collect_trajectory",
    "trajectory_seed",
]

"""pushdata: shapes, the PyBullet Panda pushing simulator, and the versioned HDF5 dataset format.

Subpackages, one job each:

- :mod:`pushdata.shapes`: the :class:`Shape` and polygon geometry (what is pushed).
- :mod:`pushdata.sim`: :class:`PushSim`, the Panda pushing simulator, its :class:`SimConfig`, and
  :class:`PushEnv`, the simulator as a Gymnasium environment (``gymnasium.make("pushctl/Push-v0")``).
- :mod:`pushdata.format`: the dataset file format, readers (:func:`load`), writer, validation, shards.
- :mod:`pushdata.collect`: seeded, resumable dataset builds on local workers or Ray.
- :mod:`pushdata.tasks`: :class:`Task` files (start, goal, :class:`Box` obstacles, budget) and their registry.
- :mod:`pushdata.planar`: the planar pose kernel (wrap, compose, invert, relative pose, body<->world points,
  yaw from a quaternion, mean point distance); :mod:`pushmodels.planar` is its torch twin.

This package never imports torch. The simulator and the collector (PyBullet) load on first use.
"""

from typing import Any

from pushdata._version import __version__
from pushdata.errors import (
    ActionError,
    ConfigError,
    DatasetError,
    PushctlError,
    SchemaVersionError,
    ShapeError,
    SimulationError,
    TaskError,
)
from pushdata.format import Dataset, DatasetLike, ShardedDataset, load, merge_datasets
from pushdata.shapes import Shape, get_shape, list_shapes
from pushdata.sim.config import ActionBounds, SimConfig
from pushdata.sim.registration import ENV_ID, register_envs
from pushdata.sim.scene import Box, Workspace
from pushdata.tasks import Task, get_task, list_tasks, load_task, register_task, save_task

register_envs()  # gymnasium.make("pushctl/Push-v0", shape=..., task=...); loads no PyBullet

_LAZY = {
    "PushEnv": "pushdata.sim.env",
    "PushSim": "pushdata.sim.simulator",
    "PushResult": "pushdata.sim.simulator",
    "CollectConfig": "pushdata.collect.trajectory",
    "build_dataset": "pushdata.collect.build",
}


def __getattr__(name: str) -> Any:
    """Lazy exports: the simulator and the collector pull in PyBullet, loaded only when first used."""
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'pushdata' has no attribute {name!r}")


__all__ = [
    "ActionBounds",
    "ActionError",
    "Box",
    "CollectConfig",
    "ConfigError",
    "Dataset",
    "DatasetError",
    "DatasetLike",
    "ENV_ID",
    "PushEnv",
    "PushResult",
    "PushSim",
    "PushctlError",
    "SchemaVersionError",
    "Shape",
    "ShapeError",
    "ShardedDataset",
    "SimConfig",
    "SimulationError",
    "Task",
    "TaskError",
    "Workspace",
    "__version__",
    "build_dataset",
    "get_shape",
    "get_task",
    "list_shapes",
    "list_tasks",
    "load",
    "load_task",
    "merge_datasets",
    "register_task",
    "save_task",
]

"""pushdata: shapes, the PyBullet Panda pushing simulator, and the versioned HDF5 dataset format.

This package never imports torch.
"""

from pushdata.errors import (
    ActionError,
    ConfigError,
    DatasetError,
    PushctlError,
    SchemaVersionError,
    ShapeError,
    SimulationError,
)
from pushdata.io import Dataset, load
from pushdata.shapes import Shape, get_shape, list_shapes

__version__ = "0.1.0"


def __getattr__(name: str):  # type: ignore[no-untyped-def]
    """Lazy exports: the simulator pulls in PyBullet, which is only loaded when first used."""
    if name in ("PushSim", "PushResult"):
        from pushdata import sim

        return getattr(sim, name)
    if name in ("SimConfig", "ActionBounds"):
        from pushdata import config

        return getattr(config, name)
    if name in ("CollectConfig",):
        from pushdata.collect import CollectConfig

        return CollectConfig
    if name in ("build_dataset", "merge_datasets", "ShardedDataset"):
        from pushdata import shards

        return getattr(shards, name)
    raise AttributeError(f"module 'pushdata' has no attribute {name!r}")


__all__ = [
    "ActionBounds",
    "ActionError",
    "CollectConfig",
    "PushResult",
    "PushSim",
    "ShardedDataset",
    "SimConfig",
    "build_dataset",
    "merge_datasets",
    "ConfigError",
    "Dataset",
    "DatasetError",
    "PushctlError",
    "SchemaVersionError",
    "Shape",
    "ShapeError",
    "SimulationError",
    "get_shape",
    "list_shapes",
    "load",
    "__version__",
]

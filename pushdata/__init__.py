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

__all__ = [
    "ActionError",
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

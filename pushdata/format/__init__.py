"""The versioned HDF5 dataset format: layout, writing, reading, validation, shards, merging, upgrades.

- :mod:`~pushdata.format.schema`: the layout written down once (names, dtypes, version).
- :mod:`~pushdata.format.records`: :class:`TrajectoryRecord` (collector -> writer), :class:`Transitions`
  (readers -> users).
- :mod:`~pushdata.format.writer`: atomic writes. :mod:`~pushdata.format.reader`: one file.
  :mod:`~pushdata.format.sharded`: a folder of shards, checked against its manifest
  (:mod:`~pushdata.format.manifest`). Both readers implement
  :class:`~pushdata.format.protocol.DatasetLike`; :func:`load` opens either.
- :mod:`~pushdata.format.validate`, :mod:`~pushdata.format.merge`, :mod:`~pushdata.format.migrate`.

Nothing here runs the simulator; collection lives in :mod:`pushdata.collect`.
"""

from pushdata.format.loader import load, validate_file
from pushdata.format.merge import merge_datasets
from pushdata.format.protocol import DatasetFile, DatasetLike
from pushdata.format.reader import Dataset
from pushdata.format.records import TrajectoryRecord, Transitions
from pushdata.format.sharded import MANIFEST_NAME, ShardedDataset
from pushdata.format.writer import write_dataset

__all__ = [
    "MANIFEST_NAME",
    "Dataset",
    "DatasetFile",
    "DatasetLike",
    "ShardedDataset",
    "TrajectoryRecord",
    "Transitions",
    "load",
    "merge_datasets",
    "validate_file",
    "write_dataset",
]

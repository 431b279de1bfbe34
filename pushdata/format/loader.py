"""Opening a dataset by path: one file or a folder of shards, behind one :class:`DatasetLike` protocol."""

from __future__ import annotations

from pathlib import Path

from pushdata.format.protocol import DatasetLike
from pushdata.format.reader import Dataset
from pushdata.format.sharded import MANIFEST_NAME, ShardedDataset

__all__ = ["load", "validate_file"]


def load(path: str | Path, *, validate: bool = True, allow_incomplete: bool = False) -> DatasetLike:
    """Open a dataset file.

    Args:
        path: a ``.h5`` file written by :func:`write_dataset`, or a folder of shards (or its
            ``manifest.json``), which opens as a lazy :class:`pushdata.format.sharded.ShardedDataset`.
        validate: run the full validation (shapes, dtypes, finiteness, bounds, clouds vs states).
        allow_incomplete: open a shard folder without a manifest (an interrupted build) as what it holds;
            otherwise it is refused with the command that completes it.

    Raises:
        DatasetError: the file is missing, not a pushdata file, truncated, corrupt or invalid.
        SchemaVersionError: the file's schema major version is newer than this reader's.
    """
    if Path(path).is_dir() or Path(path).name == MANIFEST_NAME:
        return ShardedDataset(path, validate=validate, allow_incomplete=allow_incomplete)
    return Dataset(path, validate=validate)


def validate_file(path: str | Path, *, allow_incomplete: bool = False) -> list[str]:
    """Open ``path`` without validating, then return every validation problem (raises if unreadable).

    For a shard folder this includes the SHA-256 of every shard against the manifest, and (with
    ``allow_incomplete``) the fact that the build is incomplete.
    """
    return load(path, validate=False, allow_incomplete=allow_incomplete).validation_problems()

"""Datasets made of many shard files, with the manifest that lists them.

A build of ``n`` trajectories is cut into shards of consecutive trajectories; shard ``k`` is the file
``<shape>-seed<seed>-shard<k:05d>.h5`` (names follow from the seed and the chunk only). A
``manifest.json`` is written when all shards are present. :class:`ShardedDataset` opens such a folder
lazily as one dataset (the same :class:`~pushdata.format.protocol.DatasetLike` protocol as one file), after
checking it against the manifest (:mod:`pushdata.format.manifest`: names, sizes, counts and indices always,
SHA-256 digests on request and in :meth:`ShardedDataset.validation_problems`). A folder without a manifest
is an interrupted build and is refused unless ``allow_incomplete=True``.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from pushdata.errors import DatasetError
from pushdata.format.manifest import (
    MANIFEST_FORMAT,
    MANIFEST_NAME,
    content_problems,
    incomplete_message,
    index_problems,
    listing_problems,
    read_manifest,
    write_manifest,
)
from pushdata.format.reader import Dataset
from pushdata.format.records import TrajectoryRecord, Transitions, concat_transitions, iter_transition_batches
from pushdata.format.validate import validation_problems
from pushdata.shapes.shape import Shape

__all__ = ["MANIFEST_NAME", "MANIFEST_FORMAT", "shard_name", "records_of", "write_manifest", "ShardedDataset"]


def shard_name(shape_name: str, seed: int, shard: int) -> str:
    """File name of shard ``shard`` of the build of ``shape_name`` with ``seed``."""
    return f"{shape_name}-seed{seed}-shard{shard:05d}.h5"


def records_of(ds: Dataset) -> list[TrajectoryRecord]:
    """The trajectories of an opened dataset as writer records."""
    return [
        TrajectoryRecord(*ds.trajectory(k), str(ds.status[k]), int(ds.trajectory_seed[k]),
                         int(ds.trajectory_index[k]), int(ds.trajectory_shape[k]))
        for k in range(ds.n_trajectories)
    ]


class ShardedDataset:
    """Many shard files opened as one dataset, lazily: opening reads metadata only.

    Args:
        path: a folder of shards, or its ``manifest.json``.
        validate: validate every shard fully on opening (reads all data once).
        allow_incomplete: open a folder without a manifest (an interrupted build) as what it holds.
        verify_hashes: compare every shard's SHA-256 with the manifest on opening (reads every byte).

    Raises:
        DatasetError: the folder does not match its manifest, holds duplicated trajectories, or is an
            incomplete build (the message names the command that completes it).

    The reading interface matches :class:`~pushdata.format.reader.Dataset` where it makes sense: ``shape``,
    ``schema_version``, ``sim_config``, ``seed``, ``n_trajectories``, ``n_transitions``, ``sha256``,
    ``transitions()``, ``to_pandas()``, plus :meth:`iter_batches` to stream without loading everything.
    """

    def __init__(self, path: str | Path, *, validate: bool = False, allow_incomplete: bool = False,
                 verify_hashes: bool = False) -> None:
        path = Path(path)
        folder = path.parent if path.name == MANIFEST_NAME else path
        if not folder.is_dir():
            raise DatasetError(f"{str(path)!r} is not a folder of shards.")
        self.manifest: dict[str, Any] | None = read_manifest(folder)
        if self.manifest is not None:
            _refuse(folder, listing_problems(folder, self.manifest))  # before any shard is opened
            names = [entry["file"] for entry in self.manifest["shards"]]
        else:
            names = sorted(p.name for p in folder.glob("*.h5") if not p.name.startswith("."))
        if not names:
            raise DatasetError(f"{str(folder)!r} holds no shard files (*.h5) and no {MANIFEST_NAME}.")
        self.path = folder
        self.shards = [Dataset(folder / name, validate=validate) for name in names]
        if self.manifest is None and not allow_incomplete:
            raise DatasetError(incomplete_message(folder, self.shards))
        self.complete = self.manifest is not None
        _refuse(folder, content_problems(self.manifest, self.shards, hashes=verify_hashes)
                if self.manifest is not None else index_problems(self.shards))
        first = self.shards[0]
        for ds in self.shards[1:]:
            if ds.shapes != first.shapes or ds.schema_version != first.schema_version:
                raise DatasetError(f"{str(ds.path)!r} does not match {str(first.path)!r} (shape or schema); "
                                   "a folder must hold shards of one shape.")
        self.shape: Shape = first.shape
        self.shapes: list[Shape] = first.shapes
        self.schema_version: str = first.schema_version
        self.sim_config: dict[str, Any] = first.sim_config
        self.collect_config: dict[str, Any] = first.collect_config
        self.seed: int = first.seed

    @property
    def n_trajectories(self) -> int:
        """Trajectories over all shards."""
        return sum(ds.n_trajectories for ds in self.shards)

    @property
    def n_transitions(self) -> int:
        """Transitions over all shards."""
        return sum(ds.n_transitions for ds in self.shards)

    @property
    def n_failed(self) -> int:
        """Trajectories ended early by a simulator failure, over all shards."""
        return sum(ds.n_failed for ds in self.shards)

    @property
    def sha256(self) -> str:
        """A digest of the shards' SHA-256 digests, in order."""
        return hashlib.sha256("".join(ds.sha256 for ds in self.shards).encode()).hexdigest()

    def transitions(self, *, clouds: bool = False) -> Transitions:
        """All transitions of all shards, concatenated (this does read everything asked for)."""
        parts = [ds.transitions(clouds=clouds) for ds in self.shards]
        return concat_transitions(parts)

    def iter_batches(self, batch_size: int = 4096, *, clouds: bool = False, shuffle: bool = False,
                     seed: int = 0) -> Iterator[Transitions]:
        """Stream transitions in batches, one shard in memory at a time.

        With ``shuffle``, shards are visited in a seeded random order and rows are shuffled within each
        shard (a standard shard-level shuffle).
        """
        rng = np.random.default_rng(seed)
        order = rng.permutation(len(self.shards)) if shuffle else np.arange(len(self.shards))
        for k in order:
            yield from iter_transition_batches(self.shards[k], batch_size, clouds, rng if shuffle else None)

    def to_pandas(self, *, clouds: bool = False) -> Any:
        """One row per transition over all shards (see :meth:`pushdata.format.reader.Dataset.to_pandas`)."""
        import pandas as pd

        return pd.concat([ds.to_pandas(clouds=clouds) for ds in self.shards], ignore_index=True)

    def validation_problems(self) -> list[str]:
        """Problems of the folder (manifest, SHA-256 of every shard) and of every shard, by file name."""
        if self.manifest is None:
            folder = [incomplete_message(self.path, self.shards)]
        else:
            folder = content_problems(self.manifest, self.shards, hashes=True)
        return folder + [f"{ds.path.name}: {p}" for ds in self.shards for p in validation_problems(ds)]

    def summary(self) -> dict[str, Any]:
        """A readable summary (what ``pushctl dataset info`` prints for a folder of shards)."""
        failures: dict[str, int] = {}
        for ds in self.shards:
            for reason, count in ds.summary()["failed_trajectories"].items():
                failures[reason] = failures.get(reason, 0) + count
        return {
            "path": str(self.path), "schema_version": self.schema_version, "shape": self.shape.name,
            "shards": len(self.shards), "manifest": self.manifest is not None,
            "trajectories": self.n_trajectories, "transitions": self.n_transitions,
            "failed_trajectories": failures, "seed": self.seed,
            "file_size_bytes": sum(ds.path.stat().st_size for ds in self.shards),
        }

    def __repr__(self) -> str:
        return (f"ShardedDataset({str(self.path)!r}, shape={self.shape.name!r}, shards={len(self.shards)}, "
                f"trajectories={self.n_trajectories}, transitions={self.n_transitions})")


def _refuse(folder: Path, problems: list[str]) -> None:
    if problems:
        more = f" (and {len(problems) - 1} more problems)" if len(problems) > 1 else ""
        raise DatasetError(f"{str(folder)!r} does not match its {MANIFEST_NAME}: {problems[0]}{more}. Nothing was "
                           "read from it; run `pushctl dataset validate` on it, or rebuild it.")

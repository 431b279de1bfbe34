"""Joining datasets and shard folders of one shape and simulator into one file."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from pushdata.errors import DatasetError
from pushdata.format import schema as S
from pushdata.format.reader import Dataset
from pushdata.format.records import TrajectoryRecord
from pushdata.format.sharded import MANIFEST_NAME, ShardedDataset, records_of
from pushdata.format.writer import write_dataset

__all__ = ["merge_datasets"]


def merge_datasets(
    inputs: Sequence[str | Path],
    out: str | Path,
    *,
    overwrite: bool = False,
    seed: int | None = None,
    collect_config: dict[str, Any] | None = None,
    command: str = "",
    allow_incomplete: bool = False,
) -> Path:
    """Join datasets or shards of the same shape, schema and simulator settings into one file.

    Trajectories keep their build indices when those are unique (shards of one build, in index order);
    otherwise they are renumbered ``0..n-1`` in input order (their seeds are kept). Shard folders are
    checked against their manifests, SHA-256 included. The same trajectory twice (same build seed and
    index, hence the same trajectory seed and start) is refused: ``merge A.h5 A.h5`` or a file with the
    folder it came from would otherwise weigh those pushes double.

    Args:
        allow_incomplete: accept shard folders without a manifest (interrupted builds).

    Raises:
        DatasetError: an input is missing or invalid, inputs disagree on shape, schema or simulator, or a
            trajectory appears twice.
    """
    if not inputs:
        raise DatasetError("nothing to merge: give at least one dataset or shard folder.")
    datasets = [ds for item in inputs for ds in _open_all(Path(item), allow_incomplete)]
    first = datasets[0]
    for ds in datasets[1:]:
        if not ds.shape.same_geometry(first.shape) or ds.shape != first.shape:
            raise DatasetError(f"cannot merge {str(ds.path)!r} (shape {ds.shape.name!r}) with "
                               f"{str(first.path)!r} (shape {first.shape.name!r}): the shapes differ.")
        if S.parse_version(ds.schema_version)[0] != S.parse_version(first.schema_version)[0]:
            raise DatasetError(f"cannot merge schema {ds.schema_version} ({str(ds.path)!r}) with "
                               f"{first.schema_version}; upgrade the older file first.")
        if ds.sim_config != first.sim_config:
            keys = sorted(k for k in set(ds.sim_config) | set(first.sim_config)
                          if ds.sim_config.get(k) != first.sim_config.get(k))
            raise DatasetError(f"cannot merge {str(ds.path)!r}: its simulator settings differ from "
                               f"{str(first.path)!r} in {keys}.")
    _refuse_duplicates(datasets)
    records = [r for ds in datasets for r in records_of(ds)]
    indices = [r.index for r in records]
    if len(set(indices)) != len(indices):
        records = [TrajectoryRecord(r.states, r.actions, r.status, r.seed, k) for k, r in enumerate(records)]
    else:
        records.sort(key=lambda r: r.index)
    return write_dataset(
        out, first.shape, records, seed=first.seed if seed is None else seed, sim_config=first.sim_config,
        collect_config=collect_config if collect_config is not None
        else {"merged_from": [str(ds.path) for ds in datasets]},
        command=command, overwrite=overwrite,
    )


def _open_all(path: Path, allow_incomplete: bool) -> list[Dataset]:
    if path.is_dir() or path.name == MANIFEST_NAME:
        return list(ShardedDataset(path, allow_incomplete=allow_incomplete, verify_hashes=True).shards)
    return [Dataset(path)]


def _refuse_duplicates(datasets: list[Dataset]) -> None:
    """Raise when one trajectory (same trajectory seed and start state) is in the inputs twice."""
    seen: dict[tuple[int, bytes], tuple[Path, int]] = {}
    for ds in datasets:
        starts = ds.states[ds.state_offsets[:-1]]
        for k in range(ds.n_trajectories):
            key = (int(ds.trajectory_seed[k]), starts[k].tobytes())
            if key in seen:
                path, index = seen[key]
                raise DatasetError(
                    f"cannot merge: trajectory {int(ds.trajectory_index[k])} of {str(ds.path)!r} is trajectory "
                    f"{index} of {str(path)!r} again (same seed and start); give each dataset or shard folder "
                    "once, and not a file together with the folder it was merged from."
                )
            seen[key] = (ds.path, int(ds.trajectory_index[k]))

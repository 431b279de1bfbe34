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
from pushdata.shapes.shape import Shape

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
    multi_shape: bool = False,
) -> Path:
    """Join datasets or shards of the same shape, schema and simulator settings into one file.

    With ``multi_shape``, inputs of different shapes become one multi-shape file (schema 1.1): every
    trajectory keeps its shape (``shape_index`` into the file's ``shapes``), and the trajectories are
    renumbered in input order.

    Trajectories keep their build indices when those are unique (shards of one build, in index order);
    otherwise they are renumbered ``0..n-1`` in input order (their seeds are kept). Shard folders are
    checked against their manifests, SHA-256 included. The same trajectory twice (same build seed and
    index, hence the same trajectory seed and start) is refused: ``merge A.h5 A.h5`` or a file with the
    folder it came from would otherwise weigh those pushes double.

    Args:
        allow_incomplete: accept shard folders without a manifest (interrupted builds).
        multi_shape: allow several shapes (each name once, one geometry per name).

    Raises:
        DatasetError: an input is missing or invalid, inputs disagree on shape, schema or simulator, or a
            trajectory appears twice.
    """
    if not inputs:
        raise DatasetError("nothing to merge: give at least one dataset or shard folder.")
    datasets = [ds for item in inputs for ds in _open_all(Path(item), allow_incomplete, multi_shape)]
    first = datasets[0]
    shapes = _shapes_of(datasets) if multi_shape else [first.shape]
    for ds in datasets[1:]:
        if not multi_shape and (not ds.shape.same_geometry(first.shape) or ds.shape != first.shape
                                or len(ds.shapes) > 1):
            raise DatasetError(f"cannot merge {str(ds.path)!r} (shape {ds.shape.name!r}) with "
                               f"{str(first.path)!r} (shape {first.shape.name!r}): the shapes differ; pass "
                               "--multi-shape to make one dataset of several shapes (schema 1.1).")
        if S.parse_version(ds.schema_version)[0] != S.parse_version(first.schema_version)[0]:
            raise DatasetError(f"cannot merge schema {ds.schema_version} ({str(ds.path)!r}) with "
                               f"{first.schema_version}; upgrade the older file first.")
        if ds.sim_config != first.sim_config:
            keys = sorted(k for k in set(ds.sim_config) | set(first.sim_config)
                          if ds.sim_config.get(k) != first.sim_config.get(k))
            raise DatasetError(f"cannot merge {str(ds.path)!r}: its simulator settings differ from "
                               f"{str(first.path)!r} in {keys}.")
    _refuse_duplicates(datasets)
    position = {shape.name: k for k, shape in enumerate(shapes)}
    records = [TrajectoryRecord(r.states, r.actions, r.status, r.seed, r.index,
                                position[ds.shapes[r.shape_index].name])
               for ds in datasets for r in records_of(ds)]
    indices = [r.index for r in records]
    if multi_shape or len(set(indices)) != len(indices):
        records = [TrajectoryRecord(r.states, r.actions, r.status, r.seed, k, r.shape_index)
                   for k, r in enumerate(records)]
    else:
        records.sort(key=lambda r: r.index)
    return write_dataset(
        out, shapes if len(shapes) > 1 else first.shape, records, seed=first.seed if seed is None else seed,
        sim_config=first.sim_config,
        collect_config=collect_config if collect_config is not None
        else {"merged_from": [str(ds.path) for ds in datasets]},
        command=command, overwrite=overwrite,
    )


def _shapes_of(datasets: list[Dataset]) -> list[Shape]:
    """Every shape of the inputs, in order of first appearance; one geometry per name."""
    shapes: dict[str, Shape] = {}
    for ds in datasets:
        for shape in ds.shapes:
            known = shapes.setdefault(shape.name, shape)
            if known != shape:
                raise DatasetError(f"cannot merge: two different shapes are named {shape.name!r} (again in "
                                   f"{str(ds.path)!r}); rename one.")
    return list(shapes.values())


def _open_all(path: Path, allow_incomplete: bool, multi_shape: bool = False) -> list[Dataset]:
    if multi_shape and path.is_dir() and not (path / MANIFEST_NAME).exists():  # a folder of per-shape files
        files = sorted(p for p in path.glob("*.h5") if not p.name.startswith("."))
        if not files:
            raise DatasetError(f"{str(path)!r} holds no dataset files (*.h5).")
        return [Dataset(p) for p in files]
    if path.is_dir() or path.name == MANIFEST_NAME:
        return list(ShardedDataset(path, allow_incomplete=allow_incomplete, verify_hashes=True).shards)
    return [Dataset(path)]


def _refuse_duplicates(datasets: list[Dataset]) -> None:
    """Raise when one trajectory (same trajectory seed and start state) is in the inputs twice."""
    seen: dict[tuple[str, int, bytes], tuple[Path, int]] = {}
    for ds in datasets:
        starts = ds.states[ds.state_offsets[:-1]]
        for k in range(ds.n_trajectories):  # builds of other shapes share seeds and starts: the shape counts too
            key = (ds.shapes[int(ds.trajectory_shape[k])].name, int(ds.trajectory_seed[k]), starts[k].tobytes())
            if key in seen:
                path, index = seen[key]
                raise DatasetError(
                    f"cannot merge: trajectory {int(ds.trajectory_index[k])} of {str(ds.path)!r} is trajectory "
                    f"{index} of {str(path)!r} again (same seed and start); give each dataset or shard folder "
                    "once, and not a file together with the folder it was merged from."
                )
            seen[key] = (ds.path, int(ds.trajectory_index[k]))

"""Sharded, resumable builds and datasets made of many shard files.

A build of ``n`` trajectories is cut into shards of ``shard_size`` consecutive trajectories; shard ``k``
is the file ``<shape>-seed<seed>-shard<k:05d>.h5`` (names follow from the seed and the chunk only). Each
shard is written atomically once its trajectories are collected, so killing a build at any moment (SIGKILL
included) leaves only complete shards, and running the same command again collects only the missing
ones: the result is exactly what an uninterrupted build gives. A ``manifest.json`` is written when all
shards are present.

:func:`build_dataset` builds either a folder of shards (``out`` a folder) or one file (``out`` ending in
``.h5``: shards go to a hidden ``.<name>.parts/`` work folder beside it, are merged, and removed).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from pushdata import schema as S
from pushdata.errors import ConfigError, DatasetError
from pushdata.io import Dataset, TrajectoryRecord, Transitions, make_readable, write_dataset
from pushdata.shapes import Shape

__all__ = ["MANIFEST_NAME", "shard_name", "build_dataset", "merge_datasets", "ShardedDataset", "records_of",
           "DEFAULT_SHARD_SIZE"]

MANIFEST_NAME = "manifest.json"
MANIFEST_FORMAT = "pushdata-manifest"
DEFAULT_SHARD_SIZE = 25
"""Trajectories per shard when building one file: at most this much work is lost by a crash."""


def shard_name(shape_name: str, seed: int, shard: int) -> str:
    """File name of shard ``shard`` of the build of ``shape_name`` with ``seed``."""
    return f"{shape_name}-seed{seed}-shard{shard:05d}.h5"


def records_of(ds: Dataset) -> list[TrajectoryRecord]:
    """The trajectories of an opened dataset as writer records."""
    return [
        TrajectoryRecord(*ds.trajectory(k), str(ds.status[k]), int(ds.trajectory_seed[k]),
                         int(ds.trajectory_index[k]))
        for k in range(ds.n_trajectories)
    ]


def _shard_ranges(n_trajectories: int, shard_size: int) -> list[range]:
    return [range(lo, min(lo + shard_size, n_trajectories)) for lo in range(0, n_trajectories, shard_size)]


def _existing_shard_ok(path: Path, shape: Shape, config: Any, sim_config: Any, indices: range) -> bool:
    """True when ``path`` is a complete shard of this very build; raises if it belongs to another build."""
    if not path.exists():
        return False
    ds = Dataset(path, validate=False)
    same = (
        ds.shape == shape and ds.seed == config.seed and ds.sim_config == sim_config.to_dict()
        and {k: v for k, v in ds.collect_config.items() if k != "workers"}
        == {k: v for k, v in config.to_dict().items() if k != "workers"}
        and list(ds.trajectory_index) == list(indices)
    )
    if not same:
        raise DatasetError(
            f"{str(path)!r} belongs to a different build (other shape, seed, settings or shard size); "
            "choose another --out folder (nothing was changed)."
        )
    return True


def build_dataset(
    shape: Shape,
    out: str | Path,
    config: Any,
    sim_config: Any = None,
    *,
    shard_size: int | None = None,
    backend: str = "local",
    address: str | None = None,
    progress: Callable[[TrajectoryRecord], None] | None = None,
    on_start: Callable[[int], None] | None = None,
    command: str = "",
    overwrite: bool = False,
) -> Path:
    """Collect a build (resuming any shards already written) and return the dataset's path.

    Args:
        shape: the shape to push.
        out: a ``.h5`` file (one file) or a folder (shards plus manifest).
        config: the build's :class:`~pushdata.collect.CollectConfig`.
        sim_config: the :class:`~pushdata.config.SimConfig` (defaults when None).
        shard_size: trajectories per shard (default :data:`DEFAULT_SHARD_SIZE`).
        backend, address: where to collect (see :func:`pushdata.backends.run_trajectories`).
        progress: called with each newly collected trajectory (not for shards found complete on disk).
        on_start: called once the inputs are checked, with the number of trajectories left to collect.
        command: the shell command, stored in the files.
        overwrite: for a ``.h5`` output, replace an existing file once the new one is complete.
    """
    from pushdata.backends import BACKENDS
    from pushdata.collect import collect
    from pushdata.config import SimConfig

    if backend not in BACKENDS:  # before any folder is made
        raise ConfigError(f"unknown backend {backend!r}; choose one of {', '.join(BACKENDS)}.")
    sim_config = sim_config or SimConfig()
    shard_size = shard_size or DEFAULT_SHARD_SIZE
    if shard_size < 1:
        raise ConfigError(f"shard size must be >= 1, got {shard_size}.")
    out = Path(out)
    single_file = out.suffix == ".h5"
    if single_file and out.exists() and not overwrite:  # fail before minutes of collection, not after
        raise DatasetError(f"{str(out)!r} already exists; choose another --out or pass --overwrite.")
    folder = out.with_name(f".{out.name}.parts") if single_file else out
    folder.mkdir(parents=True, exist_ok=True)
    ranges = _shard_ranges(config.trajectories, shard_size)
    paths = [folder / shard_name(shape.name, config.seed, k) for k in range(len(ranges))]
    missing = [k for k, (path, r) in enumerate(zip(paths, ranges))
               if not _existing_shard_ok(path, shape, config, sim_config, r)]
    indices = [i for k in missing for i in ranges[k]]
    if on_start:
        on_start(len(indices))
    pending: dict[int, list[TrajectoryRecord]] = {k: [] for k in missing}
    shard_of = {i: k for k in missing for i in ranges[k]}
    for record in collect(shape, config, sim_config, indices=indices, backend=backend, address=address,
                          progress=progress):
        k = shard_of[record.index]
        pending[k].append(record)
        if len(pending[k]) == len(ranges[k]):
            write_dataset(paths[k], shape, pending.pop(k), seed=config.seed, sim_config=sim_config.to_dict(),
                          collect_config=config.to_dict(), command=command, overwrite=True)
    _write_manifest(folder, shape, config, sim_config, paths)
    if not single_file:
        return folder
    merged = merge_datasets(paths, out, overwrite=overwrite, seed=config.seed, collect_config=config.to_dict(),
                            command=command)
    shutil.rmtree(folder)
    return merged


def _write_manifest(folder: Path, shape: Shape, config: Any, sim_config: Any, paths: Sequence[Path]) -> Path:
    shards: list[dict[str, Any]] = []
    for path in paths:
        ds = Dataset(path, validate=False)
        shards.append({"file": path.name, "trajectories": ds.n_trajectories, "transitions": ds.n_transitions,
                       "first_index": int(ds.trajectory_index[0]), "sha256": ds.sha256})
    manifest = {
        "format": MANIFEST_FORMAT, "schema_version": S.SCHEMA_VERSION, "shape_name": shape.name,
        "seed": config.seed, "collect_config": config.to_dict(), "sim_config": sim_config.to_dict(),
        "n_trajectories": sum(s["trajectories"] for s in shards),
        "n_transitions": sum(s["transitions"] for s in shards), "shards": shards,
    }
    target = folder / MANIFEST_NAME
    fd, tmp = tempfile.mkstemp(prefix=".manifest.", dir=folder)
    with os.fdopen(fd, "w") as handle:
        json.dump(manifest, handle, indent=2)
    make_readable(tmp)
    os.replace(tmp, target)
    return target


def merge_datasets(
    inputs: Sequence[str | Path],
    out: str | Path,
    *,
    overwrite: bool = False,
    seed: int | None = None,
    collect_config: dict[str, Any] | None = None,
    command: str = "",
) -> Path:
    """Join datasets or shards of the same shape, schema and simulator settings into one file.

    Trajectories keep their build indices when those are unique (shards of one build, in index order);
    otherwise they are renumbered ``0..n-1`` in input order (their seeds are kept).

    Raises:
        DatasetError: an input is missing or invalid, or inputs disagree on shape, schema or simulator.
    """
    if not inputs:
        raise DatasetError("nothing to merge: give at least one dataset or shard folder.")
    datasets = [ds for item in inputs for ds in _open_all(Path(item))]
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


def _open_all(path: Path) -> list[Dataset]:
    if path.is_dir() or path.name == MANIFEST_NAME:
        return list(ShardedDataset(path).shards)
    return [Dataset(path)]


class ShardedDataset:
    """Many shard files opened as one dataset, lazily: opening reads metadata only.

    Args:
        path: a folder of shards, or its ``manifest.json``.
        validate: validate every shard fully on opening (reads all data once).

    The reading interface matches :class:`~pushdata.io.Dataset` where it makes sense: ``shape``,
    ``schema_version``, ``sim_config``, ``seed``, ``n_trajectories``, ``n_transitions``, ``sha256``,
    ``transitions()``, ``to_pandas()``, plus :meth:`iter_batches` to stream without loading everything.
    """

    def __init__(self, path: str | Path, *, validate: bool = False) -> None:
        path = Path(path)
        folder = path.parent if path.name == MANIFEST_NAME else path
        if not folder.is_dir():
            raise DatasetError(f"{str(path)!r} is not a folder of shards.")
        manifest_path = folder / MANIFEST_NAME
        self.manifest: dict[str, Any] | None = None
        if manifest_path.exists():
            try:
                self.manifest = json.loads(manifest_path.read_text())
                names = [entry["file"] for entry in self.manifest["shards"]]
            except (OSError, ValueError, KeyError, TypeError) as exc:
                raise DatasetError(f"{str(manifest_path)!r} is not a valid manifest ({exc}).") from exc
            missing = [n for n in names if not (folder / n).exists()]
            if missing:
                raise DatasetError(f"{str(folder)!r}: the manifest lists missing shards {missing[:3]}; "
                                   "rerun the build command to collect them.")
        else:
            names = sorted(p.name for p in folder.glob("*.h5") if not p.name.startswith("."))
        if not names:
            raise DatasetError(f"{str(folder)!r} holds no shard files (*.h5).")
        self.path = folder
        self.shards = [Dataset(folder / name, validate=validate) for name in names]
        first = self.shards[0]
        for ds in self.shards[1:]:
            if ds.shape != first.shape or ds.schema_version != first.schema_version:
                raise DatasetError(f"{str(ds.path)!r} does not match {str(first.path)!r} (shape or schema); "
                                   "a folder must hold shards of one shape.")
        self.shape: Shape = first.shape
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
        import hashlib

        return hashlib.sha256("".join(ds.sha256 for ds in self.shards).encode()).hexdigest()

    def transitions(self, *, clouds: bool = False) -> Transitions:
        """All transitions of all shards, concatenated (this does read everything asked for)."""
        parts = [ds.transitions(clouds=clouds) for ds in self.shards]
        return _concat(parts)

    def iter_batches(self, batch_size: int = 4096, *, clouds: bool = False, shuffle: bool = False,
                     seed: int = 0) -> Iterator[Transitions]:
        """Stream transitions in batches, one shard in memory at a time.

        With ``shuffle``, shards are visited in a seeded random order and rows are shuffled within each
        shard (a standard shard-level shuffle).
        """
        rng = np.random.default_rng(seed)
        order = rng.permutation(len(self.shards)) if shuffle else np.arange(len(self.shards))
        for k in order:
            yield from _batches(self.shards[k], batch_size, clouds, rng if shuffle else None)

    def to_pandas(self, *, clouds: bool = False) -> Any:
        """One row per transition over all shards (see :meth:`pushdata.io.Dataset.to_pandas`)."""
        import pandas as pd

        return pd.concat([ds.to_pandas(clouds=clouds) for ds in self.shards], ignore_index=True)

    def validation_problems(self) -> list[str]:
        """Problems of every shard, each prefixed by its file name."""
        from pushdata.validate import validation_problems

        return [f"{ds.path.name}: {p}" for ds in self.shards for p in validation_problems(ds)]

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


def _batches(ds: Dataset, batch_size: int, clouds: bool, rng: np.random.Generator | None) -> Iterator[Transitions]:
    t = ds.transitions(clouds=clouds)
    order = rng.permutation(len(t)) if rng is not None else np.arange(len(t))
    for lo in range(0, len(t), batch_size):
        rows = order[lo:lo + batch_size]
        yield Transitions(
            t.state[rows], t.action[rows], t.next_state[rows], t.trajectory[rows], t.step[rows],
            None if t.cloud is None else t.cloud[rows], None if t.next_cloud is None else t.next_cloud[rows],
        )
    ds.__dict__.pop("states", None)  # drop this shard's arrays before the next shard is read
    ds.__dict__.pop("actions", None)


def _concat(parts: Sequence[Transitions]) -> Transitions:
    def cat(name: str) -> Any:
        arrays = [getattr(p, name) for p in parts]
        return None if any(a is None for a in arrays) else np.concatenate(arrays)

    return Transitions(cat("state"), cat("action"), cat("next_state"), cat("trajectory"), cat("step"),
                       cat("cloud"), cat("next_cloud"))

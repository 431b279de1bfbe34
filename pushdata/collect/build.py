"""Sharded, resumable builds: collect a build shard by shard and write one file or a folder of shards.

Each shard is written atomically once its trajectories are collected, so killing a build at any moment
(SIGKILL included) leaves only complete shards, and running the same command again collects only the
missing ones: the result is exactly what an uninterrupted build gives.

:func:`build_dataset` builds either a folder of shards (``out`` a folder) or one file (``out`` ending in
``.h5``: shards go to a hidden ``.<name>.parts/`` work folder beside it, are merged, and removed).
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

from pushdata.collect.backends import BACKENDS, collect
from pushdata.errors import ConfigError, DatasetError
from pushdata.format.merge import merge_datasets
from pushdata.format.reader import Dataset
from pushdata.format.records import TrajectoryRecord
from pushdata.format.sharded import shard_name, write_manifest
from pushdata.format.writer import write_dataset
from pushdata.shapes.shape import Shape
from pushdata.sim.config import SimConfig

__all__ = ["DEFAULT_SHARD_SIZE", "build_dataset"]

DEFAULT_SHARD_SIZE = 25
"""Trajectories per shard when building one file: at most this much work is lost by a crash."""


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
        sim_config: the :class:`~pushdata.sim.SimConfig` (defaults when None).
        shard_size: trajectories per shard (default :data:`DEFAULT_SHARD_SIZE`).
        backend, address: where to collect (see :func:`pushdata.collect.backends.run_trajectories`).
        progress: called with each newly collected trajectory (not for shards found complete on disk).
        on_start: called once the inputs are checked, with the number of trajectories left to collect.
        command: the shell command, stored in the files.
        overwrite: for a ``.h5`` output, replace an existing file once the new one is complete.
    """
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
    write_manifest(folder, shape, config, sim_config, paths)
    if not single_file:
        return folder
    merged = merge_datasets(paths, out, overwrite=overwrite, seed=config.seed, collect_config=config.to_dict(),
                            command=command)
    shutil.rmtree(folder)
    return merged

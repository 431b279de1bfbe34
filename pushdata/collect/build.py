"""Sharded, resumable builds: collect a build shard by shard and write one file or a folder of shards.

Each shard is written atomically once its trajectories are collected, so killing a build at any moment
(SIGKILL included) leaves only complete shards, and running the same command again collects only the
missing ones: the result is exactly what an uninterrupted build gives.

:func:`build_dataset` builds either a folder of shards (``out`` a folder) or one file (``out`` ending in
``.h5``: shards go to a hidden ``.<name>.parts/`` work folder beside it, are merged, and removed).

Only one build writes to an output at a time (:mod:`pushdata.collect.lock`; a second says who holds it).
A rerun deletes the temporary files a killed write left behind and collects again any shard that is
missing, truncated or invalid; a failed build leaves no empty folder behind.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pushdata.collect.backends import BACKENDS, check_ray_address, collect
from pushdata.collect.lock import build_lock
from pushdata.errors import ConfigError, DatasetError, PushctlError
from pushdata.format.manifest import write_manifest
from pushdata.format.merge import merge_datasets
from pushdata.format.reader import Dataset
from pushdata.format.records import TrajectoryRecord
from pushdata.format.sharded import shard_name
from pushdata.format.validate import validation_problems
from pushdata.format.writer import write_dataset
from pushdata.shapes.shape import Shape
from pushdata.sim.config import SimConfig

__all__ = ["DEFAULT_SHARD_SIZE", "build_dataset"]

DEFAULT_SHARD_SIZE = 25
"""Trajectories per shard when building one file: at most this much work is lost by a crash."""


@dataclass(frozen=True)
class _Plan:
    """What a build writes where: decided once, before anything is created."""

    shape: Shape
    config: Any
    sim_config: Any
    out: Path
    folder: Path
    single_file: bool
    ranges: list[range]

    @property
    def paths(self) -> list[Path]:
        return [self.folder / shard_name(self.shape.name, self.config.seed, k) for k in range(len(self.ranges))]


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

    Raises:
        ConfigError: a bad backend or shard size. DatasetError: the output exists (without ``overwrite``),
        belongs to another build, cannot be created, or another build is writing to it right now.
    """
    plan = _plan(shape, Path(out), config, sim_config or SimConfig(), shard_size, backend, address, overwrite)
    created = _make_folder(plan)
    with build_lock(plan.folder, plan.out):  # a build that finds it held changes nothing
        try:
            _remove_orphans(plan.folder)
            missing = _missing_shards(plan)
            if on_start:
                on_start(sum(len(plan.ranges[k]) for k in missing))
            _collect_shards(plan, missing, backend=backend, address=address, progress=progress, command=command)
            return _finish(plan, command=command, overwrite=overwrite)
        except BaseException:
            _remove_if_empty(plan, created)
            raise


def _plan(shape: Shape, out: Path, config: Any, sim_config: Any, shard_size: int | None, backend: str,
          address: str | None, overwrite: bool) -> _Plan:
    """Check the options and the output path; creates nothing."""
    if backend not in BACKENDS:
        raise ConfigError(f"unknown backend {backend!r}; choose one of {', '.join(BACKENDS)}.")
    if backend == "ray" and address is not None:
        check_ray_address(address)  # seconds, not Ray's two minutes of retries
    size = DEFAULT_SHARD_SIZE if shard_size is None else shard_size
    if isinstance(size, bool) or not isinstance(size, int) or size < 1:
        raise ConfigError(f"shard size must be an integer >= 1, got {shard_size!r}.")
    single_file = out.suffix == ".h5"
    if single_file and out.exists() and not overwrite:  # fail before minutes of collection, not after
        raise DatasetError(f"{str(out)!r} already exists; choose another --out or pass --overwrite.")
    if single_file and out.exists() and not out.is_file():
        raise DatasetError(f"{str(out)!r} exists and is not a regular file; choose another --out.")
    if not single_file and out.exists() and not out.is_dir():
        raise DatasetError(f"{str(out)!r} exists and is not a folder; give a folder for shards or a .h5 file.")
    folder = out.with_name(f".{out.name}.parts") if single_file else out
    ranges = [range(lo, min(lo + size, config.trajectories)) for lo in range(0, config.trajectories, size)]
    return _Plan(shape, config, sim_config, out, folder, single_file, ranges)


def _make_folder(plan: _Plan) -> list[Path]:
    """Create the shard folder; return the folders this call created, innermost first."""
    created = [p for p in (plan.folder, *plan.folder.parents) if not p.exists()]
    try:
        plan.folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise DatasetError(f"cannot create the folder {str(plan.folder)!r} for {str(plan.out)!r} "
                           f"({exc.strerror or exc}); choose another --out.") from exc
    return created


def _remove_orphans(folder: Path) -> None:
    """Delete temporary files of writes that a killed build left half done (only the lock holder may)."""
    for pattern in (".*.partial", ".manifest.*"):
        for orphan in folder.glob(pattern):
            orphan.unlink(missing_ok=True)


def _missing_shards(plan: _Plan) -> list[int]:
    """Shards still to collect: absent, unreadable or invalid ones (which a rerun replaces)."""
    return [k for k, (path, indices) in enumerate(zip(plan.paths, plan.ranges))
            if not _existing_shard_ok(path, plan, indices)]


def _existing_shard_ok(path: Path, plan: _Plan, indices: range) -> bool:
    """True when ``path`` is a complete, valid shard of this very build.

    A truncated or damaged shard is collected again. A shard of another build is refused in a folder the
    user named, and replaced in the private work folder of a one-file build.
    """
    if not path.exists():
        return False
    try:
        ds = Dataset(path, validate=False)
    except PushctlError:
        return False
    config, sim_config = plan.config, plan.sim_config
    same = (
        ds.shape == plan.shape and ds.seed == config.seed and ds.sim_config == sim_config.to_dict()
        and {k: v for k, v in ds.collect_config.items() if k != "workers"}
        == {k: v for k, v in config.to_dict().items() if k != "workers"}
        and list(ds.trajectory_index) == list(indices)
    )
    if not same and not plan.single_file:
        raise DatasetError(
            f"{str(path)!r} belongs to a different build (other shape, seed, settings or shard size); "
            "choose another --out folder (nothing was changed)."
        )
    return same and not validation_problems(ds)


def _collect_shards(plan: _Plan, missing: list[int], *, backend: str, address: str | None,
                    progress: Callable[[TrajectoryRecord], None] | None, command: str) -> None:
    """Collect the trajectories of the ``missing`` shards, writing each shard as soon as it is complete."""
    pending: dict[int, list[TrajectoryRecord]] = {k: [] for k in missing}
    shard_of = {i: k for k in missing for i in plan.ranges[k]}
    indices = [i for k in missing for i in plan.ranges[k]]
    for record in collect(plan.shape, plan.config, plan.sim_config, indices=indices, backend=backend,
                          address=address, progress=progress):
        k = shard_of[record.index]
        pending[k].append(record)
        if len(pending[k]) == len(plan.ranges[k]):
            write_dataset(plan.paths[k], plan.shape, pending.pop(k), seed=plan.config.seed,
                          sim_config=plan.sim_config.to_dict(), collect_config=plan.config.to_dict(),
                          command=command, overwrite=True)


def _finish(plan: _Plan, *, command: str, overwrite: bool) -> Path:
    """Write the manifest; for a one-file build merge the shards into ``out`` and drop the work folder."""
    write_manifest(plan.folder, plan.shape, plan.config, plan.sim_config, plan.paths)
    if not plan.single_file:
        return plan.folder
    merged = merge_datasets(plan.paths, plan.out, overwrite=overwrite, seed=plan.config.seed,
                            collect_config=plan.config.to_dict(), command=command)
    shutil.rmtree(plan.folder)
    return merged


def _remove_if_empty(plan: _Plan, created: list[Path]) -> None:
    """After a failure, remove a shard folder that holds no shard (a fresh one, or the private work folder),
    and the parent folders this build created for it."""
    folder = plan.folder
    if not folder.is_dir() or not (folder in created or plan.single_file):
        return
    if any(p.suffix == ".h5" for p in folder.iterdir()):
        return  # finished shards are kept: a rerun resumes from them
    shutil.rmtree(folder, ignore_errors=True)
    for parent in created[1:]:
        try:
            parent.rmdir()  # only while empty
        except OSError:
            return

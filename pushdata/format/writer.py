"""Writing pushdata HDF5 files (layout in :mod:`pushdata.format.schema`), atomically.

The file is written under a temporary name in the target folder and moved into place only when complete,
so a crash never leaves a file that looks complete, and an existing file is never overwritten unless asked.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable, Sequence
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from pushdata._version import __version__
from pushdata.errors import DatasetError
from pushdata.format import schema as S
from pushdata.format.records import TrajectoryRecord
from pushdata.planar import clouds_world
from pushdata.shapes.shape import Shape

__all__ = ["write_dataset", "make_readable"]


def write_dataset(
    path: str | Path,
    shape: Shape | Sequence[Shape],
    trajectories: Sequence[TrajectoryRecord],
    *,
    seed: int,
    sim_config: dict[str, Any],
    collect_config: dict[str, Any],
    command: str = "",
    overwrite: bool = False,
) -> Path:
    """Write trajectories to a new dataset file, atomically.

    Args:
        path: target ``.h5`` path; its folder is created if needed.
        shape: the pushed shape (its tables are stored in ``/shape``), or several shapes for a multi-shape file
            (schema 1.1: ``/shapes/<k>``; each record's ``shape_index`` says which it pushes).
        trajectories: the records, in build order.
        seed: the build's seed.
        sim_config: ``SimConfig.to_dict()`` of the simulator that made the data.
        collect_config: the collector's settings (``CollectConfig.to_dict()``).
        command: the shell command that built the file, for the dataset card.
        overwrite: replace an existing file (only once the new one is complete).

    Returns:
        The path written.
    """
    shapes = _check_shapes(shape, trajectories)
    path = _check_target(Path(path), overwrite)
    states, actions, offsets = _concatenate(trajectories)
    attrs = _root_attrs(shapes[0], seed=seed, sim_config=sim_config, collect_config=collect_config, command=command,
                        n_trajectories=len(trajectories), n_transitions=len(actions))
    if len(shapes) > 1:
        attrs.update(shape_name=f"{len(shapes)} shapes")

    def fill(f: h5py.File) -> None:
        f.attrs.update(attrs)
        _write_shape(f, shapes[0])
        if len(shapes) > 1:
            _write_shapes(f, shapes, trajectories)
        _write_trajectory_table(f, trajectories, offsets, multi_shape=len(shapes) > 1)
        _write_chunked(f, S.STATES, states)
        _write_chunked(f, S.ACTIONS, actions)
        _write_chunked(f, S.CLOUDS, _clouds(shapes, trajectories, offsets, states))
        for name in (S.STATES, S.ACTIONS, S.CLOUDS):
            f[name].attrs.update({key: _attr(value) for key, value in S.ARRAY_ATTRS[name].items()})

    _write_atomically(path, fill)
    return path


def _check_target(path: Path, overwrite: bool) -> Path:
    """Refuse an existing ``path`` (unless ``overwrite``) or one that is not a plain file; create its folder."""
    if path.exists() and not overwrite:
        raise DatasetError(f"{str(path)!r} already exists; choose another --out or pass --overwrite.")
    if path.exists() and not path.is_file():
        raise DatasetError(f"{str(path)!r} exists and is not a regular file; choose another --out.")
    path.parent.mkdir(parents=True, exist_ok=True)
    return path


def _root_attrs(shape: Shape, *, seed: int, sim_config: dict[str, Any], collect_config: dict[str, Any],
                command: str, n_trajectories: int, n_transitions: int) -> dict[str, Any]:
    """The root attributes (:data:`pushdata.format.schema.ROOT_ATTRS`), in their order."""
    return {
        "format": S.FORMAT_NAME,
        "schema_version": S.SCHEMA_VERSION,
        "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "package_version": __version__,
        "seed": int(seed),
        "command": command,
        "shape_name": shape.name,
        "shape": json.dumps(shape.to_dict()),
        "sim_config": json.dumps(sim_config, sort_keys=True),
        "collect_config": json.dumps(collect_config, sort_keys=True),
        "n_trajectories": n_trajectories,
        "n_transitions": n_transitions,
    }


def _check_shapes(shape: Shape | Sequence[Shape], trajectories: Sequence[TrajectoryRecord]) -> list[Shape]:
    """The file's shapes; every record's ``shape_index`` must name one, and a multi-shape file's clouds agree."""
    shapes = [shape] if isinstance(shape, Shape) else list(shape)
    if not shapes or len(shapes) > S.MAX_SHAPES:
        raise DatasetError(f"a dataset holds 1 to {S.MAX_SHAPES} shapes, got {len(shapes)}.")
    if len({s.name for s in shapes}) != len(shapes):
        raise DatasetError("the shapes of a multi-shape dataset need distinct names.")
    if len({s.n_cloud for s in shapes}) != 1:
        raise DatasetError("the shapes of a multi-shape dataset need clouds of one size (n_cloud).")
    bad = sorted({t.shape_index for t in trajectories if not 0 <= t.shape_index < len(shapes)})
    if bad:
        raise DatasetError(f"trajectories name shapes {bad[:3]} but the dataset holds {len(shapes)}.")
    return shapes


def _clouds(shapes: Sequence[Shape], trajectories: Sequence[TrajectoryRecord], offsets: np.ndarray,
            states: np.ndarray) -> np.ndarray:
    """World-frame clouds of every state, each of its trajectory's shape, float32."""
    if len(shapes) == 1:
        return clouds_world(shapes[0].cloud_body, states).astype(np.float32)
    out = np.empty((len(states), shapes[0].n_cloud, 2), dtype=np.float32)
    for k, record in enumerate(trajectories):
        lo, hi = int(offsets[k]), int(offsets[k + 1])
        out[lo:hi] = clouds_world(shapes[record.shape_index].cloud_body, states[lo:hi])
    return out


def _write_shapes(f: h5py.File, shapes: Sequence[Shape], trajectories: Sequence[TrajectoryRecord]) -> None:
    """Schema 1.1: ``/shapes/<k>`` per shape and ``/trajectories/shape_index`` (written with the table)."""
    group = f.create_group(S.SHAPES_GROUP)
    for k, shape in enumerate(shapes):
        _fill_shape_group(group.create_group(f"{k:04d}"), shape)
        group[f"{k:04d}"].attrs["shape"] = json.dumps(shape.to_dict())


def _write_shape(f: h5py.File, shape: Shape) -> None:
    """``/shape``: the polygon and the tables derived from it, with the physical constants as attributes."""
    _fill_shape_group(f.create_group(S.SHAPE_GROUP), shape)


def _fill_shape_group(group: h5py.Group, shape: Shape) -> None:
    group.attrs.update({"thickness": shape.thickness, "mass": shape.mass, "friction": shape.friction})
    group["polygon_body"] = shape.polygon_body
    group["perimeter_points_body"] = shape.perimeter_points_body
    group["perimeter_normals_body"] = shape.perimeter_normals_body
    group["reachable"] = shape.reachable.astype(np.uint8)
    group["cloud_body"] = shape.cloud_body


def _write_trajectory_table(f: h5py.File, trajectories: Sequence[TrajectoryRecord], offsets: np.ndarray, *,
                            multi_shape: bool) -> None:
    """``/trajectories``: state offsets, status, seed and build index of every trajectory (and its shape)."""
    traj = f.create_group(S.TRAJ_GROUP)
    traj[S.STATE_OFFSETS] = offsets
    traj[S.STATUS] = np.array([t.status for t in trajectories], dtype=S.STATUS_DTYPE)
    traj[S.TRAJ_SEED] = np.array([t.seed for t in trajectories], dtype=np.uint64)
    traj[S.TRAJ_INDEX] = np.array([t.index for t in trajectories], dtype=np.int64)
    if multi_shape:
        traj[S.TRAJ_SHAPE] = np.array([t.shape_index for t in trajectories], dtype=np.int32)


def _attr(value: str | tuple[str, ...]) -> Any:
    """An attribute value for h5py: a string, or a list of strings as a variable-length string array."""
    return value if isinstance(value, str) else np.array(value, dtype=h5py.string_dtype())


def _write_atomically(path: Path, fill: Callable[[h5py.File], None]) -> None:
    """Write a new HDF5 file with ``fill`` under a temporary name beside ``path``, sync it, move it into place."""
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent)
    os.close(fd)
    try:
        with h5py.File(tmp_name, "w") as f:
            fill(f)
            f.flush()
        with open(tmp_name, "rb") as handle:
            os.fsync(handle.fileno())
        make_readable(tmp_name)
        os.replace(tmp_name, path)
    finally:
        if os.path.exists(tmp_name):
            os.unlink(tmp_name)


def make_readable(path: str | Path) -> None:
    """Give a file made by ``mkstemp`` (mode 0600) the permissions of an ordinary new file (0666 & ~umask)."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(path, 0o666 & ~umask)


def _concatenate(trajectories: Sequence[TrajectoryRecord]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    lengths = []
    for t in trajectories:
        states, actions = np.asarray(t.states), np.asarray(t.actions)
        if states.ndim != 2 or states.shape[1] != 3 or len(states) < 1:
            raise DatasetError(f"trajectory {t.index}: states must be (T+1, 3), got {states.shape}.")
        if actions.shape != (len(states) - 1, 3):
            raise DatasetError(f"trajectory {t.index}: actions must be ({len(states) - 1}, 3), got {actions.shape}.")
        lengths.append(len(states))
    offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
    if not trajectories:
        return np.zeros((0, 3)), np.zeros((0, 3)), offsets
    states = np.concatenate([np.asarray(t.states, dtype=np.float64) for t in trajectories])
    actions = np.concatenate([np.asarray(t.actions, dtype=np.float64).reshape(-1, 3) for t in trajectories])
    if not (np.isfinite(states).all() and np.isfinite(actions).all()):
        raise DatasetError("refusing to write NaN or infinite states/actions; the simulator misbehaved.")
    return states, actions, offsets


def _write_chunked(f: h5py.File, name: str, data: np.ndarray) -> None:
    rows = max(1, min(len(data), max(1, 2**18 // max(1, data[0].nbytes if len(data) else 1))))
    f.create_dataset(
        name, data=data, chunks=(rows, *data.shape[1:]) if len(data) else None,
        compression=S.COMPRESSION if len(data) else None,
        compression_opts=S.COMPRESSION_LEVEL if len(data) else None, shuffle=bool(len(data)),
    )

"""Upgrading dataset files written with an older schema major version.

Schema ``0.x`` is the pre-release layout, the flat tuple list of the paper: one row per transition in
``/transitions/{x_t, u_t, x_t1, cloud_t, cloud_t1, trajectory}`` with every state and cloud stored twice,
and the shape as a JSON attribute. :func:`upgrade_file` reads such a file and writes a new ``1.x`` file beside
it (the old file is never modified). Each major version has one reader in ``_READERS``; a future 2.0 adds
one for 1.x.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from pushdata.errors import DatasetError, SchemaVersionError
from pushdata.format import schema as S
from pushdata.format.records import TrajectoryRecord
from pushdata.format.writer import write_dataset
from pushdata.shapes.shape import Shape

__all__ = ["upgrade_file"]


def _read_v0(f: h5py.File) -> tuple[Shape, list[TrajectoryRecord], dict[str, Any]]:
    group = f["transitions"]
    x_t, u_t, x_t1 = group["x_t"][()], group["u_t"][()], group["x_t1"][()]
    trajectory = group["trajectory"][()]
    shape = Shape.from_dict(json.loads(f.attrs["shape"]))
    records = []
    for k in np.unique(trajectory):
        rows = np.flatnonzero(trajectory == k)
        states = np.vstack([x_t[rows[:1]], x_t1[rows]])
        if not np.allclose(states[1:-1], x_t[rows[1:]]):
            raise DatasetError(f"trajectory {int(k)}: consecutive transitions do not chain (x_t1 != next x_t).")
        records.append(TrajectoryRecord(states, u_t[rows], S.STATUS_OK, 0, int(k)))
    meta = {"seed": int(f.attrs.get("seed", 0)), "sim_config": json.loads(f.attrs.get("sim_config", "{}"))}
    return shape, records, meta


_READERS: dict[int, Callable[[h5py.File], tuple[Shape, list[TrajectoryRecord], dict[str, Any]]]] = {0: _read_v0}


def upgrade_file(path: str | Path, out: str | Path | None = None, *, overwrite: bool = False) -> Path:
    """Convert an old-schema file to the current schema; returns the new file's path.

    Args:
        path: the old file (left untouched).
        out: the new file (default: ``<stem>.v1.h5`` beside the old one).
        overwrite: replace ``out`` if it exists.
    """
    path = Path(path)
    out = Path(out) if out else path.with_name(f"{path.stem}.v{S.parse_version(S.SCHEMA_VERSION)[0]}.h5")
    try:
        with h5py.File(path, "r") as f:
            version = f.attrs.get("schema_version", "")
            version = version.decode() if isinstance(version, bytes) else str(version)
            major = S.parse_version(version)[0]
            if major == S.parse_version(S.SCHEMA_VERSION)[0]:
                raise SchemaVersionError(f"{str(path)!r} already uses schema {version}; nothing to upgrade.")
            if major not in _READERS:
                raise SchemaVersionError(f"{str(path)!r}: no upgrade path from schema {version}.")
            shape, records, meta = _READERS[major](f)
    except (OSError, KeyError, ValueError, TypeError) as exc:
        raise DatasetError(f"{str(path)!r} could not be read as an old pushdata file ({exc}).") from exc
    return write_dataset(out, shape, records, seed=meta["seed"], sim_config=meta["sim_config"],
                         collect_config={"upgraded_from": str(path), "from_schema": version},
                         command=f"pushctl dataset upgrade {path}", overwrite=overwrite)

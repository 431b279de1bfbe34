"""Upgrading dataset files written with an older schema major version.

Schema ``0.x`` is the pre-release layout, the flat tuple list of the paper: one row per transition in
``/transitions/{x_t, u_t, x_t1, cloud_t, cloud_t1, trajectory}`` with every state and cloud stored twice,
and the shape as a JSON attribute. :func:`upgrade_file` reads such a file and writes a new ``1.x`` file beside
it (the old file is never modified). Each major version has one reader in ``_READERS``; a future 2.0 adds
one for 1.x.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from pushdata.errors import DatasetError, PushctlError, SchemaVersionError
from pushdata.format import schema as S
from pushdata.format.reader import Dataset
from pushdata.format.records import TrajectoryRecord
from pushdata.format.validate import validation_problems
from pushdata.format.writer import write_dataset
from pushdata.shapes.shape import Shape
from pushdata.sim.config import SimConfig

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
    sim_config = json.loads(f.attrs.get("sim_config", "{}"))
    try:
        SimConfig.from_dict(sim_config)
    except PushctlError as exc:
        raise DatasetError(f"its sim_config attribute is not a simulator configuration ({exc})") from exc
    meta = {"seed": int(f.attrs.get("seed", 0)), "sim_config": sim_config}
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
    if out.exists() and not overwrite:
        raise DatasetError(f"{str(out)!r} already exists; choose another --out or pass --overwrite.")
    if not path.is_file():
        raise DatasetError(f"dataset {str(path)!r} does not exist.")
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
    except SchemaVersionError:
        raise
    except (PushctlError, OSError, KeyError, ValueError, TypeError, IndexError, RecursionError) as exc:
        raise DatasetError(f"{str(path)!r} could not be converted ({type(exc).__name__}: {exc}); "
                           "nothing was written.") from exc
    return _write_validated(out, shape, records, meta, source=path, version=version)


def _write_validated(out: Path, shape: Shape, records: list[TrajectoryRecord], meta: dict[str, Any], *,
                     source: Path, version: str) -> Path:
    """Write the converted file under a temporary name, validate it as any reader would, then move it to
    ``out``; a conversion that fails validation writes nothing."""
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.upgrade.h5")
    try:
        write_dataset(tmp, shape, records, seed=meta["seed"], sim_config=meta["sim_config"],
                      collect_config={"upgraded_from": str(source), "from_schema": version},
                      command=f"pushctl dataset upgrade {source}", overwrite=True)
        problems = validation_problems(Dataset(tmp, validate=False))
        if problems:
            listed = "; ".join(problems[:2]) + (f"; and {len(problems) - 2} more" if len(problems) > 2 else "")
            raise DatasetError(f"{str(source)!r} cannot be upgraded: the converted data would be invalid "
                               f"({listed}); nothing was written.")
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
    return out

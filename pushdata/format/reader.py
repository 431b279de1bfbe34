"""Reading one pushdata HDF5 file (layout in :mod:`pushdata.format.schema`).

Opening checks the format name and schema version, and (by default) validates shapes, dtypes, finiteness
and bounds (:mod:`pushdata.format.validate`); every problem becomes a :class:`~pushdata.errors.DatasetError`.
Metadata and small arrays are read on opening, point clouds on demand.
"""

from __future__ import annotations

import hashlib
import json
import math
from functools import cached_property
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from pushdata.errors import DatasetError, PushctlError, SchemaVersionError
from pushdata.format import schema as S
from pushdata.format.records import Transitions, iter_transition_batches
from pushdata.format.validate import validation_problems
from pushdata.planar import body_to_world, wrap_angle
from pushdata.shapes.shape import Shape

__all__ = ["Dataset"]


class Dataset:
    """An opened dataset: metadata and small arrays in memory, point clouds read on demand.

    Attributes:
        path, schema_version, created, package_version, seed, command, shape (a rebuilt :class:`Shape`),
        sim_config and collect_config (dicts), state_offsets ``(n_traj+1,)``, status ``(n_traj,)`` str,
        trajectory_seed, trajectory_index ``(n_traj,)``, states ``(n_states, 3)``, actions ``(n_transitions, 3)``,
        array_attrs (schema 1.2: ``{"states": {"columns": (...), "units": (...), "frame": ..., "axes": (...)},
        ...}`` as stored; empty dicts for older files).
    """

    def __init__(self, path: str | Path, *, validate: bool = True) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            raise DatasetError(f"dataset {str(self.path)!r} does not exist; build one with `pushctl dataset build`.")
        try:
            with h5py.File(self.path, "r") as f:
                self._read(f)
        except (DatasetError, SchemaVersionError):
            raise
        except PushctlError as exc:  # a bad shape or config inside the file: say which file
            raise DatasetError(f"{str(self.path)!r}: {exc}") from exc
        except (OSError, KeyError, ValueError, TypeError, AttributeError, RecursionError, OverflowError) as exc:
            raise DatasetError(
                f"{str(self.path)!r} is truncated, corrupt or not a pushdata file ({type(exc).__name__}: {exc}); "
                "rebuild it with `pushctl dataset build`."
            ) from exc
        if validate:
            problems = validation_problems(self)
            if problems:
                listed = "; ".join(problems[:3]) + (f"; and {len(problems) - 3} more" if len(problems) > 3 else "")
                raise DatasetError(f"{str(self.path)!r} failed validation: {listed}. "
                                   "Run `pushctl dataset validate` for the full list.")

    def _read(self, f: h5py.File) -> None:
        attrs = dict(f.attrs)
        fmt = _text(attrs.get("format", ""))
        if fmt != S.FORMAT_NAME:
            raise DatasetError(f"{str(self.path)!r} is not a pushdata file (format attribute {fmt!r}).")
        version = _text(attrs.get("schema_version", ""))
        try:
            major, minor, _ = S.parse_version(version)
        except ValueError as exc:
            raise DatasetError(f"{str(self.path)!r}: bad schema_version attribute {version!r}.") from exc
        own_major, own_minor, _ = S.parse_version(S.SCHEMA_VERSION)
        if major > own_major or (major == own_major and minor > own_minor):
            raise SchemaVersionError(
                f"{str(self.path)!r} uses schema {version}, newer than this pushctl reads ({S.SCHEMA_VERSION}); "
                "upgrade pushctl (pip install -U pushctl)."
            )
        if major < own_major:
            raise SchemaVersionError(
                f"{str(self.path)!r} uses the old schema {version}; convert it with "
                f"`pushctl dataset upgrade {self.path}` (writes a new file, keeps the old one)."
            )
        self.schema_version = version
        self.attrs = {k: _text(v) if isinstance(v, (bytes, str)) else v for k, v in attrs.items()}
        self.created = _text(attrs["created"])
        self.package_version = _text(attrs["package_version"])
        self.seed = int(attrs["seed"])
        self.command = _text(attrs.get("command", ""))
        self.sim_config = _json_object(attrs["sim_config"], "sim_config", self.path)
        self.collect_config = _json_object(attrs["collect_config"], "collect_config", self.path)
        self.shape = Shape.from_dict(_json_object(attrs["shape"], "shape", self.path))
        self.stored_shape_tables = {name: _bounded(f, f"{S.SHAPE_GROUP}/{name}")[()] for name in S.SHAPE_DATASETS}
        self.state_offsets = _bounded(f, f"{S.TRAJ_GROUP}/{S.STATE_OFFSETS}")[()]
        self.status = np.array([_text(s) for s in _bounded(f, f"{S.TRAJ_GROUP}/{S.STATUS}")[()]], dtype=object)
        self.trajectory_seed = _bounded(f, f"{S.TRAJ_GROUP}/{S.TRAJ_SEED}")[()]
        self.trajectory_index = _bounded(f, f"{S.TRAJ_GROUP}/{S.TRAJ_INDEX}")[()]
        self.shapes, self.trajectory_shape = self._read_shapes(f)
        states, actions, clouds = (_bounded(f, name) for name in (S.STATES, S.ACTIONS, S.CLOUDS))
        self.states_shape, self.states_dtype = states.shape, states.dtype
        self.actions_shape, self.actions_dtype = actions.shape, actions.dtype
        self.cloud_shape = clouds.shape
        self.cloud_dtype = clouds.dtype
        self.array_attrs = {name: {key: _attr_value(array.attrs[key]) for key in S.ARRAY_ATTR_NAMES
                                   if key in array.attrs}
                            for name, array in ((S.STATES, states), (S.ACTIONS, actions), (S.CLOUDS, clouds))}
        self.declared_counts = (int(attrs["n_trajectories"]), int(attrs["n_transitions"]))

    def _read_shapes(self, f: h5py.File) -> tuple[list[Shape], np.ndarray]:
        """All shapes (schema 1.1 multi-shape files: ``/shapes``) and each trajectory's shape number."""
        if S.SHAPES_GROUP not in f:
            return [self.shape], np.zeros(max(len(self.state_offsets) - 1, 0), dtype=np.int64)
        group = f[S.SHAPES_GROUP]
        names = sorted(group)
        if not 1 <= len(names) <= S.MAX_SHAPES or names != [f"{k:04d}" for k in range(len(names))]:
            raise DatasetError(f"{str(self.path)!r}: /{S.SHAPES_GROUP} must hold groups 0000..{len(names) - 1:04d} "
                               f"(at most {S.MAX_SHAPES}); rebuild the file.")
        shapes = [Shape.from_dict(_json_object(group[name].attrs["shape"], f"/shapes/{name} shape", self.path))
                  for name in names]
        index = _bounded(f, f"{S.TRAJ_GROUP}/{S.TRAJ_SHAPE}")[()].astype(np.int64)
        if index.ndim != 1 or (len(index) and (index.min() < 0 or index.max() >= len(shapes))):
            raise DatasetError(f"{str(self.path)!r}: /{S.TRAJ_GROUP}/{S.TRAJ_SHAPE} must name shapes 0..."
                               f"{len(shapes) - 1}; rebuild the file.")
        return shapes, index

    @property
    def multi_shape(self) -> bool:
        """True for a schema-1.1 file holding trajectories of several shapes (see :attr:`shapes`)."""
        return len(self.shapes) > 1

    # ------------------------------------------------------------------ arrays, read on first use
    @cached_property
    def states(self) -> np.ndarray:
        """All states ``(n_states, 3)``: world ``[x, y, theta]`` in m and rad."""
        return self._read_array(S.STATES)

    @cached_property
    def actions(self) -> np.ndarray:
        """All actions ``(n_transitions, 3)``: ``[p, phi, l]``."""
        return self._read_array(S.ACTIONS)

    def _read_array(self, name: str) -> np.ndarray:
        try:
            with h5py.File(self.path, "r") as f:
                return _bounded(f, name)[()]
        except (OSError, KeyError, ValueError, TypeError, AttributeError) as exc:
            raise DatasetError(f"{str(self.path)!r}: cannot read /{name} ({exc}); the file is damaged, rebuild it "
                               "with `pushctl dataset build`.") from exc

    @property
    def shards(self) -> list[Dataset]:
        """The files behind this dataset: ``[self]`` (see :class:`~pushdata.format.protocol.DatasetLike`)."""
        return [self]

    # ------------------------------------------------------------------ sizes
    @property
    def n_trajectories(self) -> int:
        """Number of trajectories, failed ones included."""
        return len(self.state_offsets) - 1

    @property
    def n_transitions(self) -> int:
        """Number of stored (valid) transitions."""
        return int(self.actions_shape[0])

    @property
    def n_failed(self) -> int:
        """Trajectories that a simulator failure ended early."""
        return int((self.status != S.STATUS_OK).sum())

    @cached_property
    def sha256(self) -> str:
        """SHA-256 (hex) of the file's bytes."""
        digest = hashlib.sha256()
        with open(self.path, "rb") as handle:
            for block in iter(lambda: handle.read(1 << 20), b""):
                digest.update(block)
        return digest.hexdigest()

    # ------------------------------------------------------------------ indices
    @cached_property
    def _transition_index(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """State index, trajectory number and step of every transition (all ``(n_transitions,)``)."""
        lengths = np.diff(self.state_offsets) - 1
        trajectory = np.repeat(np.arange(self.n_trajectories), lengths)
        start = np.repeat(self.state_offsets[:-1], lengths)
        step = np.arange(len(trajectory)) - np.repeat(np.cumsum(lengths) - lengths, lengths)
        return start + step, trajectory, step

    def transitions(self, *, clouds: bool = False) -> Transitions:
        """All transitions as flat arrays; ``trajectory`` holds each row's trajectory index in the build."""
        state_index, trajectory, step = self._transition_index
        cloud = next_cloud = None
        if clouds:
            all_clouds = self.read_clouds()
            cloud, next_cloud = all_clouds[state_index], all_clouds[state_index + 1]
        return Transitions(
            state=self.states[state_index],
            action=self.actions,
            next_state=self.states[state_index + 1],
            trajectory=self.trajectory_index[trajectory].astype(np.int64),
            step=step.astype(np.int64),
            cloud=cloud,
            next_cloud=next_cloud,
            shape_index=self.trajectory_shape[trajectory] if len(self.trajectory_shape) == self.n_trajectories
            else np.zeros(len(trajectory), dtype=np.int64),
        )

    def iter_batches(self, batch_size: int = 4096, *, clouds: bool = False, shuffle: bool = False,
                     seed: int = 0) -> Any:
        """Yield :class:`Transitions` batches of ``batch_size`` rows (seeded shuffle when asked)."""
        return iter_transition_batches(self, batch_size, clouds, np.random.default_rng(seed) if shuffle else None)

    def read_clouds(self) -> np.ndarray:
        """The stored world-frame clouds of every state, ``(n_states, N, 2)`` float32."""
        return self._read_array(S.CLOUDS)

    def trajectory(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """States ``(T+1, 3)`` and actions ``(T, 3)`` of the ``k``-th trajectory in the file."""
        if not 0 <= k < self.n_trajectories:
            raise DatasetError(f"trajectory {k} out of range [0, {self.n_trajectories}).")
        lo, hi = int(self.state_offsets[k]), int(self.state_offsets[k + 1])
        return self.states[lo:hi], self.actions[lo - k : hi - k - 1]

    def push_points_world(self) -> np.ndarray:
        """World-frame perimeter point ``p^W`` of every transition's action, ``(n_transitions, 2)`` m."""
        t = self.transitions()
        p = self.actions[:, 0].astype(np.int64)
        if not self.multi_shape:
            return body_to_world(self.shape.perimeter_points_body[p], t.state)
        points = np.empty((len(p), 2))
        for k, shape in enumerate(self.shapes):
            rows = t.shape_index == k
            points[rows] = body_to_world(shape.perimeter_points_body[p[rows]], t.state[rows])
        return points

    # ------------------------------------------------------------------ views
    def to_pandas(self, *, clouds: bool = False) -> Any:
        """One row per transition, columns named after the paper's symbols.

        Columns: ``trajectory, step, x, y, theta, p, phi, l, next_x, next_y, next_theta, p_x_W, p_y_W``
        (world frame, m and rad; ``p`` int); a multi-shape file starts with a ``shape`` column (its name). With
        ``clouds=True`` also ``cloud`` and ``next_cloud`` holding ``(N, 2)`` arrays.
        """
        import pandas as pd

        t = self.transitions(clouds=clouds)
        push = self.push_points_world()
        frame = pd.DataFrame({
            "trajectory": t.trajectory, "step": t.step,
            "x": t.state[:, 0], "y": t.state[:, 1], "theta": t.state[:, 2],
            "p": t.action[:, 0].astype(np.int64), "phi": t.action[:, 1], "l": t.action[:, 2],
            "next_x": t.next_state[:, 0], "next_y": t.next_state[:, 1], "next_theta": t.next_state[:, 2],
            "p_x_W": push[:, 0], "p_y_W": push[:, 1],
        })
        if self.multi_shape and t.shape_index is not None:  # schema 1.1: which shape each row pushes
            frame.insert(0, "shape", pd.Categorical.from_codes(t.shape_index, [s.name for s in self.shapes]))
        if t.cloud is not None and t.next_cloud is not None:
            frame["cloud"] = list(t.cloud)
            frame["next_cloud"] = list(t.next_cloud)
        return frame

    def validation_problems(self) -> list[str]:
        """Every validation problem of the file (empty when valid); see :mod:`pushdata.format.validate`."""
        return validation_problems(self)

    def summary(self) -> dict[str, Any]:
        """A readable summary (what ``pushctl dataset info`` prints)."""
        moved = self.transitions()
        displacement = np.linalg.norm(moved.next_state[:, :2] - moved.state[:, :2], axis=1)
        failures: dict[str, int] = {}
        for s in self.status:
            if s != S.STATUS_OK:
                failures[s] = failures.get(s, 0) + 1
        return {
            "path": str(self.path),
            "schema_version": self.schema_version,
            "created": self.created,
            "package_version": self.package_version,
            **({"shape": f"{len(self.shapes)} shapes: " + ", ".join(s.name for s in self.shapes[:3])
                + (", ..." if len(self.shapes) > 3 else "")} if self.multi_shape else
               {"shape": self.shape.name, "n_perimeter": self.shape.n_perimeter,
                "reachable_points": int(self.shape.reachable.sum()), "n_cloud": self.shape.n_cloud}),
            "trajectories": self.n_trajectories,
            "transitions": self.n_transitions,
            "failed_trajectories": failures,
            "seed": self.seed,
            "command": self.command,
            "mean_displacement_m": float(displacement.mean()) if len(displacement) else 0.0,
            "mean_rotation_rad": float(np.abs(wrap_angle(moved.next_state[:, 2] - moved.state[:, 2])).mean())
            if len(displacement) else 0.0,
            "file_size_bytes": self.path.stat().st_size,
        }

    def __repr__(self) -> str:
        shape = f"shapes={len(self.shapes)}" if self.multi_shape else f"shape={self.shape.name!r}"
        return (f"Dataset({str(self.path)!r}, {shape}, trajectories={self.n_trajectories}, "
                f"transitions={self.n_transitions}, schema={self.schema_version})")


MAX_EXPANSION = 1024
"""Largest ratio of an array's size in memory to the bytes the file stores for it (gzip shrinks the
densest real data by far less); beyond it the array is refused before it is read."""
_SMALL_ARRAY_BYTES = 1 << 20


def _bounded(f: h5py.File, name: str) -> h5py.Dataset:
    """The HDF5 dataset ``name``, refused when its declared size cannot be backed by the bytes stored.

    A forged or damaged header can declare a huge array in a tiny (sparse) file; reading it would allocate
    the declared size. Arrays up to 1 MiB are always accepted.
    """
    obj = f[name]
    if not isinstance(obj, h5py.Dataset):
        raise DatasetError(f"{str(f.filename)!r}: /{name} is a {type(obj).__name__}, not an array.")
    nbytes = math.prod(obj.shape or (1,)) * obj.dtype.itemsize
    stored = obj.id.get_storage_size()
    if nbytes > _SMALL_ARRAY_BYTES and nbytes > MAX_EXPANSION * stored:
        raise DatasetError(
            f"{str(f.filename)!r}: /{name} declares shape {tuple(obj.shape)} ({nbytes / 1e9:.3g} GB) but the file "
            f"stores only {stored} bytes for it (limit: {MAX_EXPANSION}x); the file is damaged or forged, "
            "nothing was read. Rebuild it with `pushctl dataset build`."
        )
    return obj


def _json_object(value: Any, name: str, path: Path) -> dict[str, Any]:
    """A root attribute holding a JSON object (dict); anything else raises :class:`DatasetError`."""
    where = f"{str(path)!r}: the {name!r} attribute"
    try:
        data = json.loads(_text(value))
    except RecursionError as exc:
        raise DatasetError(f"{where} is nested too deeply to be JSON written by pushctl.") from exc
    except ValueError as exc:
        raise DatasetError(f"{where} is not valid JSON ({exc}).") from exc
    if not isinstance(data, dict):
        raise DatasetError(f"{where} must be a JSON object, got {type(data).__name__} ({_text(value)[:40]!r}); "
                           "the file was edited or damaged.")
    return data


def _attr_value(value: Any) -> str | tuple[str, ...]:
    """A column attribute (schema 1.2) as a string or a tuple of strings, whatever h5py returned."""
    if isinstance(value, (bytes, str)):
        return _text(value)
    return tuple(_text(v) for v in np.asarray(value).reshape(-1))


def _text(value: Any) -> str:
    return value.decode() if isinstance(value, bytes) else str(value)


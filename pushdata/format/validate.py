"""Validation of an opened dataset: shapes, dtypes, finiteness, bounds and internal consistency.

:func:`validation_problems` lists every problem it finds as a readable sentence; an empty list means the
file is valid. ``pushctl dataset validate FILE`` prints the list.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pushdata.errors import DatasetError, PushctlError
from pushdata.format import schema as S
from pushdata.format.protocol import DatasetFile
from pushdata.planar import clouds_world
from pushdata.shapes.shape import builtin_mismatch
from pushdata.sim.config import ActionBounds, SimConfig

__all__ = ["validation_problems", "CLOUD_TOLERANCE_M"]

CLOUD_TOLERANCE_M = 1e-4
"""Largest allowed distance (m) between a stored cloud point and the body cloud moved by the stored state."""


def validation_problems(ds: DatasetFile) -> list[str]:
    """Every problem found in ``ds`` (empty when valid)."""
    problems: list[str] = []
    problems += _structure_problems(ds)
    if problems:  # indices are meaningless when the structure is broken
        return problems
    problems += _metadata_problems(ds)
    problems += _array_attr_problems(ds)
    problems += _shape_problems(ds)
    problems += _value_problems(ds)
    if not problems:
        problems += _cloud_problems(ds)
    return problems


def _structure_problems(ds: DatasetFile) -> list[str]:
    out: list[str] = []
    offsets = ds.state_offsets
    states_shape, actions_shape = tuple(ds.states_shape), tuple(ds.actions_shape)
    if ds.states_dtype != np.float64 or len(states_shape) != 2 or states_shape[1:] != (3,):
        out.append(f"/states must be (n, 3) float64, got {states_shape} {ds.states_dtype}")
        return out
    if ds.actions_dtype != np.float64 or len(actions_shape) != 2 or actions_shape[1:] != (3,):
        out.append(f"/actions must be (n, 3) float64, got {actions_shape} {ds.actions_dtype}")
        return out
    n_states, n_actions = states_shape[0], actions_shape[0]
    if offsets.dtype.kind not in "iu":
        out.append(f"/trajectories/state_offsets must be integers, got {offsets.dtype}")
    elif offsets.ndim != 1 or len(offsets) < 1 or offsets[0] != 0:
        out.append("/trajectories/state_offsets must start at 0")
    elif (np.diff(offsets) < 1).any():
        out.append("/trajectories/state_offsets must increase by at least 1 per trajectory")
    elif offsets[-1] != n_states:
        out.append(f"/trajectories/state_offsets ends at {offsets[-1]} but there are {n_states} states")
    n_traj = len(offsets) - 1
    if n_actions != n_states - n_traj:
        out.append(f"{n_actions} actions for {n_states} states in {n_traj} trajectories "
                   f"(expected {n_states - n_traj})")
    for name, arr in (("status", ds.status), ("seed", ds.trajectory_seed), ("index", ds.trajectory_index)):
        if len(arr) != n_traj:
            out.append(f"/trajectories/{name} has {len(arr)} entries for {n_traj} trajectories")
    if ds.declared_counts != (n_traj, n_actions):
        out.append(f"root attributes declare {ds.declared_counts[0]} trajectories and {ds.declared_counts[1]} "
                   f"transitions, the data holds {n_traj} and {n_actions}")
    expected_cloud = (n_states, ds.shape.n_cloud, 2)
    if tuple(ds.cloud_shape) != expected_cloud or ds.cloud_dtype != np.float32:
        out.append(f"/clouds must be {expected_cloud} float32, got {tuple(ds.cloud_shape)} {ds.cloud_dtype}")
    return out


def _metadata_problems(ds: DatasetFile) -> list[str]:
    out = []
    shapes = _shapes(ds)
    expected_name = ds.shape.name if len(shapes) == 1 else f"{len(shapes)} shapes"
    stored_name = getattr(ds, "attrs", {}).get("shape_name", expected_name)
    if stored_name != expected_name:
        out.append(f"the shape_name attribute {stored_name!r} differs from the shape's name {expected_name!r}")
    for shape in shapes:
        reserved = builtin_mismatch(shape)
        if reserved:
            out.append(reserved)
    try:
        SimConfig.from_dict(ds.sim_config)
    except PushctlError as exc:
        out.append(f"the sim_config attribute is not a simulator configuration ({exc})")
    return out


def _array_attr_problems(ds: DatasetFile) -> list[str]:
    """Schema 1.2: the column attributes of /states, /actions, /clouds match :data:`~pushdata.format.schema.ARRAY_ATTRS`
    where present; from 1.2 on they must be present (older files lack them and are valid without)."""
    out = []
    stored_all = getattr(ds, "array_attrs", {})
    try:
        required = S.parse_version(str(getattr(ds, "schema_version", "1.0.0"))) >= S.parse_version(S.ARRAY_ATTRS_SINCE)
    except ValueError:
        required = False
    for name, expected_attrs in S.ARRAY_ATTRS.items():
        stored = stored_all.get(name, {})
        for key, expected in expected_attrs.items():
            if key not in stored:
                if required:
                    out.append(f"/{name} lacks its {key!r} attribute (schema 1.2 writes {expected!r})")
            elif stored[key] != expected:
                out.append(f"/{name} attribute {key!r} is {stored[key]!r}, expected {expected!r}")
    return out


def _shapes(ds: DatasetFile) -> list[Any]:
    """The file's shapes (schema 1.1 files may hold several; older ones one)."""
    return list(getattr(ds, "shapes", None) or [ds.shape])


def _per_row_shape(ds: DatasetFile, *, states: bool) -> np.ndarray:
    """The shape number of every state (``states``) or every action, from the trajectories' shapes."""
    offsets = np.asarray(ds.state_offsets, dtype=np.int64)
    lengths = np.diff(offsets) - (0 if states else 1)
    per_trajectory = np.asarray(getattr(ds, "trajectory_shape", np.zeros(len(lengths))), dtype=np.int64)
    return np.repeat(per_trajectory, lengths)


def _bounds(ds: DatasetFile) -> ActionBounds:
    """The action bounds the file's simulator used (the defaults when its sim_config is unreadable)."""
    try:
        return SimConfig.from_dict(ds.sim_config).bounds
    except PushctlError:
        return ActionBounds()


def _shape_problems(ds: DatasetFile) -> list[str]:
    out = []
    rebuilt = {
        "polygon_body": ds.shape.polygon_body,
        "perimeter_points_body": ds.shape.perimeter_points_body,
        "perimeter_normals_body": ds.shape.perimeter_normals_body,
        "reachable": ds.shape.reachable.astype(np.uint8),
        "cloud_body": ds.shape.cloud_body,
    }
    for name, expected in rebuilt.items():
        stored = ds.stored_shape_tables[name]
        if stored.shape != expected.shape or not np.allclose(stored, expected, atol=1e-9):
            out.append(f"/shape/{name} does not match the shape described in the 'shape' attribute "
                       "(was the file edited by hand?)")
    return out


def _value_problems(ds: DatasetFile) -> list[str]:
    out = []
    try:
        states, actions = ds.states, ds.actions
    except DatasetError as exc:
        return [str(exc)]
    if not np.isfinite(states).all():
        out.append(f"/states holds {int((~np.isfinite(states)).sum())} NaN or infinite values")
    if not np.isfinite(actions).all():
        out.append(f"/actions holds {int((~np.isfinite(actions)).sum())} NaN or infinite values")
        return out
    theta = states[:, 2]
    if ((theta <= -np.pi - 1e-9) | (theta > np.pi + 1e-9)).any():
        out.append("/states theta must be wrapped to (-pi, pi]")
    p, phi, length = actions[:, 0], actions[:, 1], actions[:, 2]
    shapes, row_shape = _shapes(ds), _per_row_shape(ds, states=False)
    if (p != np.round(p)).any():
        out.append("/actions p must be integer-valued")
    for k, shape in enumerate(shapes):
        p_k = p[row_shape == k] if len(shapes) > 1 else p
        n_p, which = shape.n_perimeter, f" of shape {shape.name!r}" if len(shapes) > 1 else ""
        if (p_k != np.round(p_k)).any() or not len(p_k):
            continue
        if ((p_k < 0) | (p_k >= n_p)).any():
            out.append(f"/actions p{which} must lie in [0, {n_p - 1}], found {p_k.min():.0f}..{p_k.max():.0f}")
        elif not shape.reachable[p_k.astype(np.int64)].all():
            out.append(f"/actions{which} use perimeter points marked unreachable")
    bounds = _bounds(ds)
    max_phi, max_l, min_l = bounds.max_phi, bounds.max_push_length, bounds.min_push_length
    if (np.abs(phi) > max_phi + 1e-9).any():
        out.append(f"/actions phi must lie within +-{max_phi:.4f} rad, found up to {np.abs(phi).max():.4f}")
    if ((length < min_l - 1e-9) | (length > max_l + 1e-9)).any():
        out.append(f"/actions l must lie in [{min_l}, {max_l}] m, found {length.min():.4f}..{length.max():.4f}")
    bad_status = sorted(set(ds.status) - set(S.STATUS_VALUES))
    if bad_status:
        out.append(f"/trajectories/status holds unknown values {bad_status}; allowed: {list(S.STATUS_VALUES)}")
    return out


def _cloud_problems(ds: DatasetFile) -> list[str]:
    try:
        stored = ds.read_clouds()
    except DatasetError as exc:
        return [str(exc)]
    if not np.isfinite(stored).all():
        return ["/clouds holds NaN or infinite values"]
    shapes = _shapes(ds)
    if len(shapes) == 1:
        expected = clouds_world(ds.shape.cloud_body, ds.states)
    else:
        expected = np.empty(stored.shape)
        row_shape = _per_row_shape(ds, states=True)
        for k, shape in enumerate(shapes):
            expected[row_shape == k] = clouds_world(shape.cloud_body, ds.states[row_shape == k])
    error = float(np.abs(stored - expected).max()) if len(stored) else 0.0
    if error > CLOUD_TOLERANCE_M:
        return [f"/clouds disagree with /states by up to {error:.3g} m (tolerance {CLOUD_TOLERANCE_M} m)"]
    return []

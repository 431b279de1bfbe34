"""The pushdata HDF5 layout, written down once.

Schema version ``1.2.0`` (semantic versioning, independent of the package version): a reader of major version
M reads every file of major M whose minor is not newer than its own; older majors are migrated
(:mod:`pushdata.format.migrate`); newer majors are refused with :class:`~pushdata.errors.SchemaVersionError`.

Layout (``n_traj`` trajectories, ``n_states`` states in all, ``n_transitions = n_states - n_traj``)::

    /                         attrs: format="pushdata", schema_version, created (ISO 8601 UTC),
                                     package_version, seed, command, shape_name, shape (JSON),
                                     sim_config (JSON), collect_config (JSON), n_trajectories, n_transitions
    /shape/polygon_body            (V, 2)      float64  body frame, m, clockwise, centred on centroid
    /shape/perimeter_points_body   (n_p, 2)    float64  clockwise perimeter look-up table
    /shape/perimeter_normals_body  (n_p, 2)    float64  outward unit normals
    /shape/reachable               (n_p,)      uint8    1 where the pusher fits
    /shape/cloud_body              (N, 2)      float64  body-frame point cloud
    /trajectories/state_offsets    (n_traj+1,) int64    trajectory k owns states[o[k]:o[k+1]]
    /trajectories/status           (n_traj,)   S24      "ok", or the failure that ended it early
    /trajectories/seed             (n_traj,)    uint64   seed of the trajectory's generator
    /trajectories/index            (n_traj,)   int64    index of the trajectory in its build
    /states                        (n_states, 3)     float64  world [x, y, theta], m and rad
    /actions                       (n_transitions, 3) float64  [p, phi, l]; p integer-valued
    /clouds                        (n_states, N, 2)  float32  world-frame cloud of each state

Since 1.2 ``/states``, ``/actions`` and ``/clouds`` carry their column names, units, frame and axes as
attributes (:data:`ARRAY_ATTRS`); readers do not need them (1.0 and 1.1 files lack them).

Trajectory ``k`` with states ``s = o[k] .. o[k+1]-1`` has the transitions
``(states[s], actions[s - k], states[s + 1], clouds[s], clouds[s + 1])`` for ``s < o[k+1] - 1``: no state or
cloud is stored twice. A trajectory whose last push failed keeps the transitions before the failure and
records the failure in ``status``; the failed push itself is never stored.
"""

from __future__ import annotations

__all__ = [
    "FORMAT_NAME",
    "SCHEMA_VERSION",
    "SHAPES_GROUP",
    "TRAJ_SHAPE",
    "MAX_SHAPES",
    "STATUS_OK",
    "FAILURE_REASONS",
    "STATUS_VALUES",
    "STATUS_DTYPE",
    "ROOT_ATTRS",
    "SHAPE_GROUP",
    "SHAPE_DATASETS",
    "TRAJ_GROUP",
    "STATES",
    "ACTIONS",
    "CLOUDS",
    "ARRAY_ATTRS_SINCE",
    "ARRAY_ATTR_NAMES",
    "ARRAY_ATTRS",
    "parse_version",
]

FORMAT_NAME = "pushdata"
SCHEMA_VERSION = "1.2.0"
"""The newest schema this package reads, and the one it writes for every new file. History: 1.0, the layout
above; 1.1 adds multi-shape files (``/shapes``, ``/trajectories/shape_index``; files of one shape were still
written as 1.0.0); 1.2 adds the column attributes of ``/states``, ``/actions`` and ``/clouds``
(:data:`ARRAY_ATTRS`) to every file, of one shape or several. Files of 1.0 and 1.1 are read as they are."""
SHAPES_GROUP = "shapes"
"""1.1, multi-shape files: ``/shapes/<k>`` (``k`` zero-padded to 4 digits) holds shape ``k``'s tables, like
``/shape``, with its ``Shape.to_dict()`` JSON as the ``shape`` attribute; ``/shape`` holds shape 0."""
TRAJ_SHAPE = "shape_index"
"""1.1, multi-shape files: ``/trajectories/shape_index`` ``(n_traj,)`` int32, the shape of each trajectory."""
MAX_SHAPES = 100_000
"""Most shapes one file may hold."""
STATUS_OK = "ok"
FAILURE_REASONS = ("off_table", "out_of_workspace", "tipped", "ik_failed", "approach_collision", "obstacle_collision")
"""Why a trajectory ended early (the ``reason`` of :class:`~pushdata.errors.SimulationError`)."""
STATUS_VALUES = (STATUS_OK, *FAILURE_REASONS)
STATUS_DTYPE = "S24"

ROOT_ATTRS = (
    "format",
    "schema_version",
    "created",
    "package_version",
    "seed",
    "command",
    "shape_name",
    "shape",
    "sim_config",
    "collect_config",
    "n_trajectories",
    "n_transitions",
)

SHAPE_GROUP = "shape"
SHAPE_DATASETS = ("polygon_body", "perimeter_points_body", "perimeter_normals_body", "reachable", "cloud_body")
TRAJ_GROUP = "trajectories"
STATE_OFFSETS = "state_offsets"
STATUS = "status"
TRAJ_SEED = "seed"
TRAJ_INDEX = "index"
STATES = "states"
ACTIONS = "actions"
CLOUDS = "clouds"

ARRAY_ATTRS_SINCE = "1.2.0"
"""The schema version that added :data:`ARRAY_ATTRS`: files of it or newer must carry them."""
ARRAY_ATTR_NAMES = ("columns", "units", "frame", "axes")
"""1.2: the attributes of ``/states``, ``/actions`` and ``/clouds``: ``columns`` and ``units`` (one string per
entry of the last axis), ``frame`` (a string) and ``axes`` (one name per dimension of the array)."""
ARRAY_ATTRS: dict[str, dict[str, str | tuple[str, ...]]] = {
    STATES: {
        "columns": ("x", "y", "theta"),
        "units": ("m", "m", "rad"),
        "frame": "world",
        "axes": ("state", "column"),
    },
    ACTIONS: {
        "columns": ("p", "phi", "l"),
        "units": ("index", "rad", "m"),
        "frame": "body: p indexes /shape/perimeter_points_body, phi is measured from the inward normal at p; "
                 "l is the push length",
        "axes": ("transition", "column"),
    },
    CLOUDS: {
        "columns": ("x", "y"),
        "units": ("m", "m"),
        "frame": "world",
        "axes": ("state", "point", "coordinate"),
    },
}
"""1.2: the value of each of :data:`ARRAY_ATTR_NAMES` on each array, written by the writer and checked by
``pushctl dataset validate`` when present (required from 1.2 on)."""

COMPRESSION = "gzip"
COMPRESSION_LEVEL = 4


def parse_version(text: str) -> tuple[int, int, int]:
    """``"1.2.3" -> (1, 2, 3)``; raises ``ValueError`` on anything else."""
    parts = str(text).split(".")
    if len(parts) != 3 or not all(p.isdigit() for p in parts):
        raise ValueError(f"not a semantic version: {text!r}")
    return int(parts[0]), int(parts[1]), int(parts[2])

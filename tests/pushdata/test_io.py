"""The HDF5 format: exact round trips, atomic writes, validation, version checks and corrupt files."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from pushdata import DatasetError, SchemaVersionError, get_shape
from pushdata.format import schema as S
from pushdata.format.loader import load, validate_file
from pushdata.format.migrate import upgrade_file
from pushdata.format.reader import Dataset
from pushdata.format.records import TrajectoryRecord
from pushdata.format.writer import write_dataset
from pushdata.planar import clouds_world

SHAPE = get_shape("U")
BOUNDS = {"bounds": {"max_phi": np.pi / 2, "max_push_length": 0.1, "min_push_length": 0.0}}


def _records(n: int = 6, steps: int = 4, seed: int = 0) -> list[TrajectoryRecord]:
    """Structurally valid trajectories (random walk poses, in-bounds actions); one ends early."""
    rng = np.random.default_rng(seed)
    records = []
    for index in range(n):
        length = 1 if index == 2 else steps
        xy = 0.5 + np.cumsum(rng.normal(0, 0.02, (length + 1, 2)), axis=0)
        theta = np.pi - np.mod(np.pi - rng.uniform(-4, 4, length + 1), 2 * np.pi)
        actions = np.c_[rng.choice(SHAPE.reachable_indices, length), rng.uniform(-1.5, 1.5, length),
                        rng.uniform(0, 0.1, length)]
        status = "tipped" if index == 2 else "ok"
        records.append(TrajectoryRecord(np.c_[xy, theta], actions, status, 1000 + index, index))
    return records


def _write(path: Path, records: list[TrajectoryRecord] | None = None, **kwargs: object) -> Path:
    return write_dataset(path, SHAPE, records if records is not None else _records(), seed=3, sim_config=BOUNDS,
                         collect_config={"trajectories": 6}, **kwargs)  # type: ignore[arg-type]


def test_round_trip_is_exact(tmp_path: Path) -> None:
    records = _records()
    ds = load(_write(tmp_path / "d.h5", records))
    assert ds.n_trajectories == 6 and ds.n_transitions == sum(len(r.actions) for r in records)
    assert ds.shape == SHAPE and ds.seed == 3 and ds.schema_version == S.SCHEMA_VERSION == "1.2.0"
    for k, record in enumerate(records):
        states, actions = ds.trajectory(k)
        np.testing.assert_array_equal(states, record.states)
        np.testing.assert_array_equal(actions, record.actions)
    assert list(ds.status) == [r.status for r in records]
    assert list(ds.trajectory_seed) == [r.seed for r in records]
    assert validate_file(str(ds.path)) == []


def test_transitions_chain_and_clouds_follow_states(tmp_path: Path) -> None:
    ds = load(_write(tmp_path / "d.h5"))
    t = ds.transitions(clouds=True)
    assert t.cloud is not None and t.next_cloud is not None
    same = t.trajectory[1:] == t.trajectory[:-1]
    np.testing.assert_array_equal(t.next_state[:-1][same], t.state[1:][same])
    np.testing.assert_allclose(t.cloud, clouds_world(SHAPE.cloud_body, t.state), atol=1e-6)
    np.testing.assert_allclose(t.next_cloud, clouds_world(SHAPE.cloud_body, t.next_state), atol=1e-6)
    assert t.cloud.dtype == np.float32 and t.cloud.shape == (len(t), SHAPE.n_cloud, 2)


def test_to_pandas_has_the_papers_columns(tmp_path: Path) -> None:
    ds = load(_write(tmp_path / "d.h5"))
    frame = ds.to_pandas()
    assert list(frame.columns) == ["trajectory", "step", "x", "y", "theta", "p", "phi", "l", "next_x", "next_y",
                                   "next_theta", "p_x_W", "p_y_W"]
    assert len(frame) == ds.n_transitions and frame["p"].dtype == np.int64
    row = frame.iloc[5]
    c, s = np.cos(row.theta), np.sin(row.theta)
    px, py = SHAPE.perimeter_points_body[int(row.p)]
    assert row.p_x_W == pytest.approx(c * px - s * py + row.x)
    assert row.p_y_W == pytest.approx(s * px + c * py + row.y)
    with_clouds = ds.to_pandas(clouds=True)
    assert with_clouds["cloud"].iloc[0].shape == (SHAPE.n_cloud, 2)


def test_data_is_chunked_and_compressed(tmp_path: Path) -> None:
    with h5py.File(_write(tmp_path / "d.h5"), "r") as f:
        for name in (S.STATES, S.ACTIONS, S.CLOUDS):
            assert f[name].compression == "gzip" and f[name].chunks is not None


def test_existing_file_is_never_replaced_by_accident(tmp_path: Path) -> None:
    path = _write(tmp_path / "d.h5")
    before = path.read_bytes()
    with pytest.raises(DatasetError, match="already exists"):
        _write(path)
    bad = _records()
    bad[1] = TrajectoryRecord(bad[1].states * np.nan, bad[1].actions, "ok", 0, 1)
    with pytest.raises(DatasetError, match="NaN"):
        _write(path, bad, overwrite=True)  # a failing write leaves the old file as it was
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["d.h5"]  # no partial file left behind


def test_newer_schema_versions_are_refused(tmp_path: Path) -> None:
    for version, message in (("2.0.0", "newer"), ("1.9.0", "newer")):
        path = _write(tmp_path / f"v{version}.h5")
        with h5py.File(path, "a") as f:
            f.attrs["schema_version"] = version
        with pytest.raises(SchemaVersionError, match=message):
            load(path)


def test_old_schema_files_name_the_upgrade_command_and_upgrade_exactly(tmp_path: Path, write_v0_file) -> None:
    records = [r for r in _records() if r.status == "ok"]
    old = write_v0_file(tmp_path / "old.h5", SHAPE, records)
    with pytest.raises(SchemaVersionError, match="pushctl dataset upgrade"):
        load(old)
    new = load(upgrade_file(old))
    assert new.n_trajectories == len(records)
    for k, record in enumerate(records):
        np.testing.assert_array_equal(new.trajectory(k)[0], record.states)
    assert old.exists()


@pytest.mark.parametrize("damage", ["truncate", "garbage", "not_pushdata", "empty"])
def test_damaged_files_give_our_error(tmp_path: Path, damage: str) -> None:
    path = _write(tmp_path / "d.h5")
    data = path.read_bytes()
    if damage == "truncate":
        path.write_bytes(data[: len(data) // 2])
    elif damage == "garbage":
        path.write_bytes(np.random.default_rng(0).bytes(len(data)))
    elif damage == "empty":
        path.write_bytes(b"")
    else:
        with h5py.File(path, "w") as f:
            f["x"] = np.zeros(3)
    with pytest.raises(DatasetError):
        load(path)


def _edit(path: Path, name: str, func: object) -> None:
    with h5py.File(path, "a") as f:
        data = f[name][()]
        func(data)  # type: ignore[operator]
        f[name][...] = data  # in place: the dataset keeps its attributes


@pytest.mark.parametrize(
    ("name", "edit", "message"),
    [
        (S.ACTIONS, lambda a: a.__setitem__((0, 0), 3.5), "integer"),
        (S.ACTIONS, lambda a: a.__setitem__((0, 0), 999), "p must lie"),
        (S.ACTIONS, lambda a: a.__setitem__((1, 2), 0.5), "l must lie"),
        (S.ACTIONS, lambda a: a.__setitem__((1, 1), 2.0), "phi"),
        (S.STATES, lambda a: a.__setitem__((2, 1), np.inf), "infinite"),
        (S.STATES, lambda a: a.__setitem__((2, 2), 4.0), "wrapped"),
        (S.CLOUDS, lambda a: a.__setitem__((0, 0, 0), 9.0), "disagree"),
        ("shape/perimeter_points_body", lambda a: a.__setitem__((0, 0), 1.0), "edited by hand"),
    ],
)
def test_hand_edited_files_fail_validation(tmp_path: Path, name: str, edit: object, message: str) -> None:
    path = _write(tmp_path / "d.h5")
    _edit(path, name, edit)
    assert any(message in problem for problem in validate_file(str(path)))
    with pytest.raises(DatasetError, match="failed validation"):
        load(path)
    assert load(path, validate=False).n_trajectories == 6  # still inspectable


def test_inconsistent_offsets_are_reported(tmp_path: Path) -> None:
    path = _write(tmp_path / "d.h5")
    _edit(path, "trajectories/state_offsets", lambda a: a.__setitem__(-1, a[-1] + 5))
    assert any("state_offsets" in p for p in validate_file(str(path)))


def test_metadata_is_self_describing(tmp_path: Path) -> None:
    with h5py.File(_write(tmp_path / "d.h5", command="pushctl dataset build --shape U"), "r") as f:
        assert set(S.ROOT_ATTRS) <= set(f.attrs)
        assert f.attrs["format"] == "pushdata"
        assert json.loads(f.attrs["shape"])["name"] == "U"
        assert json.loads(f.attrs["sim_config"]) == json.loads(json.dumps(BOUNDS))
        assert f.attrs["command"] == "pushctl dataset build --shape U"


def test_arrays_name_their_columns_units_and_frame(tmp_path: Path) -> None:
    path = _write(tmp_path / "d.h5")
    with h5py.File(path, "r") as f:  # plain h5py, as anyone without pushctl reads them
        assert [c.decode() if isinstance(c, bytes) else c for c in f[S.STATES].attrs["columns"]] == ["x", "y", "theta"]
        assert list(f[S.ACTIONS].attrs["units"]) == ["index", "rad", "m"]
        assert f[S.STATES].attrs["frame"] == "world" and list(f[S.CLOUDS].attrs["axes"]) == ["state", "point",
                                                                                           "coordinate"]
        for name, expected in S.ARRAY_ATTRS.items():
            assert set(f[name].attrs) == set(S.ARRAY_ATTR_NAMES) == set(expected)
            assert len(expected["columns"]) == len(expected["units"]) == f[name].shape[-1]
            assert len(expected["axes"]) == f[name].ndim
    assert Dataset(path).array_attrs == S.ARRAY_ATTRS


def test_column_attributes_are_optional_before_schema_1_2_and_checked_when_present(tmp_path: Path) -> None:
    path = _write(tmp_path / "d.h5")
    with h5py.File(path, "a") as f:
        for name in S.ARRAY_ATTRS:
            for key in S.ARRAY_ATTR_NAMES:
                del f[name].attrs[key]
        f.attrs["schema_version"] = "1.1.0"
    assert Dataset(path).array_attrs == {name: {} for name in S.ARRAY_ATTRS}  # an older file: valid without them
    with h5py.File(path, "a") as f:
        f.attrs["schema_version"] = S.SCHEMA_VERSION
    assert any("/states lacks its 'columns' attribute" in p for p in validate_file(str(path)))
    with h5py.File(path, "a") as f:
        f.attrs["schema_version"] = "1.0.0"
        f[S.ACTIONS].attrs["units"] = ["index", "deg", "m"]
    assert validate_file(str(path)) == ["/actions attribute 'units' is ('index', 'deg', 'm'), expected "
                                        "('index', 'rad', 'm')"]


@pytest.mark.parametrize("name", ["U", "L", "M"])
def test_shipped_datasets_still_load(name: str) -> None:
    ds = load(Path(__file__).resolve().parents[2] / "datasets" / f"{name}.h5")  # validates
    assert ds.schema_version == "1.0.0" and ds.n_trajectories > 0


def test_new_files_are_readable_by_others(tmp_path: Path) -> None:
    import os
    import stat

    umask = os.umask(0o022)
    try:
        mode = stat.S_IMODE(_write(tmp_path / "d.h5").stat().st_mode)
    finally:
        os.umask(umask)
    assert mode == 0o644


@pytest.mark.parametrize("damage", ["states_is_a_group", "float_offsets"])
def test_structural_damage_gives_our_error(tmp_path: Path, damage: str) -> None:
    path = _write(tmp_path / "d.h5")
    with h5py.File(path, "a") as f:
        if damage == "states_is_a_group":
            del f[S.STATES]
            f.create_group(S.STATES)
        else:
            offsets = f["trajectories/state_offsets"][()]
            del f["trajectories/state_offsets"]
            f["trajectories/state_offsets"] = offsets.astype(float)
    with pytest.raises(DatasetError):
        load(path)


def test_transition_rows_line_up_with_the_written_records(tmp_path: Path) -> None:
    records = _records()
    t = load(_write(tmp_path / "d.h5", records)).transitions()
    expected = [(r.index, i, r.states[i], r.actions[i], r.states[i + 1])
                for r in records for i in range(len(r.actions))]
    assert len(t) == len(expected)
    for row, (traj, step, state, action, next_state) in enumerate(expected):
        assert (t.trajectory[row], t.step[row]) == (traj, step)
        np.testing.assert_array_equal(t.state[row], state)
        np.testing.assert_array_equal(t.action[row], action)
        np.testing.assert_array_equal(t.next_state[row], next_state)

"""Property-based tests: garbage and odd-but-valid files never give anything but our own errors."""

from __future__ import annotations

import tempfile
from pathlib import Path

import h5py
import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pushdata import PushctlError, get_shape
from pushdata.format import schema as S
from pushdata.format.loader import load
from pushdata.format.records import TrajectoryRecord
from pushdata.format.writer import write_dataset

SHAPE = get_shape("L")
SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


_ROOT = Path(tempfile.mkdtemp(prefix="pushctl-fuzz-"))


def _tmp() -> Path:
    """A fresh file path under one folder per session (hypothesis examples cannot take tmp_path)."""
    folder = Path(tempfile.mkdtemp(dir=_ROOT))
    return folder / "d.h5"


@SETTINGS
@given(st.binary(min_size=0, max_size=4096))
def test_random_bytes_give_a_dataset_error(data: bytes) -> None:
    path = _tmp()
    path.write_bytes(data)
    try:
        load(path)
    except PushctlError:
        return
    raise AssertionError("random bytes were accepted as a dataset")


@st.composite
def trajectories(draw: st.DrawFn) -> list[TrajectoryRecord]:
    n = draw(st.integers(0, 5))
    records = []
    finite = st.floats(-10, 10, allow_nan=False, width=64)
    for index in range(n):
        length = draw(st.integers(0, 4))
        xy = np.array(draw(st.lists(st.tuples(finite, finite), min_size=length + 1, max_size=length + 1)))
        theta = np.array(draw(st.lists(st.floats(-np.pi + 1e-9, np.pi), min_size=length + 1, max_size=length + 1)))
        p = draw(st.lists(st.sampled_from(list(SHAPE.reachable_indices)), min_size=length, max_size=length))
        phi = draw(st.lists(st.floats(-np.pi / 2, np.pi / 2), min_size=length, max_size=length))
        l = draw(st.lists(st.floats(0, 0.1), min_size=length, max_size=length))
        actions = np.array([p, phi, l], dtype=float).T.reshape(-1, 3)
        status = draw(st.sampled_from(S.STATUS_VALUES))
        records.append(TrajectoryRecord(np.c_[xy.reshape(-1, 2), theta], actions, status, index, index))
    return records


@SETTINGS
@given(trajectories())
def test_odd_but_valid_datasets_round_trip(records: list[TrajectoryRecord]) -> None:
    path = write_dataset(_tmp(), SHAPE, records, seed=0, sim_config={}, collect_config={})
    ds = load(path)
    assert ds.n_trajectories == len(records)
    assert ds.n_transitions == sum(len(r.actions) for r in records)
    assert ds.validation_problems() == []
    for k, record in enumerate(records):
        states, actions = ds.trajectory(k)
        np.testing.assert_array_equal(states, record.states)
        np.testing.assert_array_equal(actions, record.actions)
    assert len(ds.to_pandas()) == ds.n_transitions


_TARGETS = [S.STATES, S.ACTIONS, S.CLOUDS, "trajectories/state_offsets", "trajectories/status", "shape/reachable",
            "shape/cloud_body"]


@SETTINGS
@given(target=st.sampled_from(_TARGETS), kind=st.sampled_from(["delete", "scramble", "reshape", "retype"]),
       seed=st.integers(0, 2**16))
def test_hand_edits_give_our_error_or_a_problem_list(target: str, kind: str, seed: int) -> None:
    rng = np.random.default_rng(seed)
    records = [TrajectoryRecord(np.c_[rng.uniform(0.3, 0.7, (4, 2)), rng.uniform(-3, 3, 4)],
                                np.c_[rng.choice(SHAPE.reachable_indices, 3), rng.uniform(-1, 1, 3),
                                      rng.uniform(0, 0.1, 3)], "ok", 1, 0)]
    path = write_dataset(_tmp(), SHAPE, records, seed=0, sim_config={}, collect_config={})
    with h5py.File(path, "a") as f:
        data = f[target][()]
        del f[target]
        if kind == "scramble" and data.dtype.kind == "f":
            f[target] = data + rng.normal(0, 1, data.shape)
        elif kind == "scramble":
            f[target] = data[::-1]
        elif kind == "reshape":
            f[target] = data.reshape(-1)[: max(1, data.size // 2)]
        elif kind == "retype":
            f[target] = np.zeros(data.shape, dtype=np.int8) if data.dtype.kind != "S" else np.zeros(len(data))
    try:
        ds = load(path, validate=False)
        problems = ds.validation_problems()
    except PushctlError:
        return
    if problems:
        return
    # a few edits are harmless (a palindromic array scrambled "backwards"): then the file must still load
    load(path)


def teardown_module() -> None:
    import shutil

    shutil.rmtree(_ROOT, ignore_errors=True)

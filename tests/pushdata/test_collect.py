"""Collection on the real simulator: determinism across workers and backends, shards, kill and resume."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pushdata import get_shape, load
from pushdata.collect.build import build_dataset
from pushdata.collect.trajectory import CollectConfig
from pushdata.format.merge import merge_datasets
from pushdata.format.schema import STATUS_OK
from pushdata.format.sharded import MANIFEST_NAME, ShardedDataset

SHAPE = get_shape("U")


def _content(path: Path) -> dict[str, np.ndarray]:
    ds = load(path)
    t = ds.transitions() if not isinstance(ds, ShardedDataset) else ds.transitions()
    status = np.concatenate([d.status for d in ds.shards]) if isinstance(ds, ShardedDataset) else ds.status
    return {"state": t.state, "action": t.action, "next": t.next_state, "traj": t.trajectory,
            "status": status.astype(str)}


def _assert_same(a: Path, b: Path) -> None:
    ca, cb = _content(a), _content(b)
    for key in ca:
        np.testing.assert_array_equal(ca[key], cb[key], err_msg=key)


def test_small_dataset_is_valid_and_moves_the_object(small_dataset_path: Path) -> None:
    ds = load(small_dataset_path)
    assert ds.n_trajectories == 24 and ds.n_transitions > 24 * 3
    assert ds.validation_problems() == []
    t = ds.transitions()
    moved = np.linalg.norm(t.next_state[:, :2] - t.state[:, :2], axis=1)
    assert np.median(moved) > 0.005  # random pushes of up to 10 cm really move it
    frame = ds.to_pandas()
    assert set(frame["p"]) <= set(SHAPE.reachable_indices)


@pytest.mark.slow
def test_same_seed_same_data_for_any_number_of_workers(tmp_path: Path) -> None:
    config = CollectConfig(trajectories=4, steps=3, seed=11, workers=1)
    one = build_dataset(SHAPE, tmp_path / "w1.h5", config)
    two = build_dataset(SHAPE, tmp_path / "w2.h5", CollectConfig(trajectories=4, steps=3, seed=11, workers=2))
    _assert_same(one, two)
    other = build_dataset(SHAPE, tmp_path / "s12.h5", CollectConfig(trajectories=4, steps=3, seed=12, workers=1))
    assert not np.array_equal(_content(one)["action"], _content(other)["action"])


def test_sharded_build_opens_lazily_streams_and_merges(tmp_path: Path) -> None:
    config = CollectConfig(trajectories=5, steps=3, seed=3, workers=1)
    folder = build_dataset(SHAPE, tmp_path / "shards", config, shard_size=2)
    names = sorted(p.name for p in folder.iterdir())
    assert names == sorted([MANIFEST_NAME, "U-seed3-shard00000.h5", "U-seed3-shard00001.h5", "U-seed3-shard00002.h5"])
    ds = load(folder)
    assert isinstance(ds, ShardedDataset) and ds.n_trajectories == 5
    assert ds.validation_problems() == []
    batches = list(ds.iter_batches(batch_size=4, shuffle=True, seed=0))
    assert sum(len(b) for b in batches) == ds.n_transitions
    rows = {tuple(r) for b in batches for r in np.c_[b.trajectory, b.step]}
    assert len(rows) == ds.n_transitions  # every transition exactly once
    merged = merge_datasets([folder], tmp_path / "merged.h5")
    single = build_dataset(SHAPE, tmp_path / "single.h5", config)
    _assert_same(merged, single)
    _assert_same(folder, single)
    assert not (tmp_path / ".single.h5.parts").exists()  # the work folder is cleaned up


def test_a_folder_of_another_build_is_refused(tmp_path: Path) -> None:
    from pushdata import DatasetError

    build_dataset(SHAPE, tmp_path / "shards", CollectConfig(trajectories=2, steps=2, seed=3), shard_size=2)
    with pytest.raises(DatasetError, match="different build"):
        build_dataset(SHAPE, tmp_path / "shards", CollectConfig(trajectories=2, steps=3, seed=3), shard_size=2)


def test_failures_are_recorded_not_mixed_in(small_dataset_path: Path) -> None:
    ds = load(small_dataset_path)
    for k in range(ds.n_trajectories):
        states, actions = ds.trajectory(k)
        if ds.status[k] == STATUS_OK:
            assert len(actions) == 6
        else:
            assert len(actions) < 6  # the failed push and everything after it are not stored


@pytest.mark.slow
def test_kill_mid_build_then_resume_gives_the_uninterrupted_data(tmp_path: Path) -> None:
    command = [sys.executable, "-m", "pushctl.main", "dataset", "build", "--shape", "U", "--trajectories", "8",
               "--steps", "3", "--seed", "5", "--workers", "1", "--shard-size", "2", "--out", "killed"]
    process = subprocess.Popen(command, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                               start_new_session=True)
    folder = tmp_path / "killed"
    deadline = time.time() + 120
    while time.time() < deadline and len(list(folder.glob("U-*.h5"))) < 2:
        time.sleep(0.05)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    shards = sorted(folder.glob("U-*.h5"))
    assert 2 <= len(shards) < 4, "the kill should land mid-build"
    assert not (folder / MANIFEST_NAME).exists()
    for shard in shards:  # only complete shards are ever visible
        assert load(shard).validation_problems() == []
    before = {p.name: p.stat().st_mtime_ns for p in shards}
    resumed = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert {p.name: p.stat().st_mtime_ns for p in shards} == before  # finished shards were not redone
    reference = build_dataset(SHAPE, tmp_path / "ref", CollectConfig(trajectories=8, steps=3, seed=5),
                              shard_size=2)
    _assert_same(folder, reference)


@pytest.mark.slow
def test_ray_backend_gives_the_same_data(tmp_path: Path) -> None:
    config = CollectConfig(trajectories=4, steps=3, seed=21, workers=2)
    with_ray = build_dataset(SHAPE, tmp_path / "ray.h5", config, backend="ray")
    local = build_dataset(SHAPE, tmp_path / "local.h5", CollectConfig(trajectories=4, steps=3, seed=21, workers=1))
    _assert_same(with_ray, local)


def test_ray_backend_without_ray_names_the_install_command() -> None:
    code = (
        "import sys; sys.modules['ray'] = None\n"
        "from pushdata import get_shape\n"
        "from pushdata.collect import CollectConfig, collect\n"
        "from pushdata.errors import MissingDependencyError\n"
        "try:\n"
        "    list(collect(get_shape('U'), CollectConfig(trajectories=1, steps=1), backend='ray'))\n"
        "except MissingDependencyError as exc:\n"
        "    print(exc)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert "pip install 'pushctl[ray]'" in out

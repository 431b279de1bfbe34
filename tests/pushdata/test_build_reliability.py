"""Builds under stress (issue 9): a lock per output, recovery from half-written files, no leftovers, no
orphaned workers, a fast failure for an unreachable Ray address. Real PyBullet, real HDF5, temp dirs."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pushdata import ConfigError, DatasetError, get_shape, load
from pushdata.collect.build import build_dataset
from pushdata.collect.lock import LOCK_NAME, build_lock
from pushdata.collect.trajectory import CollectConfig
from pushdata.format.manifest import MANIFEST_NAME

SHAPE = get_shape("U")
TINY = CollectConfig(trajectories=2, steps=2, seed=3)


def test_a_second_build_into_the_same_output_says_who_holds_it(tmp_path: Path) -> None:
    folder = tmp_path / ".out.h5.parts"
    folder.mkdir()
    with build_lock(folder, tmp_path / "out.h5"):
        with pytest.raises(DatasetError, match=f"another build is writing to .*pid {os.getpid()} on host"):
            build_dataset(SHAPE, tmp_path / "out.h5", TINY)
        assert sorted(p.name for p in folder.iterdir()) == [LOCK_NAME]  # the holder's lock was not touched
    assert not folder.exists() or not any(folder.iterdir())


def test_a_rerun_recovers_from_orphan_and_truncated_part_files(tmp_path: Path) -> None:
    out = tmp_path / "shards"
    build_dataset(SHAPE, out, TINY, shard_size=1)
    shards = sorted(out.glob("U-*.h5"))
    (out / MANIFEST_NAME).unlink()  # as if killed before the manifest
    (out / f".{shards[0].name}.abc123.partial").write_bytes(b"half a file")
    shards[1].write_bytes(shards[1].read_bytes()[:1000])  # a truncated shard
    build_dataset(SHAPE, out, TINY, shard_size=1)
    assert not list(out.glob(".*.partial")) and not (out / LOCK_NAME).exists()
    assert load(out).validation_problems() == []


def test_failed_builds_leave_no_empty_folders(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="--address only applies"):
        build_dataset(SHAPE, tmp_path / "one.h5", TINY, address="127.0.0.1:1")
    with pytest.raises(ConfigError, match="--address only applies"):
        build_dataset(SHAPE, tmp_path / "folder", TINY, address="127.0.0.1:1")
    with pytest.raises(ConfigError, match="--address only applies"):
        build_dataset(SHAPE, tmp_path / "new" / "deeper" / "x.h5", TINY, address="127.0.0.1:1")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"shard_size": 0}, "shard size must be an integer >= 1, got 0"),
    ({"backend": "slurm"}, "unknown backend"),
])
def test_bad_build_options_are_refused_before_anything_is_made(tmp_path: Path, kwargs: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        build_dataset(SHAPE, tmp_path / "x.h5", TINY, **kwargs)
    assert list(tmp_path.iterdir()) == []


def test_outputs_that_are_not_files_or_folders_are_refused(tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("keep me")
    with pytest.raises(DatasetError, match="is not a folder"):
        build_dataset(SHAPE, tmp_path / "notes.txt", TINY)
    with pytest.raises(DatasetError, match="not a regular file"):
        build_dataset(SHAPE, _fifo(tmp_path / "pipe.h5"), TINY, overwrite=True)
    assert (tmp_path / "notes.txt").read_text() == "keep me"


def _fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


def test_an_unreachable_ray_address_fails_in_seconds(tmp_path: Path) -> None:
    pytest.importorskip("ray")
    start = time.monotonic()
    with pytest.raises(ConfigError, match="no Ray cluster answers at '127.0.0.1:1'"):
        build_dataset(SHAPE, tmp_path / "r.h5", TINY, backend="ray", address="127.0.0.1:1")
    assert time.monotonic() - start < 10
    assert list(tmp_path.iterdir()) == []


def _children(pid: int) -> list[int]:
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_kill_9_of_a_two_worker_build_leaves_no_worker_running(tmp_path: Path) -> None:
    command = [sys.executable, "-m", "pushctl.main", "dataset", "build", "--shape", "U", "--trajectories", "40",
               "--steps", "10", "--workers", "2", "--out", "k.h5"]
    process = subprocess.Popen(command, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    workers: list[int] = []
    while time.time() < deadline and not list((tmp_path / ".k.h5.parts").glob("*.partial")) and len(workers) < 3:
        workers = _children(process.pid)  # the resource tracker and two workers
        time.sleep(0.2)
    assert workers, "the build should have started its workers"
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    deadline = time.time() + 10
    while time.time() < deadline and any(_alive(w) for w in workers):
        time.sleep(0.2)
    assert not [w for w in workers if _alive(w)]


@pytest.mark.slow
def test_sigterm_ends_a_build_with_one_line(tmp_path: Path) -> None:
    command = [sys.executable, "-m", "pushctl.main", "dataset", "build", "--shape", "U", "--trajectories", "40",
               "--steps", "10", "--workers", "1", "--shard-size", "1", "--out", "t"]
    process = subprocess.Popen(command, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and not list((tmp_path / "t").glob("U-*.h5")):
        time.sleep(0.1)
    process.send_signal(signal.SIGTERM)
    _, stderr = process.communicate(timeout=30)
    assert process.returncode == 143
    assert stderr.strip().splitlines()[-1] == "Terminated; files already written are intact."
    assert not (tmp_path / "t" / LOCK_NAME).exists()


def test_a_one_file_build_replaces_stale_shards_of_another_build_in_its_work_folder(tmp_path: Path) -> None:
    build_dataset(SHAPE, tmp_path / "other", CollectConfig(trajectories=2, steps=1, seed=3), shard_size=1)
    parts = tmp_path / ".out.h5.parts"
    parts.mkdir()
    for shard in (tmp_path / "other").glob("U-*.h5"):  # same names, other settings (steps=1)
        shard.rename(parts / shard.name)
    out = build_dataset(SHAPE, tmp_path / "out.h5", TINY, shard_size=1)
    assert load(out).n_transitions == 4 and not parts.exists()

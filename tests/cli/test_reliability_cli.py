"""Hostile and careless CLI input (issue 9): every refusal is exit code 1 and one line, nothing is written
outside the folder the user chose, and a failed command leaves no file behind. CliRunner, offline."""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from pushctl.main import app
from pushdata import get_shape
from pushdata.collect.trajectory import CollectConfig
from pushdata.format.manifest import MANIFEST_NAME, write_manifest
from pushdata.format.records import TrajectoryRecord
from pushdata.format.sharded import shard_name
from pushdata.format.writer import write_dataset
from pushdata.sim.config import SimConfig

runner = CliRunner()
ErrorLine = Callable[[Any], str]
SQUARE = [[0, 0], [0.1, 0], [0.1, 0.1], [0, 0.1]]
SHAPE = get_shape("U")


def _files(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


def _shape_file(file_name: str = "part.json", **fields: Any) -> str:
    Path(file_name).write_text(json.dumps({"vertices": SQUARE, **fields}))
    return file_name


def _shards(folder: Path, n_shards: int = 3, manifest: bool = True) -> Path:
    config, sim = CollectConfig(trajectories=2 * n_shards, seed=4), SimConfig()
    folder.mkdir()
    rng = np.random.default_rng(0)
    paths = []
    for k in range(n_shards):
        records = [TrajectoryRecord(np.c_[rng.uniform(0.4, 0.6, (3, 2)), rng.uniform(-3, 3, 3)],
                                    np.c_[rng.choice(SHAPE.reachable_indices, 2), rng.uniform(-1, 1, 2),
                                          rng.uniform(0, 0.1, 2)], "ok", 100 + i, i) for i in (2 * k, 2 * k + 1)]
        paths.append(write_dataset(folder / shard_name("U", 4, k), SHAPE, records, seed=4,
                                   sim_config=sim.to_dict(), collect_config=config.to_dict(),
                                   command=f"pushctl dataset build --shape U --trajectories 6 --out {folder}"))
    if manifest:
        write_manifest(folder, SHAPE, config, sim, paths)
    return folder


# ---------------------------------------------------------------------- 1: names never become paths
@pytest.mark.parametrize("name", ["../../victim/x", "/tmp/pushctl-absolute-victim"])
def test_names_from_files_never_escape_the_folder(tmp_path: Path, one_error_line: ErrorLine, name: str) -> None:
    (tmp_path / "work").mkdir()
    os.chdir(tmp_path / "work")
    spec = _shape_file(name=name)
    before = _files(tmp_path)
    for args in (["shape", "show", spec], ["dataset", "build", "--shape", spec, "--trajectories", "1"]):
        assert "is not allowed" in one_error_line(runner.invoke(app, args))
    assert _files(tmp_path) == before and not Path("/tmp/pushctl-absolute-victim.png").exists()


# ---------------------------------------------------------------------- 10, 11: one line, not a traceback
@pytest.mark.parametrize(("fields", "message"), [
    ({"mass": "heavy"}, "mass must be a number"),
    ({"n_perimeter": "many"}, "n_perimeter must be an integer"),
    ({"friction": [1]}, "friction must be a number"),
    ({"n_perimeter": 4.7}, "n_perimeter must be an integer"),
    ({"mass": True}, "mass must be a number"),
    ({"n_perimeter": 10**9}, "outside \\[4, 1024\\]"),
    ({"vertices": [[0, 0], [0.05, 0], [0.1, 0]]}, "one straight line"),
])
def test_bad_shape_files_are_one_line(one_error_line: ErrorLine, fields: dict[str, Any], message: str) -> None:
    line = one_error_line(runner.invoke(app, ["shape", "show", _shape_file(**fields)]))
    assert any(part in line for part in message.replace("\\", "").split("|")), line


def test_deeply_nested_shape_json_is_one_line(one_error_line: ErrorLine) -> None:
    Path("deep.json").write_text("[" * 100_000 + "]" * 100_000)
    assert "nested too deeply" in one_error_line(runner.invoke(app, ["shape", "show", "deep.json"]))


@pytest.mark.parametrize(("args", "message"), [
    (["shape", "show", "U", "--out", "x.txt"], "use a file ending in .png"),
    (["shape", "show", "U", "--out", "/proc/pushctl/x.png"], "is not writable"),
    (["shape", "show", "U", "--out", "/dev/full"], "use a file ending in"),
    (["shape", "show", "U", "--n-perimeter", "0"], "n_perimeter=0 is outside"),
    (["dataset", "build", "--shape", "U", "--seed", "100000000000000000000000"], "seed must be an integer in"),
    (["dataset", "build", "--shape", "U", "--shard-size", "0"], "--shard-size 0 must be at least 1"),
    (["dataset", "build", "--shape", "U", "--trajectories", "1", "--out", "/proc/pushctl.h5"], "cannot"),
    (["dataset", "build", "--shape", "U", "--trajectories", "1", "--out", "notes.txt"], "Not a directory"),
    (["dataset", "build", "--shape", "shapes_folder"], "folder without shape files"),
    (["dataset", "build", "--shape", "U", "--trajectories", "1", "--backend", "ray", "--address", "127.0.0.1:1"],
     "no Ray cluster answers at '127.0.0.1:1'"),
    (["control", "run", "--seed", "-1"], "--seed -1 must be an integer"),
    (["control", "run", "--device", "mps"], "MPS is not available"),
    (["control", "run", "--device", "meta"], "cannot run pushctl's models"),
    (["control", "run", "--samples", "100000000"], "--samples 100000000 is outside"),
    (["control", "run", "--start-noise", "10"], "--start-noise 10.0 m is outside"),
    (["control", "run", "--render", "/proc/pushctl/run.gif"], "is not writable"),
    (["control", "run", "--plot", "plot.txt"], "use a file ending in .png"),
    (["control", "bench", "--seed", "-3"], "--seed -3 must be"),
    (["zoo", "train", "--dataset", "d.h5", "--device", "meta"], "cannot run pushctl's models"),
    (["zoo", "compare", "deep-U", "--plot", "x.txt"], "use a file ending in .png, .pdf or .svg"),
    (["control", "run", "--threads", "100000"], "--threads 100000 must be an integer in [1, 1024]"),
])
def test_bad_options_are_one_line_and_leave_nothing(one_error_line: ErrorLine, args: list[str],
                                                    message: str) -> None:
    Path("notes.txt").write_text("keep")
    Path("shapes_folder").mkdir()
    before = _files(Path("."))
    line = one_error_line(runner.invoke(app, args))
    assert message in line, line
    assert _files(Path(".")) == before and Path("notes.txt").read_text() == "keep"


def test_a_shape_file_without_checkpoint_says_there_is_no_model(one_error_line: ErrorLine) -> None:
    line = one_error_line(runner.invoke(app, ["control", "run", "--shape", str(Path(_shape_file()).absolute())]))
    assert "no pretrained model for shape" in line and "pushctl zoo train" in line and "deep-/" not in line


def test_sim_config_list_in_a_dataset_is_one_line(one_error_line: ErrorLine) -> None:
    import h5py

    _shards(Path("f"))
    path = Path("f") / shard_name("U", 4, 0)
    with h5py.File(path, "a") as f:
        f.attrs["sim_config"] = "[]"
    for command in ("validate", "info"):
        assert "must be a JSON object" in one_error_line(runner.invoke(app, ["dataset", command, str(path)]))
    line = one_error_line(runner.invoke(app, ["zoo", "train", "--dataset", str(path), "--epochs", "1"]))
    assert "must be a JSON object" in line and not Path("checkpoints").exists()


# ---------------------------------------------------------------------- 2, 3, 7: folders and merges
def test_an_incomplete_folder_is_reported_with_its_command(one_error_line: ErrorLine) -> None:
    folder = _shards(Path("part"), manifest=False)
    (folder / shard_name("U", 4, 2)).unlink()
    line = one_error_line(runner.invoke(app, ["dataset", "validate", "part"]))
    assert "incomplete build (2 shards, 4 of 6 trajectories" in line
    assert "pushctl dataset build --shape U --trajectories 6 --out part" in line
    info = runner.invoke(app, ["dataset", "info", "part", "--json", "--allow-incomplete"])
    assert info.exit_code == 0 and json.loads(info.stdout)["trajectories"] == 4
    assert "incomplete build" in one_error_line(runner.invoke(app, ["zoo", "train", "--dataset", "part"]))
    assert not Path("checkpoints").exists()


def test_validate_checks_the_shards_against_the_manifest() -> None:
    folder = _shards(Path("f"))
    assert runner.invoke(app, ["dataset", "validate", "f"]).exit_code == 0
    shard = folder / shard_name("U", 4, 1)
    data = bytearray(shard.read_bytes())
    data[-100] ^= 0xFF
    shard.write_bytes(bytes(data))
    result = runner.invoke(app, ["dataset", "validate", "f"])
    assert result.exit_code == 1 and "SHA-256" in result.stderr and "Traceback" not in result.stderr


def test_merge_of_a_file_with_itself_is_refused(one_error_line: ErrorLine) -> None:
    _shards(Path("f"))
    assert runner.invoke(app, ["dataset", "merge", "f", "--out", "one.h5"]).exit_code == 0
    for inputs in (["one.h5", "one.h5"], ["one.h5", "f"]):
        line = one_error_line(runner.invoke(app, ["dataset", "merge", *inputs, "--out", "two.h5"]))
        assert "same seed and start" in line and not Path("two.h5").exists()
    assert MANIFEST_NAME in os.listdir("f")


def test_an_obstacle_limit_quotes_the_size_given_not_the_inflated_one(one_error_line: ErrorLine) -> None:
    Path("big.toml").write_text('name = "big"\nstart = [0.5, -0.2, 0.0]\ngoal = [0.5, 0.2, 0.0]\nmax_steps = 10\n'
                                'tolerance = 0.05\n[[obstacles]]\ncentre = [0.45, 0.0]\nsize = [1.2, 0.06]\n')
    line = one_error_line(runner.invoke(app, ["control", "run", "--task", "big.toml", "--quiet"]))
    assert "[1.2, 0.06]" in line and "1.28" not in line


def test_a_dataset_whose_shape_name_is_a_path_is_refused_by_train(one_error_line: ErrorLine) -> None:
    import h5py

    _shards(Path("f"))
    path = Path("f") / shard_name("U", 4, 0)
    with h5py.File(path, "a") as f:
        f.attrs["shape"] = json.dumps(dict(json.loads(f.attrs["shape"]), name="../../escaped"))
    line = one_error_line(runner.invoke(app, ["zoo", "train", "--dataset", str(path), "--epochs", "1"]))
    assert "is not allowed" in line
    assert not Path("checkpoints").exists() and not Path("../escaped").exists()

"""The CLI's shape and dataset verbs, driven like a user would (Typer's CliRunner, offline)."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import h5py
import numpy as np
from typer.testing import CliRunner

from pushctl.main import app
from pushdata import get_shape
from pushdata.format.records import TrajectoryRecord
from pushdata.format.writer import write_dataset

runner = CliRunner()
ErrorLine = Callable[[Any], str]  # the `one_error_line` fixture of conftest.py


def _dataset(path: Path, shape_name: str = "U", seed: int = 0) -> Path:
    shape = get_shape(shape_name)
    rng = np.random.default_rng(seed)
    records = [TrajectoryRecord(np.c_[rng.uniform(0.4, 0.6, (4, 2)), rng.uniform(-3, 3, 4)],
                                np.c_[rng.choice(shape.reachable_indices, 3), rng.uniform(-1, 1, 3),
                                      rng.uniform(0, 0.1, 3)], "ok", k, k) for k in range(3)]
    return write_dataset(path, shape, records, seed=seed, sim_config={}, collect_config={})


def test_shape_show_writes_a_png() -> None:
    result = runner.invoke(app, ["shape", "show", "M", "--out", "M.png"])
    assert result.exit_code == 0, result.output
    assert Path("M.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_unknown_shape_is_one_clear_line(one_error_line: ErrorLine) -> None:
    line = one_error_line(runner.invoke(app, ["shape", "show", "Y"]))
    assert "unknown shape 'Y'" in line and "U" in line


def test_info_and_json_info() -> None:
    path = _dataset(Path("d.h5"))
    result = runner.invoke(app, ["dataset", "info", str(path)])
    assert result.exit_code == 0 and "transitions" in result.stdout
    summary = json.loads(runner.invoke(app, ["dataset", "info", str(path), "--json"]).stdout)
    assert summary["trajectories"] == 3 and summary["transitions"] == 9


def test_validate_exit_codes() -> None:
    path = _dataset(Path("d.h5"))
    assert runner.invoke(app, ["dataset", "validate", str(path)]).exit_code == 0
    with h5py.File(path, "a") as f:
        f["actions"][0, 0] = 0.5
    result = runner.invoke(app, ["dataset", "validate", str(path)])
    assert result.exit_code == 1 and "integer" in result.stderr


def test_missing_and_corrupt_files_are_one_line(one_error_line: ErrorLine) -> None:
    assert "does not exist" in one_error_line(runner.invoke(app, ["dataset", "info", "nope.h5"]))
    Path("junk.h5").write_bytes(b"not hdf5 at all")
    assert "corrupt" in one_error_line(runner.invoke(app, ["dataset", "info", "junk.h5"]))


def test_merge_refuses_other_shapes_and_keeps_files(one_error_line: ErrorLine) -> None:
    u, l = _dataset(Path("u.h5"), "U"), _dataset(Path("l.h5"), "L")
    line = one_error_line(runner.invoke(app, ["dataset", "merge", str(u), str(l), "--out", "m.h5"]))
    assert "shapes differ" in line and not Path("m.h5").exists()
    other = _dataset(Path("u2.h5"), "U", seed=5)
    result = runner.invoke(app, ["dataset", "merge", str(u), str(other), "--out", "m.h5"])
    assert result.exit_code == 0, result.output
    assert "6 trajectories" in result.stdout


def test_upgrade_old_file(one_error_line: ErrorLine, write_v0_file) -> None:
    shape = get_shape("U")
    record = TrajectoryRecord(np.array([[0.5, 0, 0], [0.52, 0, 0.1]]), np.array([[3, 0, 0.02]]), "ok", 0, 0)
    old = write_v0_file(Path("old.h5"), shape, [record])
    assert "pushctl dataset upgrade" in one_error_line(runner.invoke(app, ["dataset", "info", str(old)]))
    result = runner.invoke(app, ["dataset", "upgrade", str(old), "--out", "new.h5"])
    assert result.exit_code == 0, result.output
    assert runner.invoke(app, ["dataset", "validate", "new.h5"]).exit_code == 0


def test_bad_option_values_exit_non_zero(one_error_line: ErrorLine) -> None:
    result = runner.invoke(app, ["dataset", "build", "--shape", "U", "--trajectories", "0"])
    assert "trajectories must be an integer in [1, 10000000]" in one_error_line(result)


def test_build_several_shapes_in_one_call_with_a_shapes_folder() -> None:
    folder = Path("my_shapes")
    folder.mkdir()
    (folder / "tee.json").write_text(json.dumps({"vertices": [[0, 0], [40, 0], [40, 80], [80, 80], [80, 110],
                                                              [-40, 110], [-40, 80], [0, 80]], "units": "mm"}))
    result = runner.invoke(app, ["dataset", "build", "--shape", "U", "--shape", str(folder), "--trajectories", "2",
                                 "--steps", "2", "--workers", "1", "--out", "multi"])
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in Path("multi").iterdir()) == ["U.h5", "tee.h5"]
    assert "wrote multi/tee.h5: 2 trajectories" in result.stdout


def test_bad_backend_is_one_line_and_leaves_nothing_behind(one_error_line: ErrorLine) -> None:
    result = runner.invoke(app, ["dataset", "build", "--shape", "U", "--backend", "spark", "--out", "x.h5"])
    assert "unknown backend 'spark'" in one_error_line(result)
    assert list(Path(".").iterdir()) == []

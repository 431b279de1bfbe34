"""``pushctl control`` and ``pushctl reproduce`` driven like a user would (Typer's CliRunner, real simulator)."""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from PIL import Image
from typer.testing import CliRunner

from pushctl.main import app
from pushmodels import pretrained_path

runner = CliRunner()
ErrorLine = Callable[[Any], str]  # the `one_error_line` fixture of conftest.py


@pytest.mark.slow
def test_run_prints_progress_a_table_and_the_success_count(tmp_path: Path) -> None:
    gif, png = tmp_path / "run.gif", tmp_path / "run.png"
    result = runner.invoke(app, ["control", "run", "--task", "forward", "--shape", "U", "--runs", "2", "--seed", "1",
                                 "--render", str(gif), "--plot", str(png)])
    assert result.exit_code == 0, result.output
    summary = result.stdout.strip().splitlines()[-1]
    assert re.fullmatch(r"forward U deep-U: 2/2 runs reached the goal; \d\.\d\d steps on average over the "
                        r"successful runs", summary), summary
    steps = re.findall(r"^run (\d) step +(\d+): distance +[\d.]+ cm, action p= *\d+ phi=[+-][\d.]+ rad "
                       r"l= *[\d.]+ cm, planning +\d+ ms \[(\w+)\]$", result.stderr, flags=re.M)
    assert steps and steps[-1][2] == "success" and {run for run, _, _ in steps} == {"1", "2"}
    assert "point error [cm]" in result.stdout and "planning [ms/step]" in result.stdout
    moved = sum(outcome not in ("ik_failed", "approach_collision", "obstacle_collision") for _, _, outcome in steps)
    with Image.open(gif) as image:  # the start of each run, a frame at rest per push, 6 in motion per push made
        assert image.n_frames == 2 + len(steps) + 6 * moved
    with Image.open(png) as image:
        assert image.format == "PNG"


def test_bad_task_bad_files_and_wrong_checkpoint_are_one_line(tmp_path: Path, one_error_line: ErrorLine) -> None:
    line = one_error_line(runner.invoke(app, ["control", "run", "--task", "fowrard"]))
    assert "unknown task 'fowrard'" in line and "forward" in line
    line = one_error_line(runner.invoke(app, ["control", "run", "--task", str(tmp_path / "missing.toml")]))
    assert "does not exist" in line
    broken = tmp_path / "broken.toml"
    broken.write_text("name = 'x'\nstart = [0.5, 0.0]\ngoal = [0.5, 0.1, 0.0]\n")
    assert "start must be a list of 3 numbers" in one_error_line(runner.invoke(app, ["control", "run", "--task",
                                                                                      str(broken)]))
    line = one_error_line(runner.invoke(app, ["control", "run", "--shape", "U", "--checkpoint",
                                               str(pretrained_path("deep-L"))]))
    assert "trained for shape 'L', not for 'U'" in line
    line = one_error_line(runner.invoke(app, ["control", "run", "--render", "run.avi"]))
    assert ".gif or .mp4" in line
    line = one_error_line(runner.invoke(app, ["control", "run", "--strategy", "nearest", "--task", "rotate"]))
    assert "discrete_strategy='nearest'" in line
    one_error_line(runner.invoke(app, ["reproduce", "--shapes", "U,Q", "--runs", "1"]))


def test_tasks_lists_the_papers_tasks() -> None:
    result = runner.invoke(app, ["control", "tasks"])
    assert result.exit_code == 0, result.output
    assert all(name in result.stdout for name in ("forward", "rotate", "obstacle"))


@pytest.mark.slow
def test_reproduce_on_a_tiny_grid_writes_the_tables(tmp_path: Path) -> None:
    out = tmp_path / "res"
    result = runner.invoke(app, ["reproduce", "--tasks", "forward", "--shapes", "U", "--models", "deep", "--runs", "1",
                                 "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert result.stdout.strip().splitlines()[-1].startswith("1/1 runs reached the goal in ")
    assert {p.name for p in out.iterdir()} == {"reproduce.md", "reproduce.csv", "reproduce_runs.csv",
                                               "reproduce.json", "reproduce.png"}
    assert "| U shape |" in (out / "reproduce.md").read_text()
    assert (out / "reproduce.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    same = runner.invoke(app, ["control", "bench", "--help"])
    assert same.exit_code == 0 and "--strategy" in same.stdout


def test_bad_outputs_and_devices_fail_before_any_work(tmp_path: Path, one_error_line: ErrorLine) -> None:
    blocker = tmp_path / "afile"
    blocker.write_text("not a folder")
    line = one_error_line(runner.invoke(app, ["control", "run", "--plot", str(blocker / "x.png")]))
    assert "is a file, not a folder" in line
    line = one_error_line(runner.invoke(app, ["control", "run", "--render", str(blocker / "x.gif")]))
    assert "is a file, not a folder" in line
    line = one_error_line(runner.invoke(app, ["control", "bench", "--tasks", "forward", "--shapes", "U",
                                               "--models", "deep", "--runs", "1", "--out", str(blocker)]))
    assert "is a file" in line
    for device in ("foo", "cuda:7"):
        assert "device" in one_error_line(runner.invoke(app, ["control", "run", "--device", device]))


@pytest.mark.slow
def test_json_output_stays_valid_json_with_pictures(tmp_path: Path) -> None:
    import json

    result = runner.invoke(app, ["control", "run", "--task", "forward", "--shape", "U", "--json", "--quiet",
                                 "--plot", str(tmp_path / "p.png")])
    assert result.exit_code == 0, result.output
    records = json.loads(result.stdout)
    assert len(records) == 1 and records[0]["success"]
    assert (tmp_path / "p.png").exists() and "wrote" in result.stderr


def test_a_user_shape_runs_with_the_shape_general_zoo_model(tmp_path: Path) -> None:
    part = tmp_path / "part.json"
    part.write_text('{"name": "part", "units": "mm", "vertices": [[0, 0], [120, 0], [120, 40], [60, 90], [0, 40]]}')
    result = runner.invoke(app, ["control", "run", "--task", "forward", "--shape", str(part), "--model", "pointnet",
                                 "--samples", "256", "--horizon", "2", "--quiet"])
    assert result.exit_code == 0, result.output
    assert "forward part pointnet-any: 1/1 runs reached the goal" in result.stdout

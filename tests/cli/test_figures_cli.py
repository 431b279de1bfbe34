"""The figures the CLI writes when asked: zoo eval --plot, control run --render in motion (refusals first)."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from PIL import Image
from typer.testing import CliRunner

from pushctl.main import app

runner = CliRunner()
ErrorLine = Callable[[Any], str]  # the `one_error_line` fixture of conftest.py
PNG = b"\x89PNG\r\n\x1a\n"


def test_zoo_eval_plots_predicted_against_simulated_poses(tmp_path: Path) -> None:
    result = runner.invoke(app, ["zoo", "eval", "deep-U", "--plot", "figs/rollouts.png"])
    assert result.exit_code == 0, result.output
    assert Path("figs/rollouts.png").read_bytes()[:8] == PNG and "wrote figs/rollouts.png" in result.stdout
    as_json = runner.invoke(app, ["zoo", "eval", "deep-U", "--json", "--plot", "r.svg"])
    assert as_json.exit_code == 0 and as_json.stdout.lstrip().startswith("{") and "wrote r.svg" in as_json.stderr
    assert Path("r.svg").read_text().lstrip().startswith("<?xml")


def test_zoo_eval_refuses_a_bad_figure_path_before_any_work(tmp_path: Path, one_error_line: ErrorLine) -> None:
    assert "use a file ending in .png" in one_error_line(runner.invoke(app, ["zoo", "eval", "deep-U", "--plot",
                                                                             "r.gif"]))
    Path("afile").write_text("x")
    assert "is a file, not a folder" in one_error_line(runner.invoke(app, ["zoo", "eval", "deep-U", "--plot",
                                                                           "afile/r.png"]))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


def test_control_run_frame_options_are_checked_before_any_work(tmp_path: Path, one_error_line: ErrorLine) -> None:
    line = one_error_line(runner.invoke(app, ["control", "run", "--render", "r.gif", "--frames-per-push", "-2"]))
    assert "frames_per_push" in line
    assert "fps" in one_error_line(runner.invoke(app, ["control", "run", "--render", "r.gif", "--fps", "0"]))
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_control_run_renders_the_pushes_in_motion(tmp_path: Path) -> None:
    result = runner.invoke(app, ["control", "run", "--task", "forward", "--shape", "U", "--samples", "500",
                                 "--render", "run.gif", "--frames-per-push", "3", "--fps", "6", "--quiet", "--json"])
    assert result.exit_code == 0, result.output
    records = json.loads(result.stdout)
    steps = records[0]["steps"]
    with Image.open("run.gif") as image:
        assert image.n_frames == 1 + steps * (3 + 1) - 3 * records[0]["refused"]
    assert f"({image.n_frames} frames)" in result.stderr

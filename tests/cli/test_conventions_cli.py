"""CLI conventions: --version, readable `dataset info`, and nothing written where the user did not ask."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from typer.testing import CliRunner

from pushctl.main import app
from pushdata import __version__

runner = CliRunner()
ErrorLine = Callable[[Any], str]  # the `one_error_line` fixture of conftest.py
REPO = Path(__file__).resolve().parents[2]


def test_version_prints_and_exits_zero() -> None:
    result = runner.invoke(app, ["--version"])
    assert result.exit_code == 0, result.output
    assert result.stdout.strip() == f"pushctl {__version__}"


def test_dataset_info_is_labelled_and_rounded() -> None:
    path = REPO / "datasets" / "U.h5"
    result = runner.invoke(app, ["dataset", "info", str(path)])
    assert result.exit_code == 0, result.output
    fields = dict(line.split(": ", 1) for line in result.stdout.splitlines())
    fields = {label.strip(): value for label, value in fields.items()}
    assert fields["trajectories"] == "200 (none ended early)" and fields["transitions"] == "2000"
    assert fields["mean displacement"] == "22.3 mm per push" and fields["mean rotation"] == "9.7 deg per push"
    assert fields["size"] == "0.99 MB" and fields["shape"].startswith("U: 48 perimeter points (47 reachable)")
    assert "{}" not in result.stdout and "0.0223" not in result.stdout  # no raw dicts or unrounded floats
    raw = json.loads(runner.invoke(app, ["dataset", "info", str(path), "--json"]).stdout)
    assert raw["failed_trajectories"] == {} and abs(raw["mean_displacement_m"] - 0.02234) < 1e-4  # JSON stays raw


def test_zoo_compare_writes_no_figure_unless_asked(tmp_path: Path) -> None:
    result = runner.invoke(app, ["zoo", "compare", "baseline-U", "deep-U"])
    assert result.exit_code == 0, result.output
    assert list(tmp_path.iterdir()) == [] and "wrote" not in result.stdout
    result = runner.invoke(app, ["zoo", "compare", "baseline-U", "deep-U", "--plot", "cmp.png"])
    assert result.exit_code == 0, result.output
    assert [p.name for p in tmp_path.iterdir()] == ["cmp.png"] and "wrote cmp.png" in result.stdout


def test_bench_refuses_earlier_results_before_any_work(tmp_path: Path, one_error_line: ErrorLine) -> None:
    out = tmp_path / "res"
    out.mkdir()
    (out / "reproduce.md").write_text("earlier results")
    line = one_error_line(runner.invoke(app, ["control", "bench", "--tasks", "forward", "--shapes", "U", "--models",
                                              "deep", "--runs", "1", "--out", str(out)]))
    assert "already holds earlier results (reproduce.md)" in line and "--overwrite" in line
    assert [p.name for p in out.iterdir()] == ["reproduce.md"]
    assert (out / "reproduce.md").read_text() == "earlier results"
    alias = runner.invoke(app, ["reproduce", "--runs", "1", "--out", str(out)])
    assert "--overwrite" in one_error_line(alias)
    assert "--overwrite" in runner.invoke(app, ["control", "bench", "--help"]).stdout

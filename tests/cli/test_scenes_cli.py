"""``pushctl control scenes``: the random-scene benchmark writes its tables and figure (real closed loop)."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from pushctl.main import app


@pytest.mark.slow
def test_scenes_command_writes_tables_and_a_figure(tmp_path: Path) -> None:
    out = tmp_path / "scenes"
    result = CliRunner().invoke(app, ["control", "scenes", "--scenes", "1", "--shapes", "U", "--models", "deep",
                                      "--threads", "1", "--out", str(out)])
    assert result.exit_code == 0, result.output
    for name in ("scenes.md", "scenes.csv", "scenes.json", "scenes.png"):
        assert (out / name).stat().st_size > 0
    summary = json.loads((out / "scenes.json").read_text())["summary"]
    assert summary[0]["shape"] == "U" and summary[0]["runs"] == 1
    assert "random scenes" in result.output


def test_scenes_command_refuses_a_bad_count(one_error_line: Callable[[Any], str]) -> None:
    line = one_error_line(CliRunner().invoke(app, ["control", "scenes", "--scenes", "0"]))
    assert "--scenes 0" in line

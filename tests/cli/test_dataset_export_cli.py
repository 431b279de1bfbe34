"""``pushctl dataset export FILE --to minari --id ID``, driven like a user would (CliRunner, offline)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from pushctl.main import app

runner = CliRunner()
ErrorLine = Callable[[Any], str]  # the `one_error_line` fixture of conftest.py


def test_export_to_minari_then_load(small_dataset_path: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                    one_error_line: ErrorLine) -> None:
    minari = pytest.importorskip("minari", reason="minari is not installed (pip install 'pushctl[minari]')")
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    args = ["dataset", "export", str(small_dataset_path), "--to", "minari", "--id", "pushctl/U-v0"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "minari.load_dataset('pushctl/U-v0')" in result.output
    assert minari.load_dataset("pushctl/U-v0").total_episodes > 0
    assert "--overwrite" in one_error_line(runner.invoke(app, args))
    assert runner.invoke(app, [*args, "--overwrite"]).exit_code == 0


def test_unknown_export_format_suggests_minari(small_dataset_path: Path, one_error_line: ErrorLine) -> None:
    line = one_error_line(runner.invoke(app, ["dataset", "export", str(small_dataset_path), "--to", "minary",
                                              "--id", "pushctl/U-v0"]))
    assert "unknown export format 'minary'" in line and "'minari'" in line

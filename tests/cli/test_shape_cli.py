"""``pushctl shape random``: the procedural family as JSON files."""

from __future__ import annotations

from pathlib import Path

from typer.testing import CliRunner

from pushctl.main import app


def test_cli_writes_shape_files_and_refuses_to_replace_them(tmp_path: Path, one_error_line) -> None:
    runner = CliRunner()
    result = runner.invoke(app, ["shape", "random", "--count", "6", "--seed", "2", "--out", str(tmp_path / "s")])
    assert result.exit_code == 0, result.output
    files = sorted((tmp_path / "s").glob("*.json"))
    assert len(files) == 6
    shown = runner.invoke(app, ["shape", "show", str(files[0]), "--out", str(tmp_path / "s0.png")])
    assert shown.exit_code == 0 and (tmp_path / "s0.png").stat().st_size > 0
    again = runner.invoke(app, ["shape", "random", "--count", "6", "--seed", "2", "--out", str(tmp_path / "s")])
    assert "already exists" in one_error_line(again)
    bad = runner.invoke(app, ["shape", "random", "--count", "2", "--family", "blob", "--out", str(tmp_path / "b")])
    assert "unknown shape families" in one_error_line(bad)
    assert not (tmp_path / "b").exists()

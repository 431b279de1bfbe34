"""``pushctl dataset plot``: the coverage figure of a real dataset, and refusals before any work."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from matplotlib.figure import Figure
from typer.testing import CliRunner

from pushctl.main import app
from pushdata import load
from pushdata.coverage import plot_coverage

runner = CliRunner()
ErrorLine = Callable[[Any], str]  # the `one_error_line` fixture of conftest.py
REPO = Path(__file__).resolve().parents[2]


def test_dataset_plot_writes_the_coverage_figure(tmp_path: Path, small_dataset_path: Path) -> None:
    result = runner.invoke(app, ["dataset", "plot", str(small_dataset_path), "--out", "figs/coverage.png"])
    assert result.exit_code == 0, result.output
    assert Path("figs/coverage.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "wrote figs/coverage.png" in result.stdout
    assert runner.invoke(app, ["dataset", "plot", str(small_dataset_path), "--out", "c.pdf"]).exit_code == 0
    assert Path("c.pdf").read_bytes()[:4] == b"%PDF"


def test_dataset_plot_refusals_are_one_line(tmp_path: Path, small_dataset_path: Path,
                                            one_error_line: ErrorLine) -> None:
    assert ".png, .pdf or .svg" in one_error_line(runner.invoke(app, ["dataset", "plot", str(small_dataset_path),
                                                                      "--out", "c.gif"]))
    assert "does not exist" in one_error_line(runner.invoke(app, ["dataset", "plot", "missing.h5"]))
    assert list(tmp_path.iterdir()) == []


def test_plot_coverage_panels_count_the_pushes() -> None:
    dataset = load(REPO / "datasets" / "L.h5")
    own = Figure()
    assert plot_coverage(dataset, fig=own) is own
    outline, phi, length, starts, shift, turn = own.axes[:6]
    assert sum(p.get_height() for p in phi.patches) == dataset.n_transitions  # every push is in the histograms
    assert sum(p.get_height() for p in length.patches) == dataset.n_transitions
    assert starts.get_title() == f"{dataset.n_trajectories} start poses"
    assert outline.get_title().startswith("push points p")
    assert isinstance(plot_coverage(REPO / "datasets" / "L.h5"), Figure)  # a path works too

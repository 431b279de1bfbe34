"""``--units`` for mesh files: ``pushctl shape show part.stl --units mm``, ``dataset build ... --units mm``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh
from shapely.geometry import Polygon
from typer.testing import CliRunner

from pushctl.main import app
from pushdata.format import load


def _millimetre_cam(path: Path) -> Path:
    t = np.linspace(0.0, 2.0 * np.pi, 400, endpoint=False)
    r = 50.0 * (1.0 + 0.2 * np.cos(3.0 * t) + 0.08 * np.sin(5.0 * t))  # mm
    trimesh.creation.extrude_polygon(Polygon(np.stack([r * np.cos(t), r * np.sin(t)], 1)), 30.0).export(path)
    return path


def test_shape_show_reads_a_millimetre_mesh_with_units_mm(tmp_path: Path, one_error_line) -> None:
    part = _millimetre_cam(tmp_path / "part.stl")
    runner = CliRunner()
    shown = runner.invoke(app, ["shape", "show", str(part), "--units", "mm", "--out", str(tmp_path / "part.png")])
    assert shown.exit_code == 0, shown.output
    assert (tmp_path / "part.png").stat().st_size > 0
    in_metres = runner.invoke(app, ["shape", "show", str(part), "--out", str(tmp_path / "m.png")])
    assert "outside" in one_error_line(in_metres)  # 100 m across without --units
    assert "Did you mean 'mm'" in one_error_line(runner.invoke(app, ["shape", "show", str(part), "--units", "mmm"]))
    assert "applies to mesh files" in one_error_line(runner.invoke(app, ["shape", "show", "U", "--units", "mm"]))


def test_dataset_build_of_a_millimetre_mesh(tmp_path: Path, one_error_line) -> None:
    part = _millimetre_cam(tmp_path / "part.stl")
    out = tmp_path / "part.h5"
    runner = CliRunner()
    result = runner.invoke(app, ["dataset", "build", "--shape", str(part), "--units", "mm", "--trajectories", "1",
                                 "--steps", "2", "--workers", "1", "--out", str(out)])
    assert result.exit_code == 0, result.output
    ds = load(out)
    assert ds.n_trajectories == 1
    assert 0.09 < float(np.ptp(ds.shape.polygon_body[:, 0])) < 0.13  # metres
    refused = runner.invoke(app, ["dataset", "build", "--shape", "U", "--units", "cm", "--out", str(tmp_path / "u.h5")])
    assert "applies to mesh files" in one_error_line(refused)

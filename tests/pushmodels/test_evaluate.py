"""One-step and rollout evaluation, and the comparison table and plot."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import pushmodels
from pushdata.errors import DatasetError
from pushdata.format.loader import load


@pytest.mark.slow
def test_evaluate_on_own_validation_split(trained: dict, medium_dataset_path: Path) -> None:
    result = trained["deep"]
    report = pushmodels.evaluate(result.out_dir)
    assert report.split == "validation" and report.model == "deep" and report.shape == "U"
    assert report.n_trajectories == len(result.validation_trajectories)
    # the one-step mean point error is the validation loss of the restored best epoch
    assert report.one_step["point_error_mm"]["mean"] == pytest.approx(result.metrics["best_val_loss_m"] * 1e3,
                                                                      rel=1e-3)
    assert report.one_step["point_error_mm"]["mean"] < report.no_motion["point_error_mm"]["mean"]
    for block in (report.one_step, report.no_motion, report.final, report.no_motion_final):
        assert set(block) == {"point_error_mm", "position_error_mm", "rotation_error_deg"}
        for stats in block.values():
            assert 0 <= stats["mean"] <= stats["p95"]
    horizon = report.horizon
    assert horizon["step"][0] == 1 and len(horizon["step"]) <= 8
    assert horizon["n_trajectories"][0] == report.n_trajectories
    assert horizon["n_trajectories"] == sorted(horizon["n_trajectories"], reverse=True)
    # the first rollout step is a one-step prediction from each trajectory's first state
    first = report.horizon["point_error_mm_mean"][0]
    assert 0 < first < 2 * report.one_step["point_error_mm"]["p95"]
    same = pushmodels.evaluate(result.out_dir, medium_dataset_path)
    assert same.split == "validation" and same.one_step == report.one_step
    record = report.to_record()
    assert record["name"] == "deep-U" and record["one_step_point_error_mm_mean"] == report.one_step[
        "point_error_mm"]["mean"]


@pytest.mark.slow
def test_evaluate_on_another_dataset_uses_all_of_it(deep_checkpoint: Path, small_dataset_path: Path) -> None:
    report = pushmodels.evaluate(deep_checkpoint, small_dataset_path)
    data = load(small_dataset_path)
    assert report.split == "all" and report.n_transitions == data.n_transitions
    assert report.dataset == str(small_dataset_path)


@pytest.mark.slow
def test_rollout_errors_accumulate_with_the_horizon(deep_checkpoint: Path) -> None:
    """The rollout feeds its own predictions back, so its error grows with the number of steps."""
    report = pushmodels.evaluate(deep_checkpoint)
    curve = np.array(report.horizon["point_error_mm_mean"])
    assert np.isfinite(curve).all() and (curve > 0).all()
    assert curve[1:].mean() > curve[0]
    still = np.array(report.horizon["no_motion_point_error_mm_mean"])
    assert curve.shape == still.shape and curve[0] < still[0] and curve.mean() < still.mean()
    assert report.final["point_error_mm"]["mean"] > report.horizon["point_error_mm_mean"][0]
    assert report.final["point_error_mm"]["mean"] < report.no_motion_final["point_error_mm"]["mean"]


def test_evaluate_refuses_a_dataset_of_another_shape(deep_checkpoint: Path, tmp_path: Path) -> None:
    from pushdata.format.records import TrajectoryRecord
    from pushdata.format.writer import write_dataset
    from pushdata.shapes import get_shape

    shape = get_shape("L")
    record = TrajectoryRecord(np.array([[0.5, 0.0, 0.0], [0.52, 0.0, 0.1]]),
                              np.array([[float(shape.reachable_indices[0]), 0.0, 0.02]]), "ok", 1, 0)
    path = write_dataset(tmp_path / "L.h5", shape, [record], seed=0, sim_config={}, collect_config={})
    with pytest.raises(pushmodels.CheckpointError, match="trained for shape 'U'.*holds shape 'L'"):
        pushmodels.evaluate(deep_checkpoint, path)


def test_evaluate_when_the_training_file_is_gone(deep_checkpoint: Path, tmp_path: Path) -> None:
    import json
    import shutil

    copy = Path(shutil.copytree(deep_checkpoint, tmp_path / "moved"))
    meta = json.loads((copy / "config.json").read_text())
    meta["dataset"]["path"] = str(tmp_path / "gone.h5")
    meta["dataset"]["path_from_checkpoint"] = "../gone.h5"
    (copy / "config.json").write_text(json.dumps(meta))
    with pytest.raises(DatasetError, match="not there any more; pass the dataset"):
        pushmodels.evaluate(copy)


@pytest.mark.slow
def test_compare_puts_checkpoints_in_one_table_and_plot(trained: dict, tmp_path: Path) -> None:
    folders = [trained[name].out_dir for name in ("baseline", "deep")]
    comparison = pushmodels.compare(folders, plot_path=tmp_path / "cmp.png")
    table = comparison.table
    assert list(table["name"]) == ["baseline-U", "deep-U"]
    assert {"one_step_point_error_mm_mean", "one_step_point_error_mm_p95", "final_point_error_mm_mean",
            "one_step_rotation_error_deg_mean", "no_motion_point_error_mm_mean"} <= set(table.columns)
    assert (table["one_step_point_error_mm_mean"] > 0).all()
    assert comparison.plot_path is not None and comparison.plot_path.read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(pushmodels.CheckpointError, match="at least one"):
        pushmodels.compare([])


def test_checkpoint_finds_its_dataset_after_the_project_moves(deep_checkpoint: Path, tmp_path: Path) -> None:
    import json
    import shutil

    meta = json.loads((deep_checkpoint / "config.json").read_text())
    dataset = deep_checkpoint / meta["dataset"]["path_from_checkpoint"]
    moved = tmp_path / "moved_project"
    (moved / "checkpoints").mkdir(parents=True)
    copy = Path(shutil.copytree(deep_checkpoint, moved / "checkpoints" / deep_checkpoint.name))
    target = (copy / meta["dataset"]["path_from_checkpoint"]).resolve()
    assert tmp_path in target.parents, "the test tree must hold the moved dataset"
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copy(dataset, target)
    meta["dataset"]["path"] = "/nonexistent/original/location.h5"
    (copy / "config.json").write_text(json.dumps(meta))
    report = pushmodels.evaluate(copy)
    assert report.split == "validation" and report.n_transitions > 0

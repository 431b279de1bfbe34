"""Real short trainings on the small simulated U dataset."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import torch

import pushdata
import pushmodels
from pushdata.errors import ConfigError, DatasetError
from pushdata.format.loader import load
from pushmodels import CheckpointError, TrainConfig, TrainResult, train
from pushmodels.data import read_transitions, split_by_trajectory
from pushmodels.evaluate import pose_errors


@pytest.mark.slow
@pytest.mark.parametrize("name", pushmodels.list_models())
def test_training_lowers_the_loss_and_beats_no_motion_on_held_out_trajectories(
    name: str, trained: dict[str, TrainResult], medium_dataset_path: Path
) -> None:
    result = trained[name]
    history = result.history
    assert history[-1].train_loss_m < 0.6 * history[0].train_loss_m
    assert result.metrics["best_val_loss_m"] < history[0].val_loss_m
    data = read_transitions(load(medium_dataset_path))
    held_out = data.select(np.asarray(result.validation_trajectories))
    assert 0 < len(held_out) < len(data)
    pred = result.model.predict(held_out.state, held_out.action)
    cloud = result.model.shape.cloud_body
    model_mm = pose_errors(pred, held_out.next_state, cloud)["point_error_mm"].mean()
    still_mm = pose_errors(held_out.state, held_out.next_state, cloud)["point_error_mm"].mean()
    assert model_mm < 0.85 * still_mm  # measured: deep ~0.33, baseline ~0.66 of the no-motion error
    assert result.metrics["best_val_loss_m"] * 1e3 == pytest.approx(model_mm, rel=1e-3)


@pytest.mark.slow
def test_checkpoint_folder_contents(trained: dict[str, TrainResult], medium_dataset_path: Path) -> None:
    result = trained["deep"]
    folder = result.out_dir
    assert {p.name for p in folder.iterdir()} == {"model.safetensors", "config.json", "history.csv", "loss.png",
                                                  "README.md"}
    meta = json.loads((folder / "config.json").read_text())
    dataset = load(medium_dataset_path)
    assert meta["model"]["name"] == "deep"
    assert meta["model"]["config"] == {"hidden": [256, 128, 64], "dropout": 0.1, "pose_inputs": True}
    assert meta["shape"] == dataset.shape.to_dict()
    np.testing.assert_allclose(meta["perimeter_points_body"], dataset.shape.perimeter_points_body)
    assert meta["dataset"]["sha256"] == dataset.sha256 and meta["dataset"]["schema_version"] == dataset.schema_version
    assert meta["split"]["seed"] == 0 and meta["split"]["validation_trajectories"] == result.validation_trajectories
    assert TrainConfig.from_dict(meta["train"]) == TrainConfig(model="deep", epochs=60, batch_size=32, lr=3e-3, seed=1,
                                                               schedule="plateau")  # resolved: the model's default
    assert set(meta["normalization"]) == {"input_mean", "input_std", "output_mean", "output_std"}
    assert meta["package_version"] == pushdata.__version__
    assert meta["metrics"]["epochs_run"] == len(result.history)
    with open(folder / "history.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert list(rows[0]) == ["epoch", "train_loss_m", "val_loss_m", "lr", "epoch_time_s", "elapsed_s"]
    assert len(rows) == len(result.history)
    assert float(rows[-1]["val_loss_m"]) == pytest.approx(result.history[-1].val_loss_m, rel=1e-6)
    assert (folder / "loss.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_split_is_by_trajectory_seeded_and_disjoint() -> None:
    trajectory = np.repeat(np.arange(20), 5)
    train_ids, val_ids = split_by_trajectory(trajectory, 0.25, seed=3)
    assert len(val_ids) == 5 and len(train_ids) == 15 and not set(train_ids) & set(val_ids)
    again = split_by_trajectory(trajectory, 0.25, seed=3)
    assert np.array_equal(again[1], val_ids)
    assert not np.array_equal(split_by_trajectory(trajectory, 0.25, seed=4)[1], val_ids)
    with pytest.raises(DatasetError, match="at least 2 trajectories"):
        split_by_trajectory(np.zeros(5, dtype=np.int64), 0.2, seed=0)


@pytest.mark.slow
def test_same_seed_same_model_and_callback_sees_every_epoch(small_dataset_path: Path, tmp_path: Path) -> None:
    config = TrainConfig(model="deep", epochs=4, batch_size=16, seed=11)
    seen: list[int] = []
    before = torch.random.get_rng_state()
    first = train(config, small_dataset_path, tmp_path / "a", callback=lambda s: seen.append(s.epoch))
    assert torch.equal(torch.random.get_rng_state(), before), "training must not disturb the global RNG"
    second = train(config, small_dataset_path, tmp_path / "b")
    assert seen == [1, 2, 3, 4]
    for key, value in first.model.state_dict().items():
        assert torch.equal(value, second.model.state_dict()[key]), key
    assert (tmp_path / "a" / "model.safetensors").read_bytes() == (tmp_path / "b" / "model.safetensors").read_bytes()
    other = train(TrainConfig(model="deep", epochs=4, batch_size=16, seed=12), small_dataset_path, tmp_path / "c")
    assert not torch.equal(other.model.input_layer.weight, first.model.input_layer.weight)


@pytest.mark.slow
def test_early_stopping_and_the_epoch_callback(small_dataset_path: Path, tmp_path: Path) -> None:
    config = TrainConfig(model="baseline", epochs=200, early_stopping=3, lr=0.05)
    seen: list[int] = []
    result = train(config, small_dataset_path, tmp_path / "es", callback=lambda stats: seen.append(stats.epoch))
    assert len(result.history) < 200
    assert result.metrics["epochs_run"] == len(result.history)
    assert len(result.history) - result.metrics["best_epoch"] == 3
    assert seen == list(range(1, len(result.history) + 1))


def test_refuses_a_non_empty_output_folder(small_dataset_path: Path, tmp_path: Path) -> None:
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "notes.txt").write_text("keep me")
    with pytest.raises(CheckpointError, match="not empty.*--overwrite"):
        train(TrainConfig(epochs=1), small_dataset_path, tmp_path / "busy")
    assert (tmp_path / "busy" / "notes.txt").read_text() == "keep me"


def test_train_config_validation_and_round_trip() -> None:
    config = TrainConfig(model="baseline", model_config={"hidden": 100}, epochs=None, weight_decay=1e-4)
    assert config.resolved_epochs() == 100 and TrainConfig(model="deep").resolved_epochs() == 200
    assert TrainConfig.from_dict(json.loads(json.dumps(config.to_dict()))) == config
    with pytest.raises(ConfigError, match="unknown model 'dep'"):
        TrainConfig(model="dep")
    with pytest.raises(ConfigError, match="batch_size must be an integer >= 2"):
        TrainConfig(batch_size=1)
    with pytest.raises(ConfigError, match=r"val_fraction must be in \(0.0, 0.9\]"):
        TrainConfig(val_fraction=0.0)
    with pytest.raises(ConfigError, match="unknown TrainConfig keys .epoch. .did you mean .epochs"):
        TrainConfig.from_dict({"epoch": 3})


def test_missing_dataset_is_a_dataset_error(tmp_path: Path) -> None:
    with pytest.raises(DatasetError, match="does not exist"):
        train(TrainConfig(epochs=1), tmp_path / "nope.h5", tmp_path / "out")

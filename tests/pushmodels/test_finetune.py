"""Fine-tuning the shape-general ``pointnet-any`` on one new shape: the defaults, the hold-out, determinism.

Real training steps of the zoo model on a real fine-tuning file (``datasets/finetune/M.h5``, 200 pushes of M,
seed 2001); the test sets are not read.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from pushdata import ConfigError, DatasetError
from pushmodels import load_checkpoint
from pushmodels.shape_general import ShapeGeneralConfig, _rows, evaluate_shape_set, finetune, load_shape_set

ROOT = Path(__file__).resolve().parents[2]
M_FINETUNE = ROOT / "datasets" / "finetune" / "M.h5"


@pytest.fixture(scope="module")
def pointnet_any():  # noqa: ANN201 - a loaded Checkpoint
    return load_checkpoint(ROOT / "pushmodels" / "zoo" / "pointnet-any")


def test_finetuning_defaults_are_the_documented_ones_and_overrides_apply() -> None:
    config = ShapeGeneralConfig.for_finetuning(seed=3, epochs=10)
    assert (config.epochs, config.seed, config.learning_rate, config.weight_decay) == (10, 3, 5e-4, 0.0)
    assert (config.shapes_per_batch, config.pushes_per_shape, config.holdout_trajectories) == (1, 64, 0.0)
    assert config.rotate and config.mirror and config.validation_shapes == 0.0 and config.views == 4
    assert ShapeGeneralConfig().views == 1  # pretraining keeps single-frame models
    assert ShapeGeneralConfig.from_dict(config.to_dict()) == config
    with pytest.raises(ConfigError, match="holdout_trajectories=1.0"):
        ShapeGeneralConfig.for_finetuning(holdout_trajectories=1.0)


def test_finetuning_beats_zero_shot_on_held_out_trajectories_of_the_new_shape(pointnet_any) -> None:  # noqa: ANN001
    before = {k: v.clone() for k, v in pointnet_any.model.state_dict().items()}
    config = ShapeGeneralConfig.for_finetuning(epochs=150, holdout_trajectories=0.25)
    tuned, history, split, data = finetune(pointnet_any.model, M_FINETUNE, config)
    assert len(split["validation_trajectories"]) == 5  # a quarter of the 20 trajectories
    held = _rows(data, np.isin(data.trajectory, split["validation_trajectories"]))
    zero_shot = evaluate_shape_set(pointnet_any.model.for_shape(data.shapes[0]), held)["M"]["mean_mm"]
    tuned_mm = evaluate_shape_set(tuned, held)["M"]["mean_mm"]
    assert tuned_mm == pytest.approx(min(r.val_loss for r in history) * 1e3, rel=1e-4)  # the best epoch is kept
    assert tuned_mm < 0.9 * zero_shot, (tuned_mm, zero_shot)
    for name, value in pointnet_any.model.state_dict().items():  # the shape-general weights are untouched
        assert torch.equal(value, before[name]), name


def test_finetuning_on_every_trajectory_is_deterministic_and_seeded(pointnet_any) -> None:  # noqa: ANN001
    config = ShapeGeneralConfig.for_finetuning(epochs=12, seed=5)
    first, history, split, data = finetune(pointnet_any.model, M_FINETUNE, config)
    second, history_again, _, _ = finetune(pointnet_any.model, M_FINETUNE, config)
    assert split == {"validation_trajectories": []} and len(history) == 12
    assert [r.val_loss for r in history] == [r.train_loss for r in history]  # nothing held out: training loss
    for name, value in first.state_dict().items():
        assert torch.equal(value, second.state_dict()[name]), name
    other, _, _, _ = finetune(pointnet_any.model, M_FINETUNE, ShapeGeneralConfig.for_finetuning(epochs=12, seed=6))
    assert not torch.equal(other.output_layer.weight, first.output_layer.weight)
    assert len(data) == 200


def test_finetuning_takes_loaded_data_such_as_some_trajectories_of_a_file(pointnet_any) -> None:  # noqa: ANN001
    data = load_shape_set([M_FINETUNE])
    part = data.trajectories(range(10))
    assert set(np.unique(part.trajectory).tolist()) == set(range(10)) and 0 < len(part) < len(data)
    config = ShapeGeneralConfig.for_finetuning(epochs=3, seed=2)
    tuned, history, _, used = finetune(pointnet_any.model, part, config)
    assert len(used) == len(part) and len(history) == 3
    assert evaluate_shape_set(tuned, data)["M"]["n"] == len(data)
    with pytest.raises(DatasetError, match="holds none"):
        finetune(pointnet_any.model, data.trajectories([999]), config)

"""Checkpoints that must be refused on load (issue 9): non-finite weights, zero-std normalisation, another
precision, oversized files and architecture options. Real safetensors files in temp dirs, no training."""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path

import pytest
import torch

import pushmodels
from pushmodels.checkpoint import CONFIG_FILE, WEIGHTS_FILE, checkpoint_meta, load_checkpoint, save_checkpoint
from pushmodels.errors import CheckpointError


def _saved(tmp_path: Path, change: Callable[[pushmodels.DynamicsModel], object] | None = None) -> Path:
    model = pushmodels.create("baseline", "U")
    if change is not None:
        with torch.no_grad():
            change(model)
    return save_checkpoint(model, tmp_path / "ckpt", checkpoint_meta(model))


def test_a_plain_checkpoint_loads(tmp_path: Path) -> None:
    assert load_checkpoint(_saved(tmp_path)).model.model_name == "baseline"


@pytest.mark.parametrize(("change", "message"), [
    (lambda m: m.output_layer.weight.fill_(float("nan")), "NaN or infinite values in \\['output_layer.weight'\\]"),
    (lambda m: m.hidden_layer.bias.fill_(float("inf")), "NaN or infinite"),
    (lambda m: m.output_std.zero_(), "zero or negative standard deviation"),
    (lambda m: m.half(), "stores .* as float16, but the model needs float32"),
])
def test_bad_weights_are_refused(tmp_path: Path, change: Callable[[pushmodels.DynamicsModel], object],
                                 message: str) -> None:
    with pytest.raises(CheckpointError, match=message):
        load_checkpoint(_saved(tmp_path, change))


def test_a_huge_sparse_weights_file_is_refused_unread(tmp_path: Path) -> None:
    folder = _saved(tmp_path)
    os.truncate(folder / WEIGHTS_FILE, 30 * 10**9)  # sparse: no disk used, 30 GB if read
    with pytest.raises(CheckpointError, match="truncated or corrupt: 30000000000 bytes"):
        load_checkpoint(folder)


@pytest.mark.parametrize(("path", "value", "message"), [
    (("model", "config", "hidden"), 10**7, "beyond the limit of 100000"),
    (("model", "config", "hidden"), 5000, "hidden must be an integer in \\[1, 4096\\]"),
    (("shape", "n_perimeter"), 10**9, "n_perimeter=1000000000 is outside"),
    (("model", "config"), [1, 2], "'model.config' must be an object"),
])
def test_oversized_or_odd_descriptions_are_refused(tmp_path: Path, path: tuple[str, ...], value: object,
                                                   message: str) -> None:
    folder = _saved(tmp_path)
    meta = json.loads((folder / CONFIG_FILE).read_text())
    node = meta
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    (folder / CONFIG_FILE).write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match=message):
        load_checkpoint(folder)


def test_deeply_nested_config_is_refused(tmp_path: Path) -> None:
    folder = _saved(tmp_path)
    (folder / CONFIG_FILE).write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(CheckpointError, match="not valid JSON"):
        load_checkpoint(folder)


def test_a_failed_training_leaves_no_empty_checkpoint_folder(tmp_path: Path) -> None:
    import numpy as np

    from pushdata import ConfigError, get_shape
    from pushdata.format.records import TrajectoryRecord
    from pushdata.format.writer import write_dataset

    shape = get_shape("U")
    rng = np.random.default_rng(0)
    records = [TrajectoryRecord(np.c_[rng.uniform(0.4, 0.6, (4, 2)), rng.uniform(-3, 3, 4)],
                                np.c_[rng.choice(shape.reachable_indices, 3), rng.uniform(-1, 1, 3),
                                      rng.uniform(0, 0.1, 3)], "ok", k, k) for k in range(10)]
    data = write_dataset(tmp_path / "d.h5", shape, records, seed=0, sim_config={}, collect_config={})
    config = pushmodels.TrainConfig(model="deep", epochs=1, model_config={"hidden": [10**6]})
    with pytest.raises(ConfigError, match="hidden width must be an integer in"):
        pushmodels.train(config, data, tmp_path / "ck" / "deep-U")
    assert not (tmp_path / "ck").exists()

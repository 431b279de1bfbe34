"""Checkpoints round-trip exactly and bad folders are refused with CheckpointError (never unpickled)."""

from __future__ import annotations

import json
import pickle
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch

import pushmodels
from pushdata.format.loader import load
from pushdata.shapes import get_shape
from pushmodels import CheckpointError, load_checkpoint
from pushmodels.checkpoint import checkpoint_meta, save_checkpoint


@pytest.fixture()
def copy_of(deep_checkpoint: Path, tmp_path: Path) -> Path:
    """A private copy of the trained deep checkpoint, free to damage."""
    return Path(shutil.copytree(deep_checkpoint, tmp_path / "deep-U"))


def _no_pickle(*args: object, **kwargs: object) -> None:
    raise AssertionError("a checkpoint load must never unpickle")


@pytest.mark.slow
def test_round_trip_gives_identical_predictions(
    trained: dict, medium_dataset_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(torch, "load", _no_pickle)
    data = load(medium_dataset_path).transitions()
    for name, result in trained.items():
        checkpoint = load_checkpoint(result.out_dir, expect_shape=get_shape("U"))
        assert checkpoint.model.model_name == name and not checkpoint.model.training
        assert checkpoint.metrics["epochs_run"] == len(result.history)
        assert checkpoint.validation_trajectories == result.validation_trajectories
        before = result.model.predict(data.state, data.action)
        after = checkpoint.model.predict(data.state, data.action)
        assert np.array_equal(before, after)
        for key, value in result.model.state_dict().items():
            assert torch.equal(value, checkpoint.model.state_dict()[key]), key


def test_save_and_load_an_untrained_model(tmp_path: Path) -> None:
    model = pushmodels.create("baseline", "L", hidden=16, pose_inputs=False)
    save_checkpoint(model, tmp_path / "ck", checkpoint_meta(model))
    loaded = load_checkpoint(tmp_path / "ck" / "config.json").model
    assert loaded.hidden == 16 and loaded.pose_inputs is False and loaded.shape == model.shape
    state, action = np.array([[0.5, 0.0, 0.1]]), np.array([[3.0, 0.1, 0.03]])
    assert np.array_equal(loaded.predict(state, action), model.predict(state, action))


def test_other_shape_is_refused(copy_of: Path) -> None:
    with pytest.raises(CheckpointError, match="trained for shape 'U'.*not for 'L'"):
        load_checkpoint(copy_of, expect_shape=get_shape("L"))
    with pytest.raises(CheckpointError, match="64 points"):
        load_checkpoint(copy_of, expect_shape=get_shape("U", n_perimeter=64))


def test_changed_perimeter_table_is_refused(copy_of: Path) -> None:
    meta = json.loads((copy_of / "config.json").read_text())
    meta["perimeter_points_body"][0][0] += 1e-3
    (copy_of / "config.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match="perimeter table"):
        load_checkpoint(copy_of)


def test_corrupt_json_is_refused(copy_of: Path) -> None:
    (copy_of / "config.json").write_text('{"format": "pushmodels.checkpoint", ')
    with pytest.raises(CheckpointError, match="not valid JSON"):
        load_checkpoint(copy_of)
    (copy_of / "config.json").write_text('["a list"]')
    with pytest.raises(CheckpointError, match="not a pushmodels checkpoint"):
        load_checkpoint(copy_of)


def test_missing_files_are_refused(copy_of: Path, tmp_path: Path) -> None:
    (copy_of / "model.safetensors").unlink()
    with pytest.raises(CheckpointError, match="no model.safetensors"):
        load_checkpoint(copy_of)
    (copy_of / "config.json").unlink()
    with pytest.raises(CheckpointError, match="no config.json"):
        load_checkpoint(copy_of)
    with pytest.raises(CheckpointError, match="no checkpoint folder"):
        load_checkpoint(tmp_path / "nowhere")


def test_truncated_or_replaced_weights_are_refused(copy_of: Path, tmp_path: Path,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(torch, "load", _no_pickle)
    weights = copy_of / "model.safetensors"
    data = weights.read_bytes()
    weights.write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match="truncated or corrupt"):
        load_checkpoint(copy_of)
    weights.write_bytes(b"\x08\x00\x00\x00\x00\x00\x00\x00{bad json")
    with pytest.raises(CheckpointError, match="truncated or corrupt"):
        load_checkpoint(copy_of)
    # valid safetensors of another model: the recorded SHA-256 no longer matches
    other = pushmodels.create("deep", "U")
    save_checkpoint(other, tmp_path / "other", checkpoint_meta(other))
    shutil.copy(tmp_path / "other" / "model.safetensors", weights)
    with pytest.raises(CheckpointError, match="SHA-256 differs"):
        load_checkpoint(copy_of)


class _Exploit:
    """Unpickling this creates a file: proof that code from the checkpoint ran."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple:
        return (Path.touch, (self.marker,))


def test_a_pickle_in_place_of_the_weights_is_not_executed(copy_of: Path, tmp_path: Path) -> None:
    marker = tmp_path / "executed"
    (copy_of / "model.safetensors").write_bytes(pickle.dumps(_Exploit(marker)))
    with pytest.raises(CheckpointError, match="truncated or corrupt"):
        load_checkpoint(copy_of)
    assert not marker.exists()
    pickle.loads(pickle.dumps(_Exploit(marker)))  # the payload is live: unpickling it would have run
    assert marker.exists()


def test_newer_format_and_unknown_model_are_refused(copy_of: Path) -> None:
    meta = json.loads((copy_of / "config.json").read_text())
    (copy_of / "config.json").write_text(json.dumps(dict(meta, format_version="2.0.0")))
    with pytest.raises(CheckpointError, match="newer than this pushctl reads"):
        load_checkpoint(copy_of)
    meta["model"]["name"] = "dep"
    (copy_of / "config.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match="Did you mean 'deep'"):
        load_checkpoint(copy_of)


def test_a_failed_overwrite_keeps_the_old_checkpoint(copy_of: Path) -> None:
    old = load_checkpoint(copy_of)
    before = (copy_of / "model.safetensors").read_bytes()
    other = pushmodels.create("deep", old.shape)
    with pytest.raises(TypeError):  # a broken extra file fails while staging, before anything is replaced
        save_checkpoint(other, copy_of, old.meta, extra_files={"history.csv": None}, overwrite=True)  # type: ignore[dict-item]
    assert (copy_of / "model.safetensors").read_bytes() == before
    reloaded = load_checkpoint(copy_of)
    state = torch.zeros(1, 3, dtype=torch.float64)
    action = torch.tensor([[float(old.shape.reachable_indices[0]), 0.0, 0.05]], dtype=torch.float64)
    torch.testing.assert_close(reloaded.model(state, action), old.model(state, action))

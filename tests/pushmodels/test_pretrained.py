"""The zoo: listing with metrics, loading by "<model>-<shape>", helpful errors for unknown names."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

import pushmodels
from pushmodels import CheckpointError
from pushmodels.pretrained import ZOO_DIR


@pytest.fixture()
def zoo(trained: dict, tmp_path: Path) -> Path:
    root = tmp_path / "zoo"
    for name, result in trained.items():
        shutil.copytree(result.out_dir, root / f"{name}-U")
    (root / "not-a-checkpoint").mkdir()
    return root


@pytest.mark.slow
def test_list_and_load_pretrained(zoo: Path, trained: dict) -> None:
    records = pushmodels.list_pretrained(root=zoo)
    assert [r["name"] for r in records] == sorted(f"{name}-U" for name in trained)  # every registered model
    deep = next(r for r in records if r["name"] == "deep-U")
    assert deep["model"] == "deep" and deep["shape"] == "U"
    assert deep["best_val_loss_mm"] == pytest.approx(trained["deep"].metrics["best_val_loss_m"] * 1e3)
    model = pushmodels.load_pretrained("deep-U", root=zoo)
    assert model.model_name == "deep" and not model.training
    state, action = np.array([[0.5, 0.0, 0.2]]), np.array([[5.0, 0.1, 0.03]])
    assert np.array_equal(model.predict(state, action), trained["deep"].model.predict(state, action))


@pytest.mark.slow
def test_unknown_pretrained_name_suggests_close_ones(zoo: Path) -> None:
    with pytest.raises(CheckpointError, match=r"unknown pretrained model 'deep-u'.*Did you mean 'deep-U'"):
        pushmodels.load_pretrained("deep-u", root=zoo)


@pytest.mark.slow
def test_unreadable_zoo_entry_is_listed_with_an_error(zoo: Path) -> None:
    (zoo / "deep-U" / "config.json").write_text("{")
    records = {r["name"]: r for r in pushmodels.list_pretrained(root=zoo)}
    assert "error" in records["deep-U"] and "error" not in records["baseline-U"]


def test_empty_zoo_says_how_to_fill_it(tmp_path: Path) -> None:
    assert pushmodels.list_pretrained(root=tmp_path / "none") == []
    with pytest.raises(CheckpointError, match="zoo is empty.*pushctl zoo train"):
        pushmodels.load_pretrained("deep-U", root=tmp_path / "none")


def test_the_package_zoo_lists_without_error() -> None:
    records = pushmodels.list_pretrained()
    assert ZOO_DIR.is_dir()
    for record in records:
        assert "error" not in record, record
        assert record["name"] == f"{record['model']}-{record['shape']}"


def test_resolve_checkpoint_by_path_or_name(deep_checkpoint: Path, tmp_path: Path) -> None:
    assert pushmodels.resolve_checkpoint(deep_checkpoint).model.model_name == "deep"
    with pytest.raises(CheckpointError, match="no checkpoint folder"):
        pushmodels.resolve_checkpoint(tmp_path / "missing" / "ck")
    with pytest.raises(CheckpointError, match="unknown pretrained model"):
        pushmodels.resolve_checkpoint("no-such-model")

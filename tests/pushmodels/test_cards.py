"""Hugging Face style cards: YAML front matter that parses, and says what the files are."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import pytest

import pushmodels
from pushdata import load
from pushmodels import TrainResult
from pushmodels.cards import front_matter, model_card
from pushmodels.checkpoint import checkpoint_meta, save_checkpoint, write_model_card
from pushmodels.pretrained import ZOO_DIR

yaml = pytest.importorskip("yaml")  # in the dev extra
REPO = Path(__file__).resolve().parents[2]


def _front(text: str) -> dict[str, Any]:
    """The YAML front matter of a card, parsed."""
    assert text.startswith("---\n"), text[:40]
    block, _, body = text[4:].partition("\n---\n")
    assert body.strip(), "a card has Markdown after its front matter"
    data = yaml.safe_load(block)
    assert isinstance(data, dict)
    return data


def test_front_matter_round_trips_awkward_values() -> None:
    data = {"license": "mit", "a: colon": "x: y # not a comment", "words": ["yes", "no", "null", "1.0.0", "007"],
            "empty": [], "none": {}, "nested": {"deep": {"n": 3, "f": 0.125, "t": True, "nil": None}},
            "records": [{"name": "deep-U", "results": [{"value": 3.5}]}, {"quote": 'say "hi"\nnewline'}],
            "unicode": "Ünïcode µm", "nan": float("nan")}
    parsed = yaml.safe_load(front_matter(data).strip("-\n"))
    assert parsed == dict(data, nan=None)


@pytest.mark.parametrize("name", sorted(p.name for p in ZOO_DIR.iterdir() if (p / "config.json").is_file()))
def test_every_zoo_checkpoint_has_a_card_that_matches_its_config(name: str) -> None:
    folder = ZOO_DIR / name
    meta = json.loads((folder / "config.json").read_text())
    text = (folder / "README.md").read_text()
    front = _front(text)
    assert front["license"] == "mit" and front["library_name"] == "pushctl" and "robotics" in front["tags"]
    if meta.get("shape_general"):  # trained on many files: one digest over theirs
        from pushmodels.cards_general import _datasets_digest

        assert front["training_data"]["files_sha256"] == _datasets_digest(meta["datasets"])
    else:
        assert front["training_data"]["sha256"] == meta["dataset"]["sha256"]
    assert front["pushctl"]["weights_sha256"] == hashlib.sha256((folder / "model.safetensors").read_bytes()).hexdigest()
    metrics = {m["type"]: m["value"] for m in front["model-index"][0]["results"][0]["metrics"]}
    assert metrics["mean_point_error_mm"] == pytest.approx(meta["metrics"]["best_val_loss_m"] * 1e3, abs=1e-3)
    assert text == model_card(meta, name=name)  # the shipped card is what the code writes now


def test_write_model_card_touches_nothing_else(tmp_path: Path) -> None:
    import shutil

    folder = tmp_path / "deep-U"
    shutil.copytree(ZOO_DIR / "deep-U", folder)
    (folder / "README.md").unlink()
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    write_model_card(folder)
    after = {p.name: p.read_bytes() for p in folder.iterdir()}
    assert set(after) == set(before) | {"README.md"}
    assert all(after[name] == data for name, data in before.items())
    assert pushmodels.load_checkpoint(folder).name == "deep-U"


def test_save_checkpoint_writes_a_card_even_without_training_sections(tmp_path: Path) -> None:
    model = pushmodels.create("baseline", "L", hidden=16)
    folder = save_checkpoint(model, tmp_path / "tiny", checkpoint_meta(model))
    front = _front((folder / "README.md").read_text())
    assert front["pushctl"]["model"] == "baseline" and front["pushctl"]["shape"] == "L"
    assert "model-index" not in front and "training_data" not in front  # nothing invented


@pytest.mark.slow
def test_training_writes_a_card_with_metrics_and_data(trained: dict[str, TrainResult],
                                                      medium_dataset_path: Path) -> None:
    result = trained["deep"]
    front = _front((result.out_dir / "README.md").read_text())
    assert front["training_data"]["sha256"] == load(medium_dataset_path).sha256
    assert front["training_data"]["file"] == medium_dataset_path.name
    value = front["model-index"][0]["results"][0]["metrics"][0]["value"]
    assert value == pytest.approx(result.metrics["best_val_loss_m"] * 1e3, abs=1e-3)
    assert "--epochs 60" in (result.out_dir / "README.md").read_text()


@pytest.mark.parametrize("stem", ["U", "L", "M"])
def test_dataset_cards_have_front_matter_with_the_files_sha256(stem: str) -> None:
    path = REPO / "datasets" / f"{stem}.h5"
    front = _front((REPO / "datasets" / f"{stem}.md").read_text())
    dataset = load(path)
    assert front["license"] == "mit" and front["task_categories"] == ["robotics"]
    assert {"robotics", "pushing", "pybullet"} <= set(front["tags"])
    info = front["pushctl"]
    assert info["sha256"] == dataset.sha256 == hashlib.sha256(path.read_bytes()).hexdigest()
    assert info["build_command"].startswith(f"pushctl dataset build --shape {stem}")
    assert info["file_size_bytes"] == path.stat().st_size and info["transitions"] == dataset.n_transitions

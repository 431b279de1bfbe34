"""``pushctl zoo`` driven like a user would: list, train, eval, compare, and the refusals."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from typer.testing import CliRunner

from pushctl.main import app

runner = CliRunner()
ErrorLine = Callable[[Any], str]  # the `one_error_line` fixture of conftest.py


def test_list_shows_the_pretrained_models() -> None:
    result = runner.invoke(app, ["zoo", "list", "--json"])
    assert result.exit_code == 0, result.output
    records = {r["name"]: r for r in json.loads(result.stdout)}
    assert set(records) >= {f"{m}-{s}" for m in ("baseline", "deep", "geo") for s in "ULM"}
    assert all(r["best_val_loss_mm"] < 18 for r in records.values())  # at or below the paper's curves


def test_train_then_eval_then_compare(small_dataset_path: Path, one_error_line: ErrorLine) -> None:
    result = runner.invoke(app, ["zoo", "train", "--model", "baseline", "--dataset", str(small_dataset_path),
                                 "--epochs", "3", "--out", "ck/baseline-U"])
    assert result.exit_code == 0, result.output
    assert {p.name for p in Path("ck/baseline-U").iterdir()} >= {"model.safetensors", "config.json", "history.csv",
                                                                  "loss.png"}
    assert len(Path("ck/baseline-U/history.csv").read_text().splitlines()) == 1 + 3
    again = runner.invoke(app, ["zoo", "train", "--model", "baseline", "--dataset", str(small_dataset_path),
                                "--epochs", "3", "--out", "ck/baseline-U"])
    assert "not empty" in one_error_line(again)  # nothing already written is replaced without --overwrite
    report = json.loads(runner.invoke(app, ["zoo", "eval", "ck/baseline-U", "--json"]).stdout)
    assert report["split"] == "validation" and report["one_step"]["point_error_mm"]["mean"] > 0
    compared = runner.invoke(app, ["zoo", "compare", "ck/baseline-U", "deep-U", "--dataset", str(small_dataset_path),
                                   "--plot", "cmp.png", "--csv", "cmp.csv"])
    assert compared.exit_code == 0, compared.output
    assert Path("cmp.png").stat().st_size > 0 and len(Path("cmp.csv").read_text().splitlines()) == 3


def test_a_checkpoint_for_another_shape_is_refused(small_dataset_path: Path, one_error_line: ErrorLine) -> None:
    line = one_error_line(runner.invoke(app, ["zoo", "eval", "deep-L", "--dataset", str(small_dataset_path)]))
    assert "shape" in line


def test_unknown_zoo_name_and_bad_options_are_one_line(small_dataset_path: Path, one_error_line: ErrorLine) -> None:
    assert "Did you mean" in one_error_line(runner.invoke(app, ["zoo", "eval", "deep-X"]))
    bad = runner.invoke(app, ["zoo", "train", "--model", "transformer", "--dataset", str(small_dataset_path)])
    assert "unknown model" in one_error_line(bad)
    assert "does not exist" in one_error_line(runner.invoke(app, ["zoo", "train", "--dataset", "missing.h5"]))
    assert not Path("checkpoints").exists()


def test_eval_refuses_an_incomplete_shard_folder_unless_allowed(tmp_path: Path, one_error_line) -> None:
    from pushdata.collect.build import build_dataset
    from pushdata.collect.trajectory import CollectConfig
    from pushdata.shapes import get_shape

    folder = build_dataset(get_shape("U"), tmp_path / "shards", CollectConfig(trajectories=4, steps=3, seed=2,
                                                                            workers=1), shard_size=2)
    (folder / "manifest.json").unlink()  # as a killed build leaves it
    refused = runner.invoke(app, ["zoo", "eval", "deep-U", "--dataset", str(folder)])
    assert "incomplete" in one_error_line(refused)
    allowed = runner.invoke(app, ["zoo", "eval", "deep-U", "--dataset", str(folder), "--allow-incomplete", "--json"])
    assert allowed.exit_code == 0, allowed.output
    assert json.loads(allowed.stdout)["n_transitions"] == 12

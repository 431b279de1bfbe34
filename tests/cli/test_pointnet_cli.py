"""The shape-general model from the command line, as a user meets it: train on a family, use on a new shape."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from pushctl.main import app


@pytest.fixture(scope="module")
def family(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Three generated shapes, each with a real simulated dataset (5 trajectories x 4 pushes)."""
    root = tmp_path_factory.mktemp("family")
    runner = CliRunner()
    made = runner.invoke(app, ["shape", "random", "--count", "3", "--seed", "4", "--out", str(root / "shapes")])
    assert made.exit_code == 0, made.output
    built = runner.invoke(app, ["dataset", "build", "--shape", str(root / "shapes"), "--trajectories", "5",
                                "--steps", "4", "--workers", "1", "--out", str(root / "data")])
    assert built.exit_code == 0, built.output
    return root


@pytest.mark.slow
def test_train_on_a_family_then_evaluate_finetune_and_push_a_new_shape(family: Path, tmp_path: Path,
                                                                       one_error_line) -> None:
    runner = CliRunner()
    checkpoint = tmp_path / "pointnet-any"
    trained = runner.invoke(app, ["zoo", "train", "--model", "pointnet", "--dataset", str(family / "data"),
                                  "--epochs", "3", "--out", str(checkpoint)])
    assert trained.exit_code == 0, trained.output
    assert "3 shapes" in trained.output
    meta = json.loads((checkpoint / "config.json").read_text())
    assert meta["model"]["name"] == "pointnet" and meta["shape_general"]["n_shapes"] == 3
    assert len(meta["datasets"]) == 3 and all(len(d["sha256"]) == 64 for d in meta["datasets"])

    part = tmp_path / "part.json"  # a user's shape, never seen in training
    part.write_text(json.dumps({"name": "part", "units": "mm",
                                "vertices": [[0, 0], [120, 0], [120, 40], [60, 90], [0, 40]]}))
    data = tmp_path / "part.h5"
    assert runner.invoke(app, ["dataset", "build", "--shape", str(part), "--trajectories", "6", "--steps", "4",
                               "--workers", "1", "--out", str(data)]).exit_code == 0

    evaluated = runner.invoke(app, ["zoo", "eval", str(checkpoint), "--dataset", str(data), "--json"])
    assert evaluated.exit_code == 0, evaluated.output
    report = json.loads(evaluated.stdout)
    assert report["shape"] == "part" and report["n_transitions"] > 0

    tuned = tmp_path / "pointnet-part"
    finetuned = runner.invoke(app, ["zoo", "finetune", str(checkpoint), "--dataset", str(data), "--epochs", "3",
                                    "--out", str(tuned)])
    assert finetuned.exit_code == 0, finetuned.output
    tuned_meta = json.loads((tuned / "config.json").read_text())
    assert tuned_meta["shape"]["name"] == "part"
    assert tuned_meta["model"]["config"]["views"] == 4 and tuned_meta["train"]["views"] == 4  # frame averaging
    planned = runner.invoke(app, ["control", "run", "--task", "forward", "--shape", str(part), "--checkpoint",
                                  str(tuned), "--samples", "64", "--horizon", "2", "--json", "--quiet"])
    assert planned.exit_code == 0, planned.output
    odd = runner.invoke(app, ["zoo", "finetune", str(checkpoint), "--dataset", str(data), "--epochs", "3",
                              "--views", "3", "--out", str(tmp_path / "odd")])
    assert "views=3 must be 1 or an even number" in one_error_line(odd)
    assert not (tmp_path / "odd").exists()

    run = runner.invoke(app, ["control", "run", "--task", "forward", "--shape", str(part), "--checkpoint",
                              str(checkpoint), "--samples", "64", "--horizon", "2", "--json", "--quiet"])
    assert run.exit_code == 0, run.output

    deep = runner.invoke(app, ["zoo", "finetune", "deep-U", "--dataset", str(data), "--out", str(tmp_path / "x")])
    assert "only shape-general models" in one_error_line(deep)
    assert not (tmp_path / "x").exists()

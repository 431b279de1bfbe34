"""Datasets and checkpoints shared by the pushmodels tests, built once per session with the real simulator.

The session's ``small_dataset_path`` (24 trajectories x 6 pushes, about 100 transitions: two per perimeter
point) is enough to exercise training and files but too small to learn from; the quality tests use
``medium_dataset_path`` (100 x 8, about 700 transitions, ~8 s to simulate).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from pushmodels import TrainConfig, TrainResult, list_models, train

QUICK = {"epochs": 60, "batch_size": 32, "lr": 3e-3, "seed": 1}


@pytest.fixture(scope="session")
def medium_dataset_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A real simulated U dataset (100 trajectories x 8 pushes, seed 3)."""
    from pushdata.collect.build import build_dataset
    from pushdata.collect.trajectory import CollectConfig
    from pushdata.shapes import get_shape

    out = tmp_path_factory.mktemp("data") / "U_medium.h5"
    return build_dataset(get_shape("U"), out, CollectConfig(trajectories=100, steps=8, seed=3, workers=1))


@pytest.fixture(scope="session")
def trained(medium_dataset_path: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, TrainResult]:
    """One short real training (60 epochs) per registered model, keyed by model name."""
    root = tmp_path_factory.mktemp("checkpoints")
    return {name: train(TrainConfig(model=name, **QUICK), medium_dataset_path, root / f"{name}-U")
            for name in list_models()}


@pytest.fixture(scope="session")
def deep_checkpoint(trained: dict[str, TrainResult]) -> Path:
    """Folder of the quickly trained ``deep`` model."""
    return trained["deep"].out_dir

"""Shared fixtures: every test runs in its own temp dir; one small real dataset per session."""

from __future__ import annotations

from pathlib import Path

import pytest

SMALL_TRAJECTORIES = 24
SMALL_STEPS = 6


@pytest.fixture(autouse=True)
def _work_in_tmp_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Keep every file a test writes (plots, datasets, checkpoints) inside its temp dir."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")


@pytest.fixture(scope="session")
def small_dataset_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A real simulated U dataset (24 trajectories x 6 pushes, seed 7), built once per test session."""
    from pushdata.collect.build import build_dataset
    from pushdata.collect.trajectory import CollectConfig
    from pushdata.shapes import get_shape

    out = tmp_path_factory.mktemp("data") / "U_small.h5"
    config = CollectConfig(trajectories=SMALL_TRAJECTORIES, steps=SMALL_STEPS, seed=7, workers=1)
    return build_dataset(get_shape("U"), out, config)

"""Shared fixtures: every test runs in its own temp dir; one small real dataset per session."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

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


def _write_v0_file(path: str | Path, shape: Any, records: list[Any], seed: int = 0) -> Path:
    """Write ``TrajectoryRecord``s in the pre-release ``0.1.0`` flat layout that ``pushctl dataset upgrade`` reads."""
    import json

    import h5py
    import numpy as np

    from pushdata.format import schema
    from pushdata.planar import clouds_world

    rows = [(r.states[i], r.actions[i], r.states[i + 1], r.index) for r in records for i in range(len(r.actions))]
    x_t = np.array([r[0] for r in rows])
    x_t1 = np.array([r[2] for r in rows])
    with h5py.File(path, "w") as f:
        f.attrs.update({"format": schema.FORMAT_NAME, "schema_version": "0.1.0",
                        "shape": json.dumps(shape.to_dict()), "seed": seed, "sim_config": "{}"})
        group = f.create_group("transitions")
        group["x_t"], group["u_t"], group["x_t1"] = x_t, np.array([r[1] for r in rows]), x_t1
        group["trajectory"] = np.array([r[3] for r in rows])
        group["cloud_t"] = clouds_world(shape.cloud_body, x_t).astype(np.float32)
        group["cloud_t1"] = clouds_world(shape.cloud_body, x_t1).astype(np.float32)
    return Path(path)


@pytest.fixture
def write_v0_file() -> Callable[..., Path]:
    """``write_v0_file(path, shape, records, seed=0) -> Path``: an old-schema (0.1.0) dataset file for upgrade tests."""
    return _write_v0_file

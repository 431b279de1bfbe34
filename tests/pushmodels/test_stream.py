"""The streaming torch reader covers every transition exactly once, also split across DataLoader workers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from torch.utils.data import DataLoader

from pushdata import get_shape
from pushdata.collect.trajectory import CollectConfig
from pushdata.format.manifest import write_manifest
from pushdata.format.records import TrajectoryRecord
from pushdata.format.sharded import shard_name
from pushdata.format.writer import write_dataset
from pushdata.sim.config import SimConfig
from pushmodels.stream import TransitionStream


def _shards(folder: Path, n_shards: int = 3, per_shard: int = 4, steps: int = 5) -> Path:
    shape = get_shape("U")
    rng = np.random.default_rng(0)
    folder.mkdir()
    config, sim = CollectConfig(trajectories=n_shards * per_shard, steps=steps), SimConfig()
    paths = []
    for k in range(n_shards):
        records = [TrajectoryRecord(np.c_[rng.uniform(0.4, 0.6, (steps + 1, 2)), rng.uniform(-3, 3, steps + 1)],
                                    np.c_[rng.choice(shape.reachable_indices, steps), rng.uniform(-1, 1, steps),
                                          rng.uniform(0, 0.1, steps)], "ok", i, i)
                   for i in range(k * per_shard, (k + 1) * per_shard)]
        paths.append(write_dataset(folder / shard_name("U", 0, k), shape, records, seed=0,
                                   sim_config=sim.to_dict(), collect_config=config.to_dict()))
    write_manifest(folder, shape, config, sim, paths)  # a complete build: a folder without one is refused
    return folder


def _rows(batches: list[dict[str, torch.Tensor]]) -> list[tuple[int, int]]:
    return sorted((int(t), int(s)) for b in batches for t, s in zip(b["trajectory"], b["step"]))


def test_stream_yields_every_transition_once(tmp_path: Path) -> None:
    stream = TransitionStream(_shards(tmp_path / "s"), batch_size=7, shuffle=True, seed=1, clouds=True)
    batches = list(stream)
    assert len(stream) == len(batches) == 3 * 3 and stream.n_transitions == 60  # 20 rows per shard, batches of 7
    assert _rows(batches) == [(t, s) for t in range(12) for s in range(5)]
    assert batches[0]["cloud"].shape[1:] == (64, 2) and batches[0]["state"].dtype == torch.float64
    stream.set_epoch(1)
    assert [b["trajectory"].tolist() for b in stream] != [b["trajectory"].tolist() for b in batches]


def test_dataloader_workers_split_the_shards(tmp_path: Path) -> None:
    stream = TransitionStream(_shards(tmp_path / "s"), batch_size=8)
    loader = DataLoader(stream, batch_size=None, num_workers=2)
    assert _rows(list(loader)) == [(t, s) for t in range(12) for s in range(5)]

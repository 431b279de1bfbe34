"""A streaming PyTorch dataset over pushdata files and shard folders.

:class:`TransitionStream` is a ``torch.utils.data.IterableDataset`` that yields batches of transitions as
tensors, reading one shard at a time, so a dataset far larger than memory can feed a training loop. With a
``DataLoader(num_workers=n)``, the shards are divided among the workers (each shard is read by exactly one
worker). Use ``DataLoader(stream, batch_size=None)``: the stream already yields batches.

Example::

    from torch.utils.data import DataLoader
    stream = TransitionStream("data/U_shards", batch_size=4096, shuffle=True, seed=0)
    for batch in DataLoader(stream, batch_size=None, num_workers=2):
        batch["state"], batch["action"], batch["next_state"]   # (B, 3) float64 tensors each
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import IterableDataset, get_worker_info

import pushdata
from pushdata.format.reader import Dataset

__all__ = ["TransitionStream"]


class TransitionStream(IterableDataset):
    """Batches ``{"state", "action", "next_state", "trajectory", "step"[, "cloud", "next_cloud"]}``.

    Args:
        path: a dataset file, a folder of shards or its ``manifest.json``.
        batch_size: rows per batch (the last batch of each shard may be smaller).
        clouds: also yield the world-frame clouds ``(B, N, 2)`` float32.
        shuffle: visit shards in a random order and shuffle rows within each shard (seeded; the order
            changes with :meth:`set_epoch`).
        seed: base seed of the shuffle.
    """

    def __init__(self, path: str | Path, *, batch_size: int = 4096, clouds: bool = False, shuffle: bool = False,
                 seed: int = 0) -> None:
        super().__init__()
        opened = pushdata.load(path, validate=False)
        self.shard_paths = [ds.path for ds in opened.shards]
        self.batch_size, self.clouds, self.shuffle, self.seed = batch_size, clouds, shuffle, seed
        self.epoch = 0
        shards = opened.shards
        self.n_transitions = opened.n_transitions
        self.n_batches = sum(-(-ds.n_transitions // batch_size) for ds in shards)

    def set_epoch(self, epoch: int) -> None:
        """Change the shuffle of the next pass (like ``DistributedSampler.set_epoch``)."""
        self.epoch = int(epoch)

    def __iter__(self) -> Iterator[dict[str, torch.Tensor]]:
        rng = np.random.default_rng([self.seed, self.epoch])
        order = rng.permutation(len(self.shard_paths)) if self.shuffle else np.arange(len(self.shard_paths))
        info = get_worker_info()
        if info is not None:
            order = order[info.id::info.num_workers]
        for k in order:
            shard = Dataset(self.shard_paths[k], validate=False)
            shard_rng = np.random.default_rng([self.seed, self.epoch, int(k)]) if self.shuffle else None
            for batch in shard.iter_batches(self.batch_size, clouds=self.clouds, shuffle=shard_rng is not None,
                                            seed=int(shard_rng.integers(2**31)) if shard_rng is not None else 0):
                out = {"state": torch.from_numpy(batch.state), "action": torch.from_numpy(batch.action),
                       "next_state": torch.from_numpy(batch.next_state),
                       "trajectory": torch.from_numpy(batch.trajectory), "step": torch.from_numpy(batch.step)}
                if batch.shape_index is not None:  # a multi-shape file (schema 1.1) mixes shapes in a batch
                    out["shape_index"] = torch.from_numpy(batch.shape_index)
                if batch.cloud is not None and batch.next_cloud is not None:
                    out["cloud"] = torch.from_numpy(batch.cloud)
                    out["next_cloud"] = torch.from_numpy(batch.next_cloud)
                yield out

    def __len__(self) -> int:
        """Number of batches in one pass (what ``len(DataLoader(stream, batch_size=None))`` reports)."""
        return int(self.n_batches)

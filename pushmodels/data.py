"""From a dataset file to the arrays the trainer and the evaluator use, and the split by trajectory."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pushdata.errors import DatasetError
from pushdata.format.protocol import DatasetLike

__all__ = ["TransitionArrays", "read_transitions", "split_by_trajectory", "dataset_info"]


@dataclass(frozen=True)
class TransitionArrays:
    """Valid transitions of a dataset (``N`` rows, world frame, float64; see :class:`pushdata.format.Transitions`).

    Attributes:
        state, action, next_state: ``(N, 3)``; trajectory, step: ``(N,)`` int64.
    """

    state: np.ndarray
    action: np.ndarray
    next_state: np.ndarray
    trajectory: np.ndarray
    step: np.ndarray

    def __len__(self) -> int:
        return len(self.state)

    def select(self, trajectories: np.ndarray) -> TransitionArrays:
        """The rows whose trajectory id is in ``trajectories``."""
        mask = np.isin(self.trajectory, np.asarray(trajectories))
        return TransitionArrays(self.state[mask], self.action[mask], self.next_state[mask],
                                self.trajectory[mask], self.step[mask])


def read_transitions(dataset: DatasetLike) -> TransitionArrays:
    """All valid transitions of an opened dataset of one shape, without clouds; refuses an empty dataset and a
    multi-shape one (a per-shape model would mix the shapes' push points)."""
    if len(dataset.shapes) > 1:
        raise DatasetError(f"{str(dataset.path)!r} holds {len(dataset.shapes)} shapes; per-shape models learn one "
                           "shape: train the shape-general model (`pushctl zoo train --model pointnet`) on it, or a "
                           "dataset of one shape.")
    t = dataset.transitions(clouds=False)
    if len(t) == 0:
        raise DatasetError(f"{str(dataset.path)!r} holds no transitions; build a larger dataset.")
    return TransitionArrays(np.asarray(t.state, np.float64), np.asarray(t.action, np.float64),
                            np.asarray(t.next_state, np.float64), np.asarray(t.trajectory, np.int64),
                            np.asarray(t.step, np.int64))


def split_by_trajectory(
    trajectory: np.ndarray, val_fraction: float, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """Split trajectory ids into train and validation sets, seeded; whole trajectories go to one side.

    Args:
        trajectory: ``(N,)`` trajectory id of each transition.
        val_fraction: fraction of the distinct trajectories to hold out (rounded, at least 1).
        seed: seed of the ``numpy.random.Generator`` that shuffles the ids.

    Returns:
        ``(train_ids, val_ids)``, each sorted.

    Raises:
        DatasetError: fewer than two trajectories have transitions.
    """
    ids = np.unique(np.asarray(trajectory, dtype=np.int64))
    if len(ids) < 2:
        raise DatasetError(f"a train/validation split by trajectory needs at least 2 trajectories with "
                           f"transitions, the dataset has {len(ids)}; collect more trajectories.")
    n_val = int(np.clip(round(val_fraction * len(ids)), 1, len(ids) - 1))
    shuffled = np.random.default_rng(seed).permutation(ids)
    return np.sort(shuffled[n_val:]), np.sort(shuffled[:n_val])


def dataset_info(dataset: DatasetLike, checkpoint_dir: str | Path | None = None) -> dict[str, object]:
    """Provenance of a dataset for ``config.json``: path, SHA-256, schema version, sizes and seed.

    ``path_from_checkpoint`` (the dataset's path relative to ``checkpoint_dir``) lets a checkpoint find its
    dataset again after the project is cloned or moved, as long as both move together.
    """
    import os

    resolved = Path(dataset.path).resolve()
    relative = os.path.relpath(resolved, Path(checkpoint_dir).resolve()) if checkpoint_dir is not None else None
    return {
        "path": str(resolved),
        "path_from_checkpoint": relative,
        "sha256": dataset.sha256,
        "schema_version": dataset.schema_version,
        "n_trajectories": int(dataset.n_trajectories),
        "n_transitions": int(dataset.n_transitions),
        "seed": int(dataset.seed),
        "sim_config": dataset.sim_config,
    }

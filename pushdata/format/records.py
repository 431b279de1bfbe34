"""Plain records that flow between the collector, the writer and the readers.

:class:`TrajectoryRecord` is one collected trajectory (what the collector hands to the writer);
:class:`Transitions` is a batch of valid transitions as flat numpy arrays (what readers return).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["TrajectoryRecord", "Transitions", "concat_transitions", "iter_transition_batches"]


@dataclass(frozen=True)
class TrajectoryRecord:
    """One collected trajectory, as the collector hands it to the writer.

    Attributes:
        states: ``(T+1, 3)`` world-frame states ``[x, y, theta]`` (m, rad); ``T`` may be 0.
        actions: ``(T, 3)`` actions ``[p, phi, l]`` taken between consecutive states.
        status: ``"ok"`` or the failure reason that ended the trajectory early.
        seed: seed of the trajectory's random generator.
        index: index of the trajectory in its build.
        shape_index: which shape of a multi-shape file it pushes (0 for a file of one shape).
    """

    states: np.ndarray
    actions: np.ndarray
    status: str
    seed: int
    index: int
    shape_index: int = 0


@dataclass(frozen=True)
class Transitions:
    """Valid transitions as flat numpy arrays (``N`` rows; world frame, m and rad).

    ``state``/``next_state`` ``(N, 3)`` float64, ``action`` ``(N, 3)`` float64 ``[p, phi, l]``,
    ``trajectory`` and ``step`` ``(N,)`` int64, ``cloud``/``next_cloud`` ``(N, n_cloud, 2)`` float32 or None,
    ``shape_index`` ``(N,)`` int64: the row's shape in the dataset's ``shapes`` (all 0 for one shape).
    """

    state: np.ndarray
    action: np.ndarray
    next_state: np.ndarray
    trajectory: np.ndarray
    step: np.ndarray
    cloud: np.ndarray | None = None
    next_cloud: np.ndarray | None = None
    shape_index: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.state)


def iter_transition_batches(ds: Any, batch_size: int, clouds: bool,
                            rng: np.random.Generator | None) -> Iterator[Transitions]:
    """Yield ``batch_size``-row :class:`Transitions` of one opened file (rows shuffled by ``rng`` when given)."""
    t = ds.transitions(clouds=clouds)
    order = rng.permutation(len(t)) if rng is not None else np.arange(len(t))
    for lo in range(0, len(t), batch_size):
        rows = order[lo:lo + batch_size]
        yield Transitions(
            t.state[rows], t.action[rows], t.next_state[rows], t.trajectory[rows], t.step[rows],
            None if t.cloud is None else t.cloud[rows], None if t.next_cloud is None else t.next_cloud[rows],
            None if t.shape_index is None else t.shape_index[rows],
        )
    ds.__dict__.pop("states", None)  # drop this shard's arrays before the next shard is read
    ds.__dict__.pop("actions", None)


def concat_transitions(parts: Sequence[Transitions]) -> Transitions:
    """Concatenate batches row-wise (clouds kept only when every part has them)."""

    def cat(name: str) -> Any:
        arrays = [getattr(p, name) for p in parts]
        return None if any(a is None for a in arrays) else np.concatenate(arrays)

    return Transitions(cat("state"), cat("action"), cat("next_state"), cat("trajectory"), cat("step"),
                       cat("cloud"), cat("next_cloud"), cat("shape_index"))

"""What every opened dataset offers, whether it is one file or a folder of shards.

:class:`DatasetLike` is the reading interface shared by :class:`~pushdata.format.reader.Dataset` (one file)
and :class:`~pushdata.format.sharded.ShardedDataset` (a folder of shards), in the spirit of Minari's
storage/dataset split: callers (training, evaluation, the CLI) program against it and never ask which kind
they hold. ``shards`` is the list of single files behind the dataset (``[self]`` for one file), each a
:class:`DatasetFile`, the lower-level view that validation reads.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from pushdata.format.records import Transitions
from pushdata.shapes.shape import Shape

__all__ = ["DatasetLike", "DatasetFile"]


@runtime_checkable
class DatasetLike(Protocol):
    """An opened dataset: metadata in memory, arrays read on demand (world frame, m and rad).

    ``shape`` is the dataset's shape (the first, for a schema-1.1 file of several); ``shapes`` all of them, and
    each transition's ``shape_index`` points into it.
    """

    path: Path
    shape: Shape
    shapes: list[Shape]
    schema_version: str
    sim_config: dict[str, Any]
    collect_config: dict[str, Any]
    seed: int

    @property
    def shards(self) -> Sequence[DatasetFile]:
        """The single files behind this dataset, in order (``[self]`` for one file)."""
        ...

    @property
    def n_trajectories(self) -> int:
        """Trajectories, failed ones included."""
        ...

    @property
    def n_transitions(self) -> int:
        """Stored (valid) transitions."""
        ...

    @property
    def n_failed(self) -> int:
        """Trajectories that a simulator failure ended early."""
        ...

    @property
    def sha256(self) -> str:
        """A SHA-256 (hex) identifying the data's bytes."""
        ...

    def transitions(self, *, clouds: bool = False) -> Transitions:
        """All transitions as flat arrays."""
        ...

    def iter_batches(self, batch_size: int = 4096, *, clouds: bool = False, shuffle: bool = False,
                     seed: int = 0) -> Iterator[Transitions]:
        """Stream transitions in batches (seeded shuffle when asked)."""
        ...

    def to_pandas(self, *, clouds: bool = False) -> Any:
        """One row per transition, columns named after the paper's symbols."""
        ...

    def validation_problems(self) -> list[str]:
        """Every validation problem (empty when valid)."""
        ...

    def summary(self) -> dict[str, Any]:
        """A readable summary (what ``pushctl dataset info`` prints)."""
        ...


class DatasetFile(Protocol):
    """One dataset file as the validator sees it: its stored tables and array metadata."""

    path: Path
    shape: Shape
    shapes: list[Shape]
    trajectory_shape: np.ndarray
    sim_config: dict[str, Any]
    state_offsets: np.ndarray
    status: np.ndarray
    trajectory_seed: np.ndarray
    trajectory_index: np.ndarray
    stored_shape_tables: dict[str, np.ndarray]
    states_shape: tuple[int, ...]
    states_dtype: Any
    actions_shape: tuple[int, ...]
    actions_dtype: Any
    cloud_shape: tuple[int, ...]
    cloud_dtype: Any
    declared_counts: tuple[int, int]

    @property
    def n_transitions(self) -> int:
        """Stored (valid) transitions of this file."""
        ...

    @property
    def states(self) -> np.ndarray:
        """All states ``(n_states, 3)``."""
        ...

    @property
    def actions(self) -> np.ndarray:
        """All actions ``(n_transitions, 3)``."""
        ...

    def read_clouds(self) -> np.ndarray:
        """The stored world-frame clouds ``(n_states, N, 2)``."""
        ...

"""Training configuration: one frozen dataclass, stored in every checkpoint's ``config.json``."""

from __future__ import annotations

import numbers
from dataclasses import asdict, dataclass, field
from typing import Any

from pushdata.config import check_config_keys
from pushdata.errors import ConfigError

__all__ = ["TrainConfig", "SCHEDULES"]

SCHEDULES = ("plateau", "onecycle")
"""Learning-rate schedules: ``"plateau"`` (ReduceLROnPlateau on the validation loss, the paper's "dynamic
lowering") and ``"onecycle"`` (one-cycle: warm up to ``lr`` over the first 5 % of the steps, then cosine
annealing to ``lr / 25e4``, stepped per batch; independent of the validation loss)."""


@dataclass(frozen=True)
class TrainConfig:
    """How to train a dynamics model (the paper: Adam with "dynamic lowering of the learning rate").

    Attributes:
        model: registry name (``"baseline"`` or ``"deep"``).
        model_config: architecture options passed to :func:`pushmodels.create` (e.g. ``{"hidden": 300}``).
        epochs: passes over the training split; ``None`` uses the model's default (baseline 100, deep 200).
        batch_size: transitions per optimisation step (the last batch of an epoch may be smaller).
        lr: initial Adam learning rate (the peak one under ``"onecycle"``); ``None`` uses the model's default
            (1e-3 for baseline and deep, 3e-3 for geo).
        weight_decay: decoupled (AdamW-style) weight decay; 0 disables it.
        lr_factor: ``"plateau"``: factor applied to the learning rate when the validation loss stalls.
        lr_patience: ``"plateau"``: epochs without validation improvement before the learning rate is lowered.
        min_lr: ``"plateau"``: floor of the learning rate.
        val_fraction: fraction of *trajectories* held out for validation (whole trajectories, unseen).
        split_seed: seed of the train/validation split.
        seed: seed of the weight initialisation, the batch order and dropout.
        early_stopping: stop after this many epochs without validation improvement (``None``: never).
        restore_best: end with the weights of the epoch with the lowest validation loss.
        device: torch device for training (``"cpu"``, ``"cuda"``).
        num_threads: torch CPU threads during training, restored afterwards (``None``: leave torch's
            setting). Default 1: the small matrices of these networks gain nothing from more threads, and one
            thread stays fast when other processes share the CPU (two threads were up to 4x slower then).
        schedule: learning-rate schedule, one of :data:`SCHEDULES`; ``None`` uses the model's default
            (``"plateau"`` for baseline and deep, ``"onecycle"`` for geo).
    """

    model: str = "deep"
    model_config: dict[str, Any] = field(default_factory=dict)
    epochs: int | None = None
    batch_size: int = 64
    lr: float | None = None
    weight_decay: float = 0.0
    lr_factor: float = 0.5
    lr_patience: int = 10
    min_lr: float = 1e-5
    val_fraction: float = 0.2
    split_seed: int = 0
    seed: int = 0
    early_stopping: int | None = None
    restore_best: bool = True
    device: str = "cpu"
    num_threads: int | None = 1
    schedule: str | None = None

    def __post_init__(self) -> None:
        from pushmodels._registry import get_model_entry

        get_model_entry(self.model)
        if not isinstance(self.model_config, dict):
            raise ConfigError(f"model_config must be a dict of architecture options, got {self.model_config!r}.")
        _int(self, "epochs", 1, optional=True)
        _int(self, "batch_size", 2)
        _int(self, "lr_patience", 0)
        _int(self, "split_seed", 0)
        _int(self, "seed", 0)
        _int(self, "early_stopping", 1, optional=True)
        _int(self, "num_threads", 1, optional=True)
        if self.lr is not None:
            _float(self, "lr", 0.0, 1.0, low_open=True)
        _float(self, "weight_decay", 0.0, 1.0)
        _float(self, "lr_factor", 0.0, 1.0, low_open=True, high_open=True)
        _float(self, "min_lr", 0.0, 1.0)
        _float(self, "val_fraction", 0.0, 0.9, low_open=True)
        if not isinstance(self.restore_best, bool):
            raise ConfigError(f"restore_best must be true or false, got {self.restore_best!r}.")
        if self.schedule is not None and self.schedule not in SCHEDULES:
            raise ConfigError(f"schedule must be one of {list(SCHEDULES)} or None (the model's default), "
                              f"got {self.schedule!r}.")
        if not isinstance(self.device, str) or not self.device:
            raise ConfigError(f"device must be a torch device name such as 'cpu' or 'cuda', got {self.device!r}.")

    def resolved_epochs(self) -> int:
        """``epochs``, or the model's default when unset."""
        from pushmodels._registry import get_model_entry

        return self.epochs if self.epochs is not None else get_model_entry(self.model).default_epochs

    def resolved_lr(self) -> float:
        """``lr``, or the model's default when unset."""
        from pushmodels._registry import get_model_entry

        return self.lr if self.lr is not None else get_model_entry(self.model).default_lr

    def resolved_schedule(self) -> str:
        """``schedule``, or the model's default when unset."""
        from pushmodels._registry import get_model_entry

        return self.schedule if self.schedule is not None else get_model_entry(self.model).default_schedule

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON dict (stored in ``config.json`` under ``"train"``)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrainConfig:
        """Inverse of :meth:`to_dict`; unknown keys raise :class:`ConfigError` listing the valid ones."""
        check_config_keys(cls, data)
        return cls(**data)


def _int(config: TrainConfig, name: str, low: int, *, optional: bool = False) -> None:
    value = getattr(config, name)
    if value is None and optional:
        return
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < low:
        raise ConfigError(f"{name} must be an integer >= {low}{' or None' if optional else ''}, got {value!r}.")
    object.__setattr__(config, name, int(value))


def _float(config: TrainConfig, name: str, low: float, high: float, *, low_open: bool = False,
           high_open: bool = False) -> None:
    value = getattr(config, name)
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ConfigError(f"{name} must be a number, got {value!r}.")
    value = float(value)
    ok = (value > low if low_open else value >= low) and (value < high if high_open else value <= high)
    if not ok:
        interval = f"{'(' if low_open else '['}{low}, {high}{')' if high_open else ']'}"
        raise ConfigError(f"{name} must be in {interval}, got {value!r}.")
    object.__setattr__(config, name, value)

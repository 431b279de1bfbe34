"""Training a dynamics model on a dataset file, and writing its checkpoint folder.

The loop is kept lean so that ``deep`` trains 200 epochs on the paper's 2000 transitions in seconds on a
CPU: the inputs of every transition are computed once, all tensors live on the training device, batches
are index gathers from a seeded permutation (no DataLoader), and losses are read back once per epoch.

Determinism: the weight initialisation, the batch order and dropout all draw from torch's generator seeded
with ``config.seed`` inside :func:`torch.random.fork_rng`, so the caller's global RNG state is untouched and
the same seed, data and machine give the same weights.
"""

from __future__ import annotations

import csv
import io
import math
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import torch

from pushdata.errors import ConfigError
from pushdata.format import DatasetLike
from pushdata.format.loader import load as load_dataset
from pushmodels._factory import create
from pushmodels.base import DynamicsModel
from pushmodels.checkpoint import (
    HISTORY_FILE,
    LOSS_PLOT_FILE,
    checkpoint_meta,
    prepare_out_dir,
    save_checkpoint,
)
from pushmodels.config import TrainConfig
from pushmodels.data import TransitionArrays, dataset_info, read_transitions, split_by_trajectory
from pushmodels.devices import resolve_device
from pushmodels.loss import point_errors
from pushmodels.planar import relative_pose
from pushmodels.plots import loss_curve_png

__all__ = ["EpochStats", "TrainResult", "fit", "train", "seeded"]


@dataclass(frozen=True)
class EpochStats:
    """What a training callback receives after each epoch (losses are mean point distances in m)."""

    epoch: int
    epochs: int
    train_loss_m: float
    val_loss_m: float
    best_val_loss_m: float
    best_epoch: int
    lr: float
    epoch_time_s: float
    elapsed_s: float


@dataclass(frozen=True)
class TrainResult:
    """Outcome of :func:`train`.

    Attributes:
        out_dir: the checkpoint folder written.
        model: the trained model, in eval mode.
        history: one :class:`EpochStats` per epoch run.
        metrics: final metrics (also in ``config.json``): best/final losses, epochs, time.
        validation_trajectories: held-out trajectory ids.
    """

    out_dir: Path
    model: DynamicsModel
    history: list[EpochStats]
    metrics: dict[str, Any]
    validation_trajectories: list[int]


Callback = Callable[[EpochStats], None]


@contextmanager
def seeded(seed: int, device: str | torch.device = "cpu") -> Iterator[None]:
    """Run a block with torch's global generator(s) seeded, restoring the caller's RNG state afterwards."""
    device = torch.device(device)
    devices = [device.index or 0] if device.type == "cuda" else []
    with torch.random.fork_rng(devices=devices):
        torch.manual_seed(seed)
        yield


@dataclass(frozen=True)
class _Tensors:
    """Normalised network inputs, point indices and body-frame targets of a set of transitions."""

    features: torch.Tensor
    point: torch.Tensor
    target: torch.Tensor

    def __len__(self) -> int:
        return len(self.target)


def _tensors(model: DynamicsModel, arrays: TransitionArrays, device: torch.device) -> _Tensors:
    """Normalised features, point indices and body-frame targets, computed once, on ``device``."""
    state = torch.from_numpy(arrays.state)
    target = relative_pose(state, torch.from_numpy(arrays.next_state)).float()
    with torch.no_grad():
        features, p = model.features(state.float().to(device), torch.from_numpy(arrays.action).float().to(device))
    return _Tensors(features.contiguous(), p.contiguous(), target.to(device))


def _batch_sizes(n: int, batch_size: int) -> list[int]:
    """Sizes of the batches of one epoch; a lone last sample is merged (BatchNorm needs 2 rows)."""
    sizes = [batch_size] * (n // batch_size) + ([n % batch_size] if n % batch_size else [])
    if len(sizes) > 1 and sizes[-1] < 2:
        sizes[-2] += sizes.pop()
    return sizes


def _point_errors(model: DynamicsModel, data: _Tensors, index: torch.Tensor | None = None) -> torch.Tensor:
    """Per-transition mean point distance (m) of the model's predicted displacement (rows ``index`` or all)."""
    features, point, target = ((data.features, data.point, data.target) if index is None else
                               (data.features[index], data.point[index], data.target[index]))
    delta = model.network(features, point) * model.output_std + model.output_mean
    return point_errors(delta, target, model.cloud_body)


class _Schedule:
    """The learning-rate schedule of ``config`` (:data:`pushmodels.config.SCHEDULES`), decided once.

    ``"plateau"``: ReduceLROnPlateau on the validation loss, stepped per epoch; ``"onecycle"``: OneCycleLR up
    to the learning rate over the first 5 % of ``total_steps`` batches, then cosine annealing, stepped per batch.
    """

    def __init__(self, optimizer: torch.optim.Optimizer, config: TrainConfig, total_steps: int) -> None:
        if config.resolved_schedule() == "onecycle":
            cycle = torch.optim.lr_scheduler.OneCycleLR(optimizer, max_lr=config.resolved_lr(),
                                                        total_steps=max(1, total_steps), pct_start=0.05)
            self.after_batch: Callable[[], Any] = cycle.step
            self.after_epoch: Callable[[float], Any] = _ignore_loss
        else:
            plateau = torch.optim.lr_scheduler.ReduceLROnPlateau(
                optimizer, mode="min", factor=config.lr_factor, patience=config.lr_patience, min_lr=config.min_lr
            )
            self.after_batch, self.after_epoch = _nothing, plateau.step


def _nothing() -> None:
    return None


def _ignore_loss(val_loss: float) -> None:
    del val_loss


def _optimizer(model: DynamicsModel, config: TrainConfig, total_steps: int) -> tuple[torch.optim.Optimizer, _Schedule]:
    """Adam with decoupled weight decay, and the learning-rate schedule over ``total_steps`` batches."""
    optimizer = torch.optim.Adam(model.parameters(), lr=config.resolved_lr(), weight_decay=config.weight_decay,
                                 decoupled_weight_decay=True)
    return optimizer, _Schedule(optimizer, config, total_steps)


def _train_epoch(model: DynamicsModel, data: _Tensors, sizes: list[int], optimizer: torch.optim.Optimizer,
                 schedule: _Schedule) -> float:
    """One pass over ``data`` in a seeded random order, in training mode; returns the mean loss (m)."""
    model.train()
    order = torch.randperm(len(data)).to(model.device)
    total = torch.zeros((), device=model.device)
    for index in torch.split(order, sizes):
        errors = _point_errors(model, data, index)
        optimizer.zero_grad(set_to_none=True)
        errors.mean().backward()
        optimizer.step()
        schedule.after_batch()
        total += errors.detach().sum()
    return float(total) / len(data)


def _validation_loss(model: DynamicsModel, data: _Tensors) -> float:
    """Mean point distance (m) over ``data``, in eval mode, without gradients."""
    model.eval()
    with torch.no_grad():
        return float(_point_errors(model, data).mean())


class _Best:
    """The best validation loss so far, its epoch and (when kept) a copy of the weights."""

    def __init__(self, keep_weights: bool) -> None:
        self.loss, self.epoch = math.inf, 0
        self._keep = keep_weights
        self._state: dict[str, torch.Tensor] | None = None

    def update(self, model: DynamicsModel, loss: float, epoch: int) -> None:
        if loss < self.loss:
            self.loss, self.epoch = loss, epoch
            if self._keep:
                self._state = {k: v.detach().clone() for k, v in model.state_dict().items()}

    def restore(self, model: DynamicsModel) -> None:
        if self._state is not None:
            model.load_state_dict(self._state)


def fit(
    model: DynamicsModel,
    train_arrays: TransitionArrays,
    val_arrays: TransitionArrays,
    config: TrainConfig,
    *,
    callback: Callback | None = None,
) -> list[EpochStats]:
    """Train ``model`` in place on in-memory transitions (no files); returns the per-epoch history.

    Sets the model's normalisation from ``train_arrays``, minimises the pose loss (mean point distance
    in the body frame of ``x_t``, equal to the world-frame loss (3)) with Adam and the schedule of
    ``config`` (ReduceLROnPlateau on the validation loss, or one-cycle), optionally stops early, and ends in
    eval mode with the best weights when ``config.restore_best``. Call it inside :func:`seeded` for
    reproducible results (``train`` does).
    """
    if len(train_arrays) < 2 or len(val_arrays) < 1:
        raise ConfigError(f"need at least 2 training and 1 validation transitions, got {len(train_arrays)} "
                          f"and {len(val_arrays)}.")
    model.fit_normalization(*(torch.from_numpy(a) for a in (train_arrays.state, train_arrays.action,
                                                              train_arrays.next_state)))
    train_data, val_data = _tensors(model, train_arrays, model.device), _tensors(model, val_arrays, model.device)
    epochs, sizes = config.resolved_epochs(), _batch_sizes(len(train_data), config.batch_size)
    optimizer, schedule = _optimizer(model, config, epochs * len(sizes))
    history: list[EpochStats] = []
    best = _Best(keep_weights=config.restore_best)
    start = time.perf_counter()
    for epoch in range(1, epochs + 1):
        tic = time.perf_counter()
        train_loss = _train_epoch(model, train_data, sizes, optimizer, schedule)
        val_loss = _validation_loss(model, val_data)
        schedule.after_epoch(val_loss)
        best.update(model, val_loss, epoch)
        now = time.perf_counter()
        stats = EpochStats(epoch, epochs, train_loss, val_loss, best.loss, best.epoch,
                           float(optimizer.param_groups[0]["lr"]), now - tic, now - start)
        history.append(stats)
        if callback is not None:
            callback(stats)
        if config.early_stopping is not None and epoch - best.epoch >= config.early_stopping:
            break
    best.restore(model)
    model.eval()
    return history


@dataclass(frozen=True)
class _Split:
    """The training and validation transitions of a dataset, split by trajectory."""

    train: TransitionArrays
    val: TransitionArrays
    train_ids: list[int]
    val_ids: list[int]

    def record(self, config: TrainConfig) -> dict[str, Any]:
        """The ``split`` section of ``config.json``."""
        return {
            "seed": config.split_seed,
            "val_fraction": config.val_fraction,
            "validation_trajectories": self.val_ids,
            "n_train_trajectories": len(self.train_ids),
            "n_train_transitions": len(self.train),
            "n_val_transitions": len(self.val),
        }


def _split(dataset: DatasetLike, config: TrainConfig) -> _Split:
    """Read every transition of ``dataset`` and hold out ``config.val_fraction`` of its trajectories."""
    arrays = read_transitions(dataset)
    train_ids, val_ids = split_by_trajectory(arrays.trajectory, config.val_fraction, config.split_seed)
    return _Split(arrays.select(train_ids), arrays.select(val_ids), [int(i) for i in train_ids],
                  [int(i) for i in val_ids])


@contextmanager
def _torch_threads(n: int | None) -> Iterator[None]:
    """Run a block with ``n`` torch threads (unchanged when None), restoring the caller's count afterwards."""
    threads = torch.get_num_threads()
    try:
        if n is not None:
            torch.set_num_threads(n)
        yield
    finally:
        torch.set_num_threads(threads)


def _metrics(history: list[EpochStats], model: DynamicsModel, config: TrainConfig) -> dict[str, Any]:
    """The final metrics of a training run (``TrainResult.metrics``, also in ``config.json``)."""
    best = min(history, key=lambda s: s.val_loss_m)
    return {
        "best_val_loss_m": best.val_loss_m,
        "best_epoch": best.epoch,
        "final_train_loss_m": history[-1].train_loss_m,
        "final_val_loss_m": history[-1].val_loss_m,
        "epochs_run": len(history),
        "train_time_s": history[-1].elapsed_s,
        "restored_best": config.restore_best,
        "n_parameters": model.n_parameters(),
    }


def train(
    config: TrainConfig,
    dataset_path: str | Path,
    out_dir: str | Path,
    *,
    callback: Callback | None = None,
    overwrite: bool = False,
    allow_incomplete: bool = False,
) -> TrainResult:
    """Train ``config.model`` on a dataset file and write a checkpoint folder.

    The split is by trajectory (``config.val_fraction`` of them, drawn with ``config.split_seed``), so the
    validation trajectories are unseen. The folder gets ``model.safetensors``, ``config.json`` (see
    :mod:`pushmodels.checkpoint`), ``history.csv`` (epoch, train_loss_m, val_loss_m, lr, epoch_time_s,
    elapsed_s) and ``loss.png`` (log-scale training and validation loss).

    Args:
        config: the training configuration.
        dataset_path: a pushdata ``.h5`` file.
        out_dir: the checkpoint folder to create (must be empty or new unless ``overwrite``).
        callback: called with an :class:`EpochStats` after every epoch (the CLI draws its progress bar
            from it; the library prints nothing).
        overwrite: replace the checkpoint files of an existing folder.
        allow_incomplete: train on a shard folder without a manifest (an interrupted build).

    A failure (or Ctrl-C) before the checkpoint is complete removes the folder this call created.

    Raises:
        DatasetError: the dataset cannot be read, is an incomplete shard folder, or has fewer than 2
            trajectories.
        CheckpointError: ``out_dir`` is not empty.
        ConfigError: a bad device or model option.
    """
    dataset = load_dataset(dataset_path, allow_incomplete=allow_incomplete)  # fails before any folder is made
    device = resolve_device(config.device)
    out = Path(out_dir)
    created = [p for p in (out, *out.parents) if not p.exists()]  # the folders prepare_out_dir will make
    prepare_out_dir(out_dir, overwrite=overwrite)
    try:
        return _train_into(config, dataset, out_dir, device, callback)
    except BaseException:
        _remove_unfinished(created)
        raise


def _remove_unfinished(created: list[Path]) -> None:
    """Remove the folders this run created for a checkpoint it did not finish (staged files included)."""
    if created:
        for staged in created[0].glob(".*.partial"):
            staged.unlink(missing_ok=True)
    for folder in created:  # innermost first
        try:
            folder.rmdir()  # only when empty: never remove files this run did not write
        except OSError:
            return


def _train_into(config: TrainConfig, dataset: Any, out_dir: str | Path, device: torch.device,
                callback: Callback | None) -> TrainResult:
    split = _split(dataset, config)
    with _torch_threads(config.num_threads), seeded(config.seed, device):
        model = create(config.model, dataset.shape, device=device, **config.model_config)
        history = fit(model, split.train, split.val, config, callback=callback)
    metrics = _metrics(history, model, config)
    resolved = dict(config.to_dict(), lr=config.resolved_lr(), schedule=config.resolved_schedule())
    meta = checkpoint_meta(model, train=resolved, dataset=dataset_info(dataset, out_dir),
                           split=split.record(config), metrics=metrics)
    title = f"{config.model} on {dataset.shape.name} ({len(split.train)} training transitions)"
    files = {
        HISTORY_FILE: _history_csv(history),
        LOSS_PLOT_FILE: loss_curve_png([s.train_loss_m for s in history], [s.val_loss_m for s in history],
                                       title=title),
    }
    out = save_checkpoint(model, out_dir, meta, extra_files=files, overwrite=True)
    return TrainResult(out, model, history, metrics, split.val_ids)


def _history_csv(history: list[EpochStats]) -> bytes:
    columns = ["epoch", "train_loss_m", "val_loss_m", "lr", "epoch_time_s", "elapsed_s"]
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for stats in history:
        row = asdict(stats)
        writer.writerow({k: (f"{row[k]:.9g}" if isinstance(row[k], float) else row[k]) for k in columns})
    return buffer.getvalue().encode()

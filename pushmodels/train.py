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
from pushmodels.plots import loss_curve_png
from pushmodels.poses import relative_pose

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


def _tensors(model: DynamicsModel, arrays: TransitionArrays, device: torch.device) -> tuple[torch.Tensor, ...]:
    """Normalised features, point indices and body-frame targets, computed once, on ``device``."""
    state = torch.from_numpy(arrays.state)
    target = relative_pose(state, torch.from_numpy(arrays.next_state)).float()
    with torch.no_grad():
        features, p = model.features(state.float().to(device), torch.from_numpy(arrays.action).float().to(device))
    return features.contiguous(), p.contiguous(), target.to(device)


def _batch_sizes(n: int, batch_size: int) -> list[int]:
    """Sizes of the batches of one epoch; a lone last sample is merged (BatchNorm needs 2 rows)."""
    sizes = [batch_size] * (n // batch_size) + ([n % batch_size] if n % batch_size else [])
    if len(sizes) > 1 and sizes[-1] < 2:
        sizes[-2] += sizes.pop()
    return sizes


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
    in the body frame of ``x_t``, equal to the world-frame loss (3)) with Adam and ReduceLROnPlateau on the
    validation loss, optionally stops early, and ends in eval mode with the best weights when
    ``config.restore_best``. Call it inside :func:`seeded` for reproducible results (``train`` does).
    """
    if len(train_arrays) < 2 or len(val_arrays) < 1:
        raise ConfigError(f"need at least 2 training and 1 validation transitions, got {len(train_arrays)} "
                          f"and {len(val_arrays)}.")
    device = model.device
    state = torch.from_numpy(train_arrays.state)
    model.fit_normalization(state, torch.from_numpy(train_arrays.action), torch.from_numpy(train_arrays.next_state))
    x_train, p_train, y_train = _tensors(model, train_arrays, device)
    x_val, p_val, y_val = _tensors(model, val_arrays, device)
    cloud, out_mean, out_std = model.cloud_body, model.output_mean, model.output_std
    optimizer = torch.optim.Adam(model.parameters(), lr=config.lr, weight_decay=config.weight_decay,
                                 decoupled_weight_decay=True)
    scheduler = torch.optim.lr_scheduler.ReduceLROnPlateau(
        optimizer, mode="min", factor=config.lr_factor, patience=config.lr_patience, min_lr=config.min_lr
    )
    epochs = config.resolved_epochs()
    sizes = _batch_sizes(len(train_arrays), config.batch_size)
    history: list[EpochStats] = []
    best, best_epoch, best_state = math.inf, 0, None
    start = time.perf_counter()
    for epoch in range(1, epochs + 1):
        tic = time.perf_counter()
        model.train()
        order = torch.randperm(len(train_arrays)).to(device)
        total = torch.zeros((), device=device)
        for index in torch.split(order, sizes):
            delta = model.network(x_train[index], p_train[index]) * out_std + out_mean
            errors = point_errors(delta, y_train[index], cloud)
            loss = errors.mean()
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            total += errors.detach().sum()
        model.eval()
        with torch.no_grad():
            delta = model.network(x_val, p_val) * out_std + out_mean
            val_loss = float(point_errors(delta, y_val, cloud).mean())
        train_loss = float(total) / len(train_arrays)
        scheduler.step(val_loss)
        if val_loss < best:
            best, best_epoch = val_loss, epoch
            if config.restore_best:
                best_state = {k: v.detach().clone() for k, v in model.state_dict().items()}
        now = time.perf_counter()
        stats = EpochStats(epoch, epochs, train_loss, val_loss, best, best_epoch,
                           float(optimizer.param_groups[0]["lr"]), now - tic, now - start)
        history.append(stats)
        if callback is not None:
            callback(stats)
        if config.early_stopping is not None and epoch - best_epoch >= config.early_stopping:
            break
    if best_state is not None:
        model.load_state_dict(best_state)
    model.eval()
    return history


def train(
    config: TrainConfig,
    dataset_path: str | Path,
    out_dir: str | Path,
    *,
    progress: bool = False,
    callback: Callback | None = None,
    overwrite: bool = False,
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
        progress: show a rich progress bar on stderr (for interactive use; the CLI passes a callback).
        callback: called with an :class:`EpochStats` after every epoch.
        overwrite: replace the checkpoint files of an existing folder.

    Raises:
        DatasetError: the dataset cannot be read or has fewer than 2 trajectories.
        CheckpointError: ``out_dir`` is not empty.
        ConfigError: a bad device or model option.
    """
    dataset = load_dataset(dataset_path)  # a missing or bad dataset fails before any folder is made
    prepare_out_dir(out_dir, overwrite=overwrite)
    arrays = read_transitions(dataset)
    train_ids, val_ids = split_by_trajectory(arrays.trajectory, config.val_fraction, config.split_seed)
    train_arrays, val_arrays = arrays.select(train_ids), arrays.select(val_ids)
    device = resolve_device(config.device)
    threads = torch.get_num_threads()
    callbacks: list[Callback] = [callback] if callback is not None else []
    bar = None
    if progress:
        from pushmodels.progress import RichProgress

        bar = RichProgress(config.resolved_epochs(), description=f"{config.model}-{dataset.shape.name}")
        callbacks.append(bar)
    try:
        if config.num_threads is not None:
            torch.set_num_threads(config.num_threads)
        if bar is not None:
            bar.__enter__()
        with seeded(config.seed, device):
            model = create(config.model, dataset.shape, device=device, **config.model_config)
            history = fit(model, train_arrays, val_arrays, config, callback=_chain(callbacks))
    finally:
        if bar is not None:
            bar.__exit__(None, None, None)
        torch.set_num_threads(threads)
    best = min(history, key=lambda s: s.val_loss_m)
    metrics = {
        "best_val_loss_m": best.val_loss_m,
        "best_epoch": best.epoch,
        "final_train_loss_m": history[-1].train_loss_m,
        "final_val_loss_m": history[-1].val_loss_m,
        "epochs_run": len(history),
        "train_time_s": history[-1].elapsed_s,
        "restored_best": config.restore_best,
        "n_parameters": model.n_parameters(),
    }
    split = {
        "seed": config.split_seed,
        "val_fraction": config.val_fraction,
        "validation_trajectories": [int(i) for i in val_ids],
        "n_train_trajectories": len(train_ids),
        "n_train_transitions": len(train_arrays),
        "n_val_transitions": len(val_arrays),
    }
    meta = checkpoint_meta(model, train=config.to_dict(), dataset=dataset_info(dataset, out_dir), split=split,
                           metrics=metrics)
    title = f"{config.model} on {dataset.shape.name} ({len(train_arrays)} training transitions)"
    files = {
        HISTORY_FILE: _history_csv(history),
        LOSS_PLOT_FILE: loss_curve_png([s.train_loss_m for s in history], [s.val_loss_m for s in history],
                                       title=title),
    }
    out = save_checkpoint(model, out_dir, meta, extra_files=files, overwrite=True)
    return TrainResult(out, model, history, metrics, [int(i) for i in val_ids])


def _chain(callbacks: list[Callback]) -> Callback | None:
    if not callbacks:
        return None

    def call_all(stats: EpochStats) -> None:
        for c in callbacks:
            c(stats)

    return call_all


def _history_csv(history: list[EpochStats]) -> bytes:
    columns = ["epoch", "train_loss_m", "val_loss_m", "lr", "epoch_time_s", "elapsed_s"]
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for stats in history:
        row = asdict(stats)
        writer.writerow({k: (f"{row[k]:.9g}" if isinstance(row[k], float) else row[k]) for k in columns})
    return buffer.getvalue().encode()

"""Training the shape-general ``pointnet`` model over many shapes, and fine-tuning it on one.

Data: any number of datasets (files or shard folders), one shape each (a folder of per-shape files, as
``pushctl dataset build --shape shapes/ --out data/family/`` writes, opens as one :class:`ShapeSet`). Shapes,
not trajectories, are split: :attr:`ShapeGeneralConfig.validation_shapes` of them are held out and pick the
best epoch, so the validation error is already a zero-shot error on unseen shapes.

Each step draws :attr:`~ShapeGeneralConfig.shapes_per_batch` shapes and
:attr:`~ShapeGeneralConfig.pushes_per_shape` pushes of each, encodes those shapes once, and applies the
free augmentations of planar pushing: the whole body frame turned by a random angle per shape (the
simulator is invariant to it), and (with probability 1/2) mirrored about its x axis together with the push
and the displacement (friction is isotropic). The loss is the pose loss (3): the mean distance between the
shape's cloud points moved by the predicted and by the true displacement, metres.
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from pushdata import ConfigError, DatasetError, Shape, load
from pushdata.config import check_config_keys
from pushmodels.base import set_statistics
from pushmodels.planar import mean_point_distance, relative_pose, rotate
from pushmodels.pointnet import (
    N_VECTOR_COLUMNS,
    PUSH_ODD,
    PUSH_PAIRS,
    PointNetDynamics,
    check_views,
    mirror_push,
    mirror_rows,
    mirror_tokens,
    push_features,
    rotate_pairs,
    rotate_push,
    rotate_tokens,
    shape_tables,
    view_frames,
)
from pushmodels.train import _Best, _torch_threads

__all__ = ["ShapeGeneralConfig", "ShapeSet", "load_shape_set", "train_shape_general",
           "train_pointnet", "finetune", "finetune_checkpoint", "ShapeGeneralResult", "evaluate_shape_set",
           "EpochRecord"]


@dataclass(frozen=True)
class ShapeGeneralConfig:
    """Settings of multi-shape training (and of fine-tuning, which uses the same loop on one shape).

    Args:
        epochs: passes over the training transitions.
        learning_rate: peak of the one-cycle schedule (AdamW).
        weight_decay: AdamW weight decay.
        shapes_per_batch, pushes_per_shape: a step's batch is this many shapes times this many pushes.
        validation_shapes: fraction of the shapes held out to pick the best epoch (0 for fine-tuning).
        holdout_trajectories: fine-tuning only: fraction of the shape's trajectories held out to report a
            validation error and pick the best epoch; 0 (the default of :meth:`for_finetuning`) trains on all of
            them and keeps the last epoch's weights.
        rotate, mirror: the augmentations of the module docstring (in fine-tuning the one shape is mirrored
            with its push and displacement, so the mirrored shape is trained on too; for a mirror-symmetric
            shape such as M that is the shape itself, turned).
        seed: seeds the split, the batches, the augmentations and the initial weights.
        threads: torch CPU threads (None: torch's default; 1 is fastest for this model on a shared CPU).
        views: the trained model's prediction is averaged over this many body frames
            (:attr:`PointNetDynamics.views`: 1, or an even number of turned and mirrored frames); the training
            steps themselves are single-frame. A fine-tuned model keeps its value; 1 keeps the model as it was.
        model: architecture options of :class:`~pushmodels.pointnet.PointNetDynamics`.
    """

    epochs: int = 150
    learning_rate: float = 2e-3
    weight_decay: float = 1e-4
    shapes_per_batch: int = 32
    pushes_per_shape: int = 32
    validation_shapes: float = 0.1
    holdout_trajectories: float = 0.0
    rotate: bool = True
    mirror: bool = True
    seed: int = 0
    threads: int | None = 1
    views: int = 1
    model: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name, low, high in (("epochs", 1, 100_000), ("shapes_per_batch", 1, 4096), ("pushes_per_shape", 1, 4096)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
                raise ConfigError(f"ShapeGeneralConfig.{name}={value!r} must be an integer in [{low}, {high}].")
        if not (0 < self.learning_rate <= 1 and 0 <= self.weight_decay <= 1):
            raise ConfigError("ShapeGeneralConfig: learning_rate must be in (0, 1] and weight_decay in [0, 1].")
        if not 0 <= self.validation_shapes < 1:
            raise ConfigError(f"ShapeGeneralConfig.validation_shapes={self.validation_shapes!r} must be in [0, 1).")
        check_views(self.views, "ShapeGeneralConfig.views")
        if not 0 <= self.holdout_trajectories < 1:
            raise ConfigError(f"ShapeGeneralConfig.holdout_trajectories={self.holdout_trajectories!r} must be in "
                              "[0, 1) (0: fine-tune on every trajectory).")

    @classmethod
    def for_finetuning(cls, **overrides: Any) -> ShapeGeneralConfig:
        """The defaults of :func:`finetune` and ``pushctl zoo finetune``, with ``overrides`` applied.

        Every batch is 64 pushes of the one shape, turned and mirrored (the shape too); all trajectories are
        trained on and the last weights kept; 800 epochs (3200 steps on 200 pushes, about 30 s on one thread)
        of one-cycle up to 5e-4, no weight decay; the fine-tuned model averages its prediction over 4 body
        frames (``views``). Chosen on development data only, never on the test sets: ten development shapes
        (``T`` and nine letters of ``pushctl shape random --seed 7``, 200 pushes at seed 3001, scored on 500 at
        seed 3002) and 4 disjoint 200-push parts of ``datasets/M.h5`` scored on ``datasets/finetune/M.h5``
        (``scripts/dev_finetune.py --m-folds 4``). With the 400-shape ``pointnet-any``: dev mean 0.89 mm and
        M 2.01 mm (1.32 dev zero-shot), against 0.93 / 2.01 for 1600 epochs; one view instead of four cost
        10 % on dev (1.10 against 1.00 mm, measured on a 300-epoch pretraining). Regularising toward the
        pretrained weights (L2-SP), adapting fewer parameters (the head, an embedding offset) or averaging
        three seeds did not do better (measured with the first release's model).
        """
        return cls(**{**_FINETUNE_DEFAULTS, **overrides})
    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON form (stored in the checkpoint)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ShapeGeneralConfig:
        """Inverse of :meth:`to_dict`; unknown keys are refused with suggestions."""
        check_config_keys(cls, data)
        return cls(**data)


_FINETUNE_DEFAULTS: dict[str, Any] = {
    "epochs": 800, "learning_rate": 5e-4, "weight_decay": 0.0, "shapes_per_batch": 1, "pushes_per_shape": 64,
    "validation_shapes": 0.0, "holdout_trajectories": 0.0, "rotate": True, "mirror": True, "views": 4,
}


@dataclass
class ShapeSet:
    """Transitions of many shapes, with each shape's tables (body frame, float64 numpy).

    Attributes:
        shapes: the shapes, in order. sources: the dataset path and SHA-256 of each shape.
        shape_index, trajectory ``(N,)`` int64; action, delta ``(N, 3)``: ``[p, phi, l]`` and the body-frame
        displacement ``[dx, dy, dtheta]`` (m, rad).
    """

    shapes: list[Shape]
    sources: list[dict[str, str]]
    shape_index: np.ndarray
    trajectory: np.ndarray
    action: np.ndarray
    delta: np.ndarray

    def __len__(self) -> int:
        return len(self.action)

    def trajectories(self, numbers: Sequence[int]) -> ShapeSet:
        """The transitions of the given trajectory numbers (of every shape; shapes kept)."""
        return _rows(self, np.isin(self.trajectory, np.asarray(list(numbers), dtype=np.int64)))

    def subset(self, shapes: Sequence[int]) -> ShapeSet:
        """The transitions of the given shape numbers, renumbered ``0..len(shapes)-1``."""
        order = list(shapes)
        remap = np.full(len(self.shapes), -1)
        remap[order] = np.arange(len(order))
        rows = np.isin(self.shape_index, order)
        return ShapeSet([self.shapes[k] for k in order], [self.sources[k] for k in order],
                        remap[self.shape_index[rows]], self.trajectory[rows], self.action[rows], self.delta[rows])


def load_shape_set(paths: Sequence[str | Path]) -> ShapeSet:
    """Open datasets (files, shard folders, or folders of per-shape files) as one :class:`ShapeSet`.

    Raises:
        DatasetError: nothing to read, or two inputs hold the same shape name with different geometry.
    """
    files: list[Path] = []
    for item in paths:
        path = Path(item)
        if path.is_dir() and not (path / "manifest.json").exists() and not any(path.glob("*-shard*.h5")):
            files += sorted(p for p in path.glob("*.h5") if not p.name.startswith("."))
        else:
            files.append(path)
    if not files:
        raise DatasetError(f"no datasets found in {[str(p) for p in paths]}; build some with "
                           "`pushctl dataset build --shape shapes/ --out data/family/`.")
    shapes: list[Shape] = []
    sources: list[dict[str, str]] = []
    parts: dict[str, list[np.ndarray]] = {"shape_index": [], "trajectory": [], "action": [], "delta": []}
    for path in files:
        ds = load(path)
        t = ds.transitions()
        delta = relative_pose(torch.from_numpy(t.state), torch.from_numpy(t.next_state)).numpy()
        row_shape = t.shape_index if t.shape_index is not None else np.zeros(len(t), dtype=np.int64)
        for k, shape in enumerate(ds.shapes):  # a multi-shape file (schema 1.1) holds several
            if any(s.name == shape.name for s in shapes):
                raise DatasetError(f"shape {shape.name!r} appears twice (again in {str(path)!r}); give each shape "
                                   "once.")
            rows = row_shape == k
            parts["shape_index"].append(np.full(int(rows.sum()), len(shapes), dtype=np.int64))
            parts["trajectory"].append(t.trajectory[rows])
            parts["action"].append(t.action[rows])
            parts["delta"].append(delta[rows])
            shapes.append(shape)
            sources.append({"path": str(path), "sha256": ds.sha256, "shape": shape.name})
    return ShapeSet(shapes, sources, *(np.concatenate(parts[k]) for k in ("shape_index", "trajectory", "action",
                                                                           "delta")))


# ---------------------------------------------------------------------- tensors and augmentation
@dataclass
class _Tensors:
    """A :class:`ShapeSet` as float32 tensors: per-transition raw features and per-shape tables."""

    static: torch.Tensor      # (N, F) per-point rows of each push
    push: torch.Tensor        # (N, 10)
    delta: torch.Tensor       # (N, 3)
    shape_index: torch.Tensor  # (N,) long
    outline: torch.Tensor     # (S, M, 4)
    global_: torch.Tensor     # (S, 2)
    cloud: torch.Tensor       # (S, n_cloud, 2)
    rows_of_shape: list[torch.Tensor]


def _tensors(data: ShapeSet) -> _Tensors:
    tables = [shape_tables(s) for s in data.shapes]
    p = data.action[:, 0].astype(np.int64)
    static = np.empty((len(data), tables[0]["static"].shape[1]))
    for k, table in enumerate(tables):
        rows = data.shape_index == k
        static[rows] = table["static"][p[rows]]
    static_t = torch.from_numpy(static)
    push = push_features(static_t, torch.from_numpy(data.action))
    index = torch.from_numpy(data.shape_index)
    return _Tensors(
        static_t.float(), push.float(), torch.from_numpy(data.delta).float(), index,
        torch.tensor(np.stack([t["outline"] for t in tables]), dtype=torch.float32),
        torch.tensor(np.stack([t["global"] for t in tables]), dtype=torch.float32),
        torch.tensor(np.stack([s.cloud_body for s in data.shapes]), dtype=torch.float32),
        [torch.nonzero(index == k).flatten() for k in range(len(data.shapes))],
    )


def _predict(model: PointNetDynamics, data: _Tensors, rows: torch.Tensor, shapes: torch.Tensor,
             angle: torch.Tensor | None, mirror: torch.Tensor | None) -> torch.Tensor:
    """Predicted displacements ``(B, 3)`` of ``rows`` in the original body frame (augmentations undone)."""
    static, push = data.static[rows], data.push[rows]
    outline, global_ = data.outline[shapes], data.global_[shapes]
    local = torch.searchsorted(shapes, data.shape_index[rows])  # row -> position in `shapes` (sorted)
    if mirror is not None:
        flip = mirror[local]
        static = torch.where(flip[:, None], mirror_rows(static), static)
        push = torch.where(flip[:, None], mirror_push(push), push)
        outline = torch.where(mirror[:, None, None], mirror_tokens(outline), outline)
    if angle is not None:
        static = rotate_pairs(static, angle[local], N_VECTOR_COLUMNS // 2)
        push = rotate_push(push, angle[local])
        outline = rotate_tokens(outline, angle)
    embedding = model.encoder(outline, global_)[local]
    out = model.network_batch(static, push, embedding) * model.output_std + model.output_mean
    if angle is not None:  # back to the original body frame
        out = torch.cat([rotate(out[:, :2], -angle[local]), out[:, 2:]], dim=1)
    if mirror is not None:
        sign = torch.where(mirror[local], -1.0, 1.0)
        out = torch.stack([out[:, 0], out[:, 1] * sign, out[:, 2] * sign], dim=1)
    return out


def _evaluate(model: PointNetDynamics, data: _Tensors, chunk: int = 8192) -> np.ndarray:
    """Per-transition point errors (m) in eval mode: no augmentation, averaged over the model's ``views`` (the
    frames of :func:`~pushmodels.pointnet.view_frames`, as :meth:`PointNetDynamics.displacement` does)."""
    model.eval()
    errors = []
    frames = view_frames(model.views)
    with torch.no_grad():
        for lo in range(0, len(data.delta), chunk):
            rows = torch.arange(lo, min(lo + chunk, len(data.delta)))
            shapes = torch.unique(data.shape_index[rows])
            pred = _predict(model, data, rows, shapes, None, None)  # the first frame is the body frame
            for angle, mirrored in frames[1:]:
                pred = pred + _predict(model, data, rows, shapes,
                                       torch.full((len(shapes),), angle) if angle else None,
                                       torch.full((len(shapes),), mirrored) if mirrored else None)
            pred = pred / len(frames)  # exact for one frame
            errors.append(mean_point_distance(data.cloud[data.shape_index[rows]], pred, data.delta[rows]))
    return torch.cat(errors).numpy() if errors else np.zeros(0)


@dataclass(frozen=True)
class EpochRecord:
    """One epoch: mean training loss and validation error (m per point), learning rate, seconds so far."""

    epoch: int
    train_loss: float
    val_loss: float
    lr: float
    seconds: float


def _fit_statistics(model: PointNetDynamics, data: _Tensors, config: ShapeGeneralConfig) -> None:
    """Input/output statistics over the training transitions, symmetric under the augmentations used.

    Turning the body frame mixes the two components of every vector, so each ``(x, y)`` pair gets mean 0 and
    one shared spread ``sqrt(E[x^2 + y^2] / 2)``; mirroring flips the sign of the odd scalars (``c x d``,
    ``sin phi``, ``dtheta``), so they get mean 0 and spread ``sqrt(E[v^2])``.
    """
    features = torch.cat([data.static, data.push], dim=1).double()
    delta = data.delta.double()
    set_statistics(model, features, delta)
    n_static = data.static.shape[1]
    pairs = [(c, c + 1) for c in range(0, N_VECTOR_COLUMNS, 2)]
    pairs += [(n_static + c, n_static + c + 1) for c in PUSH_PAIRS]
    odd = [n_static + c for c in PUSH_ODD]
    for values, mean, std, value_pairs, value_odd in ((features, model.input_mean, model.input_std, pairs, odd),
                                                      (delta, model.output_mean, model.output_std, [(0, 1)], [2])):
        if config.rotate:
            for a, b in value_pairs:
                spread = torch.sqrt((values[:, a] ** 2 + values[:, b] ** 2).mean() / 2).clamp_min(1e-9)
                mean[a] = mean[b] = 0.0
                std[a] = std[b] = spread
        if config.mirror and values is features:  # the rays swap sides under a mirror
            rays = slice(N_VECTOR_COLUMNS, n_static)
            mean[rays] = 0.5 * (mean[rays] + mean[rays].flip(0))
            std[rays] = 0.5 * (std[rays] + std[rays].flip(0))
        if config.mirror:
            for a in value_odd:
                mean[a] = 0.0
                std[a] = torch.sqrt((values[:, a] ** 2).mean()).clamp_min(1e-9)


def _split_shapes(n: int, fraction: float, rng: np.random.Generator) -> tuple[list[int], list[int]]:
    n_val = int(round(fraction * n))
    if fraction > 0 and n_val == 0 and n > 1:
        n_val = 1
    order = rng.permutation(n)
    return sorted(order[n_val:].tolist()), sorted(order[:n_val].tolist())


def train_shape_general(
    data: ShapeSet,
    config: ShapeGeneralConfig,
    *,
    model: PointNetDynamics | None = None,
    progress: Callable[[EpochRecord], None] | None = None,
) -> tuple[PointNetDynamics, list[EpochRecord], dict[str, Any]]:
    """Train ``pointnet`` on many shapes (or fine-tune ``model`` when given) and return the best epoch's model.

    Args:
        data: the transitions (:func:`load_shape_set`).
        config: the settings.
        model: start from these weights and statistics (fine-tuning) instead of fresh ones.
        progress: called after every epoch.

    Returns:
        The model (eval mode, bound to the first training shape), the history, and a split record
        (training and validation shape names).
    """
    rng = np.random.default_rng(np.random.SeedSequence([config.seed, 17]))
    generator = torch.Generator().manual_seed(int(config.seed))
    train_ids, val_ids = _split_shapes(len(data.shapes), config.validation_shapes, rng)
    train_data, val_data = data.subset(train_ids), data.subset(val_ids) if val_ids else None
    with _torch_threads(config.threads):
        if model is None:
            torch.manual_seed(int(config.seed))
            model = PointNetDynamics(train_data.shapes[0], **config.model)
            fresh = True
        else:
            model = model.for_shape(train_data.shapes[0])
            fresh = False
        model.views = config.views
        train_t = _tensors(train_data)
        val_t = _tensors(val_data) if val_data is not None else None
        if fresh:
            _fit_statistics(model, train_t, config)
        history = _fit(model, train_t, val_t, config, rng, generator, progress)
    split = {"train_shapes": [s.name for s in train_data.shapes],
             "validation_shapes": [s.name for s in val_data.shapes] if val_data is not None else []}
    return model.eval(), history, split


def _fit(model: PointNetDynamics, train_t: _Tensors, val_t: _Tensors | None, config: ShapeGeneralConfig,
         rng: np.random.Generator, generator: torch.Generator,
         progress: Callable[[EpochRecord], None] | None, *, keep_last: bool = False) -> list[EpochRecord]:
    """Train in place; restore the epoch of the lowest validation error (the training loss without ``val_t``),
    or with ``keep_last`` keep the final weights."""
    n_shapes = len(train_t.rows_of_shape)
    per_step = min(config.shapes_per_batch, n_shapes) * config.pushes_per_shape
    steps_per_epoch = max(1, math.ceil(len(train_t.delta) / per_step))
    optimizer = torch.optim.AdamW(model.parameters(), lr=config.learning_rate, weight_decay=config.weight_decay)
    schedule = torch.optim.lr_scheduler.OneCycleLR(optimizer, max_lr=config.learning_rate,
                                                   total_steps=config.epochs * steps_per_epoch, pct_start=0.15)
    history: list[EpochRecord] = []
    best = _Best(keep_weights=True)
    start = time.perf_counter()
    for epoch in range(1, config.epochs + 1):
        model.train()
        losses = []
        for _ in range(steps_per_epoch):
            loss = _step(model, train_t, config, rng, generator)
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            schedule.step()
            losses.append(float(loss.detach()))
        val = float(_evaluate(model, val_t).mean()) if val_t is not None else float(np.mean(losses))
        best.update(model, val, epoch)
        record = EpochRecord(epoch, float(np.mean(losses)), val, float(schedule.get_last_lr()[0]),
                             time.perf_counter() - start)
        history.append(record)
        if progress:
            progress(record)
    if not keep_last:
        best.restore(model)
    return history


def _step(model: PointNetDynamics, data: _Tensors, config: ShapeGeneralConfig, rng: np.random.Generator,
          generator: torch.Generator) -> torch.Tensor:
    n_shapes = len(data.rows_of_shape)
    chosen = np.sort(rng.choice(n_shapes, size=min(config.shapes_per_batch, n_shapes), replace=False))
    rows = torch.cat([
        data.rows_of_shape[k][torch.randint(len(data.rows_of_shape[k]), (config.pushes_per_shape,),
                                            generator=generator)]
        for k in chosen
    ])
    shapes = torch.from_numpy(chosen)
    angle = torch.rand(len(chosen), generator=generator) * 2 * math.pi if config.rotate else None
    mirror = torch.rand(len(chosen), generator=generator) < 0.5 if config.mirror else None
    pred = _predict(model, data, rows, shapes, angle, mirror)
    return mean_point_distance(data.cloud[data.shape_index[rows]], pred, data.delta[rows]).mean()


def evaluate_shape_set(model: PointNetDynamics, data: ShapeSet) -> dict[str, dict[str, float]]:
    """Zero-shot (or fine-tuned) point errors per shape: mean and 95th percentile in millimetres."""
    tensors = _tensors(data)
    errors = _evaluate(model, tensors)
    out = {}
    for k, shape in enumerate(data.shapes):
        e = errors[data.shape_index == k] * 1000
        out[shape.name] = {"mean_mm": float(e.mean()), "p95_mm": float(np.percentile(e, 95)), "n": int(len(e))}
    return out



# ---------------------------------------------------------------------- checkpoints
_GENERATED_NAME = re.compile(r"([a-z]+)-s\d+-\d+")  # the names of pushdata.shapes.generate.random_shapes


def _family_record(shapes: Sequence[Shape]) -> dict[str, Any]:
    extents = np.array([s.extent for s in shapes])
    sizes = extents.max(1)
    aspects = extents.max(1) / extents.min(1)
    families: dict[str, int] = {}
    for shape in shapes:  # generated names are <family>-s<seed>-<index>; anything else counts as "other"
        generated = _GENERATED_NAME.fullmatch(shape.name)
        family = generated.group(1) if generated else "other"
        families[family] = families.get(family, 0) + 1
    return {"label": "any", "n_shapes": len(shapes), "families": families,
            "size_range_m": [float(sizes.min()), float(sizes.max())],
            "aspect_range": [float(aspects.min()), float(aspects.max())],
            "area_range_m2": [float(min(s.area for s in shapes)), float(max(s.area for s in shapes))]}


def _history_csv(history: Sequence[EpochRecord]) -> bytes:
    lines = ["epoch,train_loss_m,val_loss_m,lr,elapsed_s"]
    lines += [f"{r.epoch},{r.train_loss:.9g},{r.val_loss:.9g},{r.lr:.9g},{r.seconds:.9g}" for r in history]
    return ("\n".join(lines) + "\n").encode()


def save_shape_general(model: PointNetDynamics, out_dir: str | Path, *, data: ShapeSet, config: ShapeGeneralConfig,
                       history: Sequence[EpochRecord], split: dict[str, Any], command: str = "",
                       finetuned_from: str | None = None, overwrite: bool = False) -> Path:
    """Write a ``pointnet`` checkpoint folder (weights, config.json with the family, history, loss curve, card)."""
    from pushmodels.checkpoint import HISTORY_FILE, LOSS_PLOT_FILE, checkpoint_meta, save_checkpoint
    from pushmodels.plots import loss_curve_png

    best = min(history, key=lambda r: r.val_loss)
    validated = not finetuned_from or bool(split.get("validation_trajectories"))
    meta = checkpoint_meta(
        model,
        shape_general=None if finetuned_from else _family_record(data.shapes),
        train={"kind": "finetune" if finetuned_from else "shape_general", **config.to_dict(),
               "finetuned_from": finetuned_from, "command": command},
        datasets=data.sources,
        split=split,
        metrics={"best_val_loss_m": best.val_loss if validated else None,
                 "best_epoch": best.epoch if validated else len(history), "epochs_run": len(history),
                 "final_train_loss_m": history[-1].train_loss, "train_time_s": history[-1].seconds},
    )
    extra = {HISTORY_FILE: _history_csv(history),
             LOSS_PLOT_FILE: loss_curve_png([r.train_loss for r in history],
                                            [r.val_loss if validated else math.nan for r in history],
                                        title=f"pointnet: training and validation ({len(data.shapes)} shapes)"
                                        if validated else "pointnet fine-tuned on every trajectory (no validation)")}
    return save_checkpoint(model, out_dir, meta, extra_files=extra, overwrite=overwrite)


def finetune(model: PointNetDynamics, dataset: str | Path | ShapeSet, config: ShapeGeneralConfig | None = None,
             progress: Callable[[EpochRecord], None] | None = None
             ) -> tuple[PointNetDynamics, list[EpochRecord], dict[str, Any], ShapeSet]:
    """Adapt a shape-general model to the shape of ``dataset`` (a few hundred pushes are enough).

    Args:
        model: the shape-general model (its weights are not changed; a copy bound to the shape is trained).
        dataset: pushes of one shape: a dataset path, or a :class:`ShapeSet` already loaded (for instance some
            trajectories of a larger file, ``data.trajectories(...)``).
        config: the settings; None: :meth:`ShapeGeneralConfig.for_finetuning`. With
            ``holdout_trajectories > 0`` that fraction of the trajectories (at least one) is held out, reported
            as the validation error and picks the best epoch; with 0 every push is trained on, the history's
            ``val_loss`` is the training loss and the last weights are kept.
        progress: called after every epoch.

    The model's normalisation is kept. The same seed gives the same weights.

    Returns:
        The model (eval mode) bound to the dataset's shape, the history, the split
        (``validation_trajectories``, empty without a hold-out) and the data.

    Raises:
        DatasetError: the dataset holds several shapes.
    """
    config = ShapeGeneralConfig.for_finetuning() if config is None else config
    data = dataset if isinstance(dataset, ShapeSet) else load_shape_set([dataset])
    if len(data.shapes) != 1:
        where = "the data" if isinstance(dataset, ShapeSet) else repr(str(dataset))
        raise DatasetError(f"fine-tuning needs the data of one shape; {where} holds {len(data.shapes)}.")
    if len(data) == 0:
        raise DatasetError("fine-tuning needs at least one push; the data holds none.")
    rng = np.random.default_rng(np.random.SeedSequence([config.seed, 23]))
    held: set[int] = set()
    if config.holdout_trajectories > 0:
        trajectories = np.unique(data.trajectory)
        n_held = max(1, int(round(config.holdout_trajectories * len(trajectories))))
        held = set(rng.choice(trajectories, size=n_held, replace=False).tolist())
    is_val = np.isin(data.trajectory, sorted(held))
    bound = model.for_shape(data.shapes[0])
    bound.views = config.views
    generator = torch.Generator().manual_seed(int(config.seed))
    with _torch_threads(config.threads):
        torch.manual_seed(int(config.seed))
        val_t = _tensors(_rows(data, is_val)) if held else None
        history = _fit(bound, _tensors(_rows(data, ~is_val)), val_t, config, rng, generator, progress,
                       keep_last=not held)
    split = {"validation_trajectories": sorted(int(t) for t in held)}
    return bound.eval(), history, split, data


def _rows(data: ShapeSet, rows: np.ndarray) -> ShapeSet:
    """The transitions of ``data`` where the boolean mask ``rows (N,)`` is true (shapes kept)."""
    return ShapeSet(data.shapes, data.sources, data.shape_index[rows], data.trajectory[rows], data.action[rows],
                    data.delta[rows])


@dataclass(frozen=True)
class ShapeGeneralResult:
    """What :func:`train_pointnet` and :func:`finetune_checkpoint` return: the folder, history and split."""

    out_dir: Path
    history: list[EpochRecord]
    split: dict[str, Any]
    n_shapes: int
    n_transitions: int


def train_pointnet(datasets: Sequence[str | Path], out_dir: str | Path, config: ShapeGeneralConfig, *,
                   callback: Callable[[EpochRecord], None] | None = None, command: str = "",
                   overwrite: bool = False) -> ShapeGeneralResult:
    """Train ``pointnet`` on the shapes of ``datasets`` and write the checkpoint folder ``out_dir``.

    The output folder is checked before any data is read; a failure leaves no folder behind.
    """
    from pushmodels.checkpoint import check_out_dir

    check_out_dir(out_dir, overwrite=overwrite)
    data = load_shape_set(datasets)
    if len(data.shapes) < 2:
        raise DatasetError(f"training a shape-general model needs several shapes, got {len(data.shapes)}; "
                           "give a folder of per-shape datasets (`pushctl dataset build --shape shapes/ ...`).")
    model, history, split = train_shape_general(data, config, progress=callback)
    folder = save_shape_general(model, out_dir, data=data, config=config, history=history, split=split,
                                command=command, overwrite=overwrite)
    return ShapeGeneralResult(folder, history, split, len(data.shapes), len(data))


def finetune_checkpoint(checkpoint: Any, dataset: str | Path, out_dir: str | Path,
                        config: ShapeGeneralConfig | None = None, *,
                        callback: Callable[[EpochRecord], None] | None = None, command: str = "",
                        overwrite: bool = False) -> ShapeGeneralResult:
    """Fine-tune a shape-general checkpoint (a loaded :class:`~pushmodels.checkpoint.Checkpoint`) on ``dataset``.

    The result is an ordinary per-shape checkpoint of model ``pointnet`` for the dataset's shape.

    Raises:
        CheckpointError: the checkpoint is not shape-general.
    """
    from pushmodels.checkpoint import check_out_dir
    from pushmodels.errors import CheckpointError

    if not getattr(checkpoint.model, "shape_general", False):
        raise CheckpointError(f"{checkpoint.name!r} is a per-shape {checkpoint.model.model_name!r} model; only "
                              "shape-general models (pointnet) are fine-tuned. Train a per-shape model with "
                              "`pushctl zoo train` instead.")
    check_out_dir(out_dir, overwrite=overwrite)
    config = ShapeGeneralConfig.for_finetuning() if config is None else config
    model, history, split, data = finetune(checkpoint.model, dataset, config, progress=callback)
    folder = save_shape_general(model, out_dir, data=data, config=config, history=history, split=split,
                                command=command, finetuned_from=checkpoint.name, overwrite=overwrite)
    return ShapeGeneralResult(folder, history, split, 1, len(data))

"""Evaluating checkpoints: one-step and open-loop multi-step errors, and a table comparing several.

Errors (for a predicted and a true pose of the body):
    point error: the loss (3), mean distance of the shape's cloud points, reported in **mm**;
    position error: distance of the body origins (centroids), mm; rotation error: ``|wrap(theta' - theta)|``, deg.
One-step errors predict every transition from its true ``x_t``. Multi-step errors roll the model out along
each trajectory from its first state with the recorded actions (never seeing the true states again) and
report the error after each number of steps (``horizon``) and at each trajectory's end (``final``). The
"no motion" predictor ``x_t+1 = x_t`` is reported alongside for scale.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from pushdata.errors import DatasetError
from pushdata.format.loader import load as load_dataset
from pushdata.format.protocol import DatasetLike
from pushdata.planar import wrap_angle
from pushmodels.binding import bind_to_shape, is_shape_general
from pushmodels.checkpoint import Checkpoint, load_checkpoint, shapes_match
from pushmodels.data import TransitionArrays, read_transitions
from pushmodels.errors import CheckpointError
from pushmodels.planar import mean_point_distance
from pushmodels.plots import comparison_png

__all__ = ["EvalReport", "Comparison", "Rollout", "evaluate", "compare", "pose_errors", "rollouts"]


@dataclass(frozen=True)
class EvalReport:
    """Errors of one checkpoint on one set of trajectories (all lengths in mm, angles in degrees).

    Attributes:
        checkpoint: the checkpoint folder. model, shape: their names.
        dataset: the dataset file. split: ``"validation"`` (the checkpoint's held-out trajectories) or ``"all"``.
        n_trajectories, n_transitions: what was evaluated.
        one_step, no_motion, final, no_motion_final: ``{"point_error_mm": {"mean", "p95"},
            "position_error_mm": {...}, "rotation_error_deg": {...}}`` for one-step prediction, the no-motion
            predictor, the rollouts' ends, and the distance of the true end states from the start states.
        horizon: ``{"step": [1..H], "n_trajectories": [...], "point_error_mm_mean": [...],
            "point_error_mm_p95": [...], "position_error_mm_mean": [...], "rotation_error_deg_mean": [...],
            "no_motion_point_error_mm_mean": [...]}`` (the last: distance of each true state from the start).
    """

    checkpoint: str
    model: str
    shape: str
    dataset: str
    split: str
    n_trajectories: int
    n_transitions: int
    one_step: dict[str, dict[str, float]]
    no_motion: dict[str, dict[str, float]]
    horizon: dict[str, list[float]]
    final: dict[str, dict[str, float]]
    no_motion_final: dict[str, dict[str, float]]

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON dict."""
        return asdict(self)

    def to_record(self) -> dict[str, Any]:
        """One flat row for tables (what :func:`compare` shows)."""
        row: dict[str, Any] = {"name": Path(self.checkpoint).name, "model": self.model, "shape": self.shape,
                               "split": self.split, "trajectories": self.n_trajectories,
                               "transitions": self.n_transitions}
        for prefix, block in (("one_step", self.one_step), ("final", self.final), ("no_motion", self.no_motion),
                              ("no_motion_final", self.no_motion_final)):
            for metric, values in block.items():
                for stat, value in values.items():
                    row[f"{prefix}_{metric}_{stat}"] = value
        return row


@dataclass(frozen=True)
class Comparison:
    """Outcome of :func:`compare`: ``table`` (a pandas DataFrame, one row per checkpoint), the reports, the plot."""

    table: Any
    reports: list[EvalReport]
    plot_path: Path | None


def pose_errors(pred: np.ndarray, true: np.ndarray, cloud_body: np.ndarray) -> dict[str, np.ndarray]:
    """Per-row point error (mm), position error (mm) and rotation error (deg) of poses ``(N, 3)``."""
    pred_t, true_t = torch.from_numpy(np.asarray(pred, np.float64)), torch.from_numpy(np.asarray(true, np.float64))
    points = mean_point_distance(torch.tensor(np.asarray(cloud_body), dtype=torch.float64), pred_t, true_t).numpy()
    position = np.linalg.norm(pred[:, :2] - true[:, :2], axis=1)
    rotation = np.abs(wrap_angle(pred[:, 2] - true[:, 2]))
    return {"point_error_mm": points * 1e3, "position_error_mm": position * 1e3,
            "rotation_error_deg": np.degrees(rotation)}


def _summary(errors: dict[str, np.ndarray]) -> dict[str, dict[str, float]]:
    return {name: {"mean": float(np.mean(v)), "p95": float(np.percentile(v, 95))} for name, v in errors.items()}


def _resolve(
    checkpoint: Checkpoint, dataset: str | Path | DatasetLike | None
) -> tuple[DatasetLike, TransitionArrays, str]:
    recorded = checkpoint.meta.get("dataset") or {}
    if dataset is None:
        if "path" not in recorded:
            raise CheckpointError(f"checkpoint {str(checkpoint.path)!r} does not record its training dataset; "
                                  "pass a dataset file to evaluate on.")
        candidates = [Path(recorded["path"])]
        if recorded.get("path_from_checkpoint"):
            candidates.insert(0, Path(checkpoint.path) / recorded["path_from_checkpoint"])
        path = next((c for c in candidates if c.is_file()), candidates[-1])
        if not path.is_file():
            raise DatasetError(f"the training dataset {str(path)!r} of checkpoint {str(checkpoint.path)!r} is not "
                               "there any more; pass the dataset file to evaluate on.")
        dataset = load_dataset(path)
        if dataset.sha256 != recorded.get("sha256"):
            raise DatasetError(f"{str(path)!r} changed since checkpoint {str(checkpoint.path)!r} was trained on it "
                               "(SHA-256 differs), so its validation split is unknown; pass the dataset explicitly "
                               "to evaluate on all of it.")
    elif isinstance(dataset, (str, Path)):
        dataset = load_dataset(dataset)
    if not shapes_match(dataset.shape, checkpoint.shape):
        raise CheckpointError(f"checkpoint {str(checkpoint.path)!r} was trained for shape {checkpoint.shape.name!r}, "
                              f"but {str(dataset.path)!r} holds shape {dataset.shape.name!r} (or another perimeter "
                              "table); evaluate it on a dataset of its own shape.")
    arrays = read_transitions(dataset)
    if dataset.sha256 == recorded.get("sha256") and checkpoint.validation_trajectories:
        arrays, split = arrays.select(np.asarray(checkpoint.validation_trajectories)), "validation"
        if len(arrays) == 0:
            raise DatasetError(f"none of the validation trajectories of {str(checkpoint.path)!r} has transitions "
                               f"in {str(dataset.path)!r}.")
        return dataset, arrays, split
    return dataset, arrays, "all"


def _bound(checkpoint: str | Path | Checkpoint, dataset: str | Path | DatasetLike | None,
           device: str | None) -> tuple[Checkpoint, str | Path | DatasetLike | None]:
    """The loaded checkpoint, bound to the dataset's shape when it is shape-general (the dataset then opened)."""
    if not isinstance(checkpoint, Checkpoint):
        checkpoint = load_checkpoint(checkpoint, device=device)
    if dataset is not None and is_shape_general(checkpoint):  # one set of weights for any shape: bind it
        dataset = load_dataset(dataset) if isinstance(dataset, (str, Path)) else dataset
        checkpoint = bind_to_shape(checkpoint, dataset.shape)
    return checkpoint, dataset


def _rollouts(checkpoint: Checkpoint, arrays: TransitionArrays, batch_size: int) -> tuple[dict, dict, dict]:
    """Open-loop rollouts of every trajectory from its first state (the run of consecutive steps from it)."""
    order = np.lexsort((arrays.step, arrays.trajectory))
    trajectory, step = arrays.trajectory[order], arrays.step[order]
    starts = np.flatnonzero(np.r_[True, trajectory[1:] != trajectory[:-1]])
    ends = np.r_[starts[1:], len(order)]
    runs = []
    for lo, hi in zip(starts, ends):
        gaps = np.flatnonzero(np.diff(step[lo:hi]) != 1)
        runs.append(order[lo : lo + (gaps[0] + 1 if len(gaps) else hi - lo)])
    n, horizon = len(runs), max(len(r) for r in runs)
    actions, truth = np.zeros((n, horizon, 3)), np.zeros((n, horizon, 3))
    length = np.array([len(r) for r in runs])
    for k, rows in enumerate(runs):
        actions[k, : len(rows)], truth[k, : len(rows)] = arrays.action[rows], arrays.next_state[rows]
        actions[k, len(rows) :] = arrays.action[rows[-1]]
    state = start = arrays.state[[r[0] for r in runs]]
    cloud = checkpoint.shape.cloud_body
    per_step: dict[str, list[float]] = {"step": [], "n_trajectories": [], "point_error_mm_mean": [],
                                        "point_error_mm_p95": [], "position_error_mm_mean": [],
                                        "rotation_error_deg_mean": [], "no_motion_point_error_mm_mean": []}
    final_pred = np.zeros((n, 3))
    for t in range(horizon):
        state = checkpoint.model.predict(state, actions[:, t], batch_size=batch_size, check=False)
        alive = length > t
        errors = pose_errors(state[alive], truth[alive, t], cloud)
        per_step["step"].append(t + 1)
        per_step["n_trajectories"].append(int(alive.sum()))
        per_step["point_error_mm_mean"].append(float(errors["point_error_mm"].mean()))
        per_step["point_error_mm_p95"].append(float(np.percentile(errors["point_error_mm"], 95)))
        per_step["position_error_mm_mean"].append(float(errors["position_error_mm"].mean()))
        per_step["rotation_error_deg_mean"].append(float(errors["rotation_error_deg"].mean()))
        still = pose_errors(start[alive], truth[alive, t], cloud)["point_error_mm"]
        per_step["no_motion_point_error_mm_mean"].append(float(still.mean()))
        final_pred[length == t + 1] = state[length == t + 1]
    end = truth[np.arange(n), length - 1]
    return per_step, _summary(pose_errors(final_pred, end, cloud)), _summary(pose_errors(start, end, cloud))


def evaluate(
    checkpoint: str | Path | Checkpoint,
    dataset: str | Path | DatasetLike | None = None,
    *,
    device: str | None = None,
    batch_size: int = 4096,
) -> EvalReport:
    """Evaluate a checkpoint on its own validation trajectories or on another dataset file.

    Args:
        checkpoint: a checkpoint folder or a loaded :class:`Checkpoint`.
        dataset: ``None`` for the checkpoint's training file (its held-out trajectories, checked by SHA-256);
            a dataset path or :class:`pushdata.DatasetLike` otherwise (its validation trajectories if it is
            the training file, all trajectories if not).
        device: torch device for prediction (default CPU).
        batch_size: prediction chunk size.

    Raises:
        CheckpointError: the checkpoint cannot be loaded, or the dataset is of another shape.
        DatasetError: the dataset is missing or changed since training.
    """
    checkpoint, dataset = _bound(checkpoint, dataset, device)
    dataset, arrays, split = _resolve(checkpoint, dataset)
    pred = checkpoint.model.predict(arrays.state, arrays.action, batch_size=batch_size, check=True)
    cloud = checkpoint.shape.cloud_body
    horizon, final, still_final = _rollouts(checkpoint, arrays, batch_size)
    return EvalReport(
        checkpoint=str(checkpoint.path), model=checkpoint.model.model_name, shape=checkpoint.shape.name,
        dataset=str(dataset.path), split=split, n_trajectories=int(len(np.unique(arrays.trajectory))),
        n_transitions=len(arrays), one_step=_summary(pose_errors(pred, arrays.next_state, cloud)),
        no_motion=_summary(pose_errors(arrays.state, arrays.next_state, cloud)), horizon=horizon, final=final,
        no_motion_final=still_final,
    )


def compare(
    checkpoints: Sequence[str | Path | Checkpoint],
    dataset: str | Path | DatasetLike | None = None,
    *,
    plot_path: str | Path | None = None,
    device: str | None = None,
) -> Comparison:
    """Evaluate several checkpoints (see :func:`evaluate`) into one table and, optionally, one PNG plot.

    Args:
        checkpoints: checkpoint folders or loaded checkpoints.
        dataset: one dataset for all, or ``None`` for each checkpoint's own validation split.
        plot_path: where to write the figure (one-step errors and rollout error per horizon step).
        device: torch device for prediction.

    Returns:
        A :class:`Comparison`; ``table`` has one row per checkpoint (columns of :meth:`EvalReport.to_record`).
    """
    import pandas as pd

    if not checkpoints:
        raise CheckpointError("compare needs at least one checkpoint folder.")
    reports = [evaluate(c, dataset, device=device) for c in checkpoints]
    table = pd.DataFrame([r.to_record() for r in reports])
    written = None
    if plot_path is not None:
        written = Path(plot_path)
        written.parent.mkdir(parents=True, exist_ok=True)
        same_data = len({(r.dataset, r.split, r.n_transitions) for r in reports}) == 1
        names = list(table["name"])
        if len(set(names)) < len(names):
            names = [r.checkpoint for r in reports]
        written.write_bytes(comparison_png(
            names, [r.one_step["point_error_mm"]["mean"] for r in reports],
            [r.one_step["point_error_mm"]["p95"] for r in reports],
            [r.horizon["point_error_mm_mean"] for r in reports],
            reference_mm=reports[0].no_motion["point_error_mm"]["mean"] if same_data else None,
            reference_horizon_mm=reports[0].horizon["no_motion_point_error_mm_mean"] if same_data else None,
        ))
    return Comparison(table, reports, written)


@dataclass(frozen=True)
class Rollout:
    """One trajectory rolled out open loop by a model beside what the simulator did (world frame, m, m, rad).

    Attributes:
        trajectory: the trajectory id in the dataset.
        simulated: ``(n + 1, 3)`` the recorded poses, the start first.
        predicted: ``(n + 1, 3)`` the model's poses from the same start with the recorded actions (it never
            sees the simulated poses after the start).
        actions: ``(n, 3)`` the recorded pushes ``[p, phi, l]``.
        point_error_mm: ``(n,)`` mean cloud-point distance between predicted and simulated pose after each push.
    """

    trajectory: int
    simulated: np.ndarray
    predicted: np.ndarray
    actions: np.ndarray
    point_error_mm: np.ndarray


def rollouts(
    checkpoint: str | Path | Checkpoint,
    dataset: str | Path | DatasetLike | None = None,
    *,
    count: int = 4,
    device: str | None = None,
) -> list[Rollout]:
    """Open-loop rollouts of the first ``count`` evaluated trajectories (see :func:`evaluate` for which).

    Each trajectory is rolled out from its first state with its recorded actions, over its run of
    consecutive steps (what :func:`evaluate`'s multi-step errors use).

    Args:
        checkpoint: a checkpoint folder or a loaded :class:`Checkpoint`.
        dataset: as for :func:`evaluate`; by default the checkpoint's held-out trajectories.
        count: how many trajectories (the lowest ids of the split), at least 1.
        device: torch device for prediction.

    Raises:
        ConfigError: ``count`` below 1. CheckpointError, DatasetError: as for :func:`evaluate`.
    """
    from pushdata.errors import ConfigError

    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise ConfigError(f"count={count!r} must be a positive number of trajectories.")
    checkpoint, dataset = _bound(checkpoint, dataset, device)
    _, arrays, _ = _resolve(checkpoint, dataset)
    cloud = checkpoint.shape.cloud_body
    results = []
    for trajectory in np.unique(arrays.trajectory)[: int(count)]:
        rows = np.flatnonzero(arrays.trajectory == trajectory)
        rows = rows[np.argsort(arrays.step[rows], kind="stable")]
        gaps = np.flatnonzero(np.diff(arrays.step[rows]) != 1)
        rows = rows[: gaps[0] + 1] if len(gaps) else rows
        simulated = np.vstack([arrays.state[rows[:1]], arrays.next_state[rows]])
        predicted = [arrays.state[rows[0]]]
        for action in arrays.action[rows]:
            predicted.append(checkpoint.model.predict(predicted[-1][None], action[None], check=False)[0])
        predicted_array = np.asarray(predicted)
        errors = pose_errors(predicted_array[1:], simulated[1:], cloud)["point_error_mm"]
        results.append(Rollout(int(trajectory), simulated, predicted_array, arrays.action[rows].copy(), errors))
    return results

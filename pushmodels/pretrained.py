"""The model zoo: pretrained checkpoints shipped in ``pushmodels/zoo/<model>-<shape>/``.

Each zoo entry is an ordinary checkpoint folder (see :mod:`pushmodels.checkpoint`), named
``"<model>-<shape>"`` (``"deep-U"``, ``"baseline-M"``); they are produced with the training command, e.g.
``pushctl zoo train deep datasets/U.h5 --out pushmodels/zoo/deep-U``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import torch

from pushdata.errors import unknown_name_message
from pushmodels.base import DynamicsModel
from pushmodels.checkpoint import CONFIG_FILE, Checkpoint, load_checkpoint
from pushmodels.errors import CheckpointError

__all__ = ["ZOO_DIR", "list_pretrained", "pretrained_path", "load_pretrained", "resolve_checkpoint"]

ZOO_DIR = Path(__file__).resolve().parent / "zoo"
"""The package folder holding the pretrained checkpoints."""


def _entries(root: Path) -> dict[str, Path]:
    if not root.is_dir():
        return {}
    return {d.name: d for d in sorted(root.iterdir()) if d.is_dir() and (d / CONFIG_FILE).is_file()}


def list_pretrained(*, root: str | Path | None = None) -> list[dict[str, Any]]:
    """One record per zoo checkpoint: name, model, shape, parameters, validation loss, dataset, path.

    Metrics come from each ``config.json`` (nothing is loaded into torch). An unreadable ``config.json``
    gives a record with an ``"error"`` entry instead of failing the listing.

    Args:
        root: the zoo folder (default :data:`ZOO_DIR`).
    """
    records = []
    for name, folder in _entries(Path(root) if root is not None else ZOO_DIR).items():
        record: dict[str, Any] = {"name": name, "path": str(folder)}
        try:
            meta = json.loads((folder / CONFIG_FILE).read_text(encoding="utf-8"))
            metrics = meta.get("metrics") or {}
            dataset = meta.get("dataset") or {}
            record.update({
                "model": meta["model"]["name"],
                "shape": (meta.get("shape_general") or {}).get("label") or meta["shape"]["name"],
                "n_parameters": meta["model"].get("n_parameters"),
                "best_val_loss_mm": (metrics["best_val_loss_m"] * 1e3
                                     if metrics.get("best_val_loss_m") is not None else None),
                "epochs_run": metrics.get("epochs_run"),
                "dataset_transitions": dataset.get("n_transitions"),
                "dataset_sha256": dataset.get("sha256"),
            })
        except (OSError, UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError) as exc:
            record["error"] = f"unreadable {CONFIG_FILE} ({type(exc).__name__}: {exc})"
        records.append(record)
    return records


def pretrained_path(name: str, *, root: str | Path | None = None) -> Path:
    """The folder of zoo checkpoint ``name``; unknown names raise :class:`CheckpointError` with suggestions."""
    entries = _entries(Path(root) if root is not None else ZOO_DIR)
    if name not in entries:
        hint = "" if entries else (" The zoo is empty: train one with `pushctl zoo train` and write it to "
                                   f"{str(ZOO_DIR)!r}/<model>-<shape>.")
        raise CheckpointError(unknown_name_message("pretrained model", name, entries) + hint)
    return entries[name]


def load_pretrained(
    name: str, *, device: str | torch.device | None = None, root: str | Path | None = None
) -> DynamicsModel:
    """Load zoo model ``"<model>-<shape>"`` (e.g. ``"deep-U"``) in eval mode; see :func:`load_checkpoint`."""
    return load_checkpoint(pretrained_path(name, root=root), device=device).model


def resolve_checkpoint(spec: str | Path, *, device: str | torch.device | None = None) -> Checkpoint:
    """A checkpoint given either as a folder path or as a zoo name (a path that exists wins)."""
    path = Path(spec)
    if path.exists():
        return load_checkpoint(path, device=device)
    if "/" in str(spec) or "\\" in str(spec):
        return load_checkpoint(path, device=device)  # a path that does not exist: say so
    return load_checkpoint(pretrained_path(str(spec)), device=device)

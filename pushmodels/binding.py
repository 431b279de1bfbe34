"""Using a checkpoint on a shape: its own, or any shape for a shape-general model (``pointnet``)."""

from __future__ import annotations

import warnings
from dataclasses import replace
from typing import Any

from pushdata import Shape
from pushdata.errors import PushctlWarning
from pushmodels.checkpoint import Checkpoint, shapes_match
from pushmodels.errors import CheckpointError

__all__ = ["bind_to_shape", "is_shape_general", "family_warning", "FAMILY_TOLERANCE"]

FAMILY_TOLERANCE = 0.15
"""How far (relative) a shape's size or aspect may leave the training family's range before a warning."""


def is_shape_general(checkpoint: Checkpoint) -> bool:
    """True when the checkpoint's model reads the shape (its weights hold for every shape)."""
    return bool(getattr(checkpoint.model, "shape_general", False))


def bind_to_shape(checkpoint: Checkpoint, shape: Shape) -> Checkpoint:
    """The checkpoint with its model for ``shape``.

    A per-shape model must have been trained for ``shape`` (same polygon, perimeter table and cloud); a
    shape-general model is bound to ``shape`` (same weights), with a warning when ``shape`` lies outside
    the family it was trained on (a :class:`~pushdata.errors.PushctlWarning`).

    Raises:
        CheckpointError: a per-shape checkpoint for another shape (the message says how to get one).
    """
    if shapes_match(checkpoint.shape, shape):
        return checkpoint
    if not is_shape_general(checkpoint):
        raise CheckpointError(
            f"checkpoint {checkpoint.name!r} ({checkpoint.model.model_name}) was trained for shape "
            f"{checkpoint.shape.name!r}, not {shape.name!r}; train one for it (`pushctl zoo train --dataset ...`) "
            "or use the shape-general `pointnet-any`."
        )
    warning = family_warning(checkpoint.meta, shape)
    if warning:
        warnings.warn(warning, PushctlWarning, stacklevel=2)
    model = checkpoint.model.for_shape(shape)  # type: ignore[operator]
    return replace(checkpoint, model=model.eval())


def family_warning(meta: dict[str, Any], shape: Shape) -> str | None:
    """A sentence when ``shape`` lies outside the size, aspect or area range the model was trained on."""
    family = meta.get("shape_general") or {}
    checks = (("size", float(shape.extent.max()), family.get("size_range_m"), "m"),
              ("aspect ratio", float(shape.extent.max() / shape.extent.min()), family.get("aspect_range"), ""),
              ("area", float(shape.area), family.get("area_range_m2"), "m^2"))
    outside = []
    for what, value, bounds, unit in checks:
        if bounds and not (bounds[0] * (1 - FAMILY_TOLERANCE) <= value <= bounds[1] * (1 + FAMILY_TOLERANCE)):
            outside.append(f"{what} {value:.3g}{unit and ' ' + unit} (trained on {bounds[0]:.3g}..{bounds[1]:.3g})")
    if not outside:
        return None
    return (f"shape {shape.name!r} lies outside the shapes this model was trained on: {'; '.join(outside)}; "
            "its predictions may be poor: fine-tune it with `pushctl zoo finetune`.")

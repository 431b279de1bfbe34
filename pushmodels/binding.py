"""Using a checkpoint on a shape: its own, or any shape for a shape-general model (``pointnet``)."""

from __future__ import annotations

import warnings
from dataclasses import replace

from pushdata import Shape
from pushdata.errors import PushctlWarning
from pushmodels.checkpoint import Checkpoint, shapes_match
from pushmodels.errors import CheckpointError

__all__ = ["bind_to_shape", "is_shape_general"]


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
    from pushmodels.shape_general import family_warning

    warning = family_warning(checkpoint.meta, shape)
    if warning:
        warnings.warn(warning, PushctlWarning, stacklevel=2)
    model = checkpoint.model.for_shape(shape)  # type: ignore[operator]
    return replace(checkpoint, model=model.eval())

"""Building a registered model with fresh weights: :func:`build_model` (what checkpoints load into).

:func:`pushmodels.create` (:mod:`pushmodels._factory`) is the public entry point; it adds the pretrained zoo
on top of this, which is why the two live apart (loading a checkpoint builds the model first).
"""

from __future__ import annotations

from typing import Any

import torch

from pushdata.errors import ConfigError
from pushdata.shapes import Shape, get_shape
from pushmodels._registry import get_model_entry
from pushmodels.base import DynamicsModel

__all__ = ["build_model"]


def build_model(
    name: str, shape: Shape | str, *, device: str | torch.device | None = None, **config: Any
) -> DynamicsModel:
    """Build registered model ``name`` for ``shape`` with fresh weights and identity normalisation, in eval mode.

    Raises:
        ConfigError: unknown model name (with close suggestions) or bad architecture options.
    """
    entry = get_model_entry(name)
    if not isinstance(shape, Shape):
        shape = get_shape(shape)
    try:
        model = entry.builder(shape, **config)
    except TypeError as exc:
        raise ConfigError(f"model {name!r}: bad options {sorted(config)} ({exc}).") from exc
    if not isinstance(model, DynamicsModel):
        raise ConfigError(f"model {name!r} built a {type(model).__name__}, not a DynamicsModel.")
    return model.to(device or "cpu").eval()

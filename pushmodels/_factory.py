"""Building registered models: :func:`create` (the registry itself is :mod:`pushmodels._registry`)."""

from __future__ import annotations

from typing import Any

import torch

from pushdata.errors import ConfigError
from pushdata.shapes import Shape, get_shape
from pushmodels._registry import get_model_entry, list_models
from pushmodels.base import DynamicsModel

__all__ = ["create", "describe_models"]


def create(
    name: str, shape: Shape | str, *, device: str | torch.device | None = None, **config: Any
) -> DynamicsModel:
    """Build a registered model for ``shape``, with fresh weights and identity normalisation, in eval mode.

    Args:
        name: a name from :func:`pushmodels.list_models` (``"baseline"``, ``"deep"``).
        shape: a :class:`~pushdata.shapes.Shape`, or anything :func:`pushdata.shapes.get_shape` resolves.
        device: where to put the model (``"cpu"``, ``"cuda"``, ...); default CPU.
        **config: architecture options of the model (e.g. ``hidden=300``).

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


def describe_models(pattern: str | None = None, shape: Shape | str = "U") -> list[dict[str, Any]]:
    """One record per registered model (what ``pushctl zoo list`` shows).

    Returns:
        ``[{"name", "summary", "default_epochs", "n_parameters" (for ``shape``), "config"}, ...]``.
    """
    records = []
    for name in list_models(pattern):
        entry = get_model_entry(name)
        model = create(name, shape)
        records.append({"name": name, "summary": entry.summary, "default_epochs": entry.default_epochs,
                        "n_parameters": model.n_parameters(), "config": model.config()})
    return records

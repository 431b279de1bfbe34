"""Building registered models: :func:`create`, like timm's ``create_model`` (the registry itself is
:mod:`pushmodels._registry`, fresh models come from :mod:`pushmodels._builder`)."""

from __future__ import annotations

from typing import Any

import torch

from pushdata.errors import ConfigError
from pushdata.shapes import Shape, get_shape
from pushmodels._builder import build_model
from pushmodels._registry import get_model_entry, list_models
from pushmodels.base import DynamicsModel
from pushmodels.binding import bind_to_shape
from pushmodels.checkpoint import load_checkpoint, shapes_match
from pushmodels.errors import CheckpointError
from pushmodels.pretrained import list_pretrained, load_pretrained, pretrained_path

__all__ = ["create", "describe_models"]


def create(
    name: str,
    shape: Shape | str,
    *,
    pretrained: bool = False,
    device: str | torch.device | None = None,
    **config: Any,
) -> DynamicsModel:
    """Build registered model ``name`` for ``shape``, in eval mode.

    Example::

        model = pushmodels.create("deep", "U", pretrained=True)   # the zoo's deep-U weights
        fresh = pushmodels.create("deep", "U")                    # untrained, identity normalisation

    Args:
        name: a name from :func:`pushmodels.list_models` (``"baseline"``, ``"deep"``); unknown names get
            close suggestions.
        shape: a :class:`~pushdata.shapes.Shape`, or anything :func:`pushdata.shapes.get_shape` resolves.
        pretrained: load the weights of the pretrained zoo model ``"<name>-<shape>"``, or bind the
            shape-general ``"<name>-any"`` (e.g. ``pointnet-any``) to ``shape`` where there is no per-shape one
            (its architecture options come from its checkpoint); ``False`` builds fresh weights and identity
            normalisation.
        device: where to put the model (``"cpu"``, ``"cuda"``, ...); default CPU.
        **config: architecture options of a fresh model (e.g. ``hidden=300``); not with ``pretrained``.

    Raises:
        ConfigError: unknown model name or bad architecture options (or options with ``pretrained``).
        CheckpointError: ``pretrained`` and the zoo has no such model for this shape, or its model was
            trained for another geometry than ``shape``.
    """
    if not pretrained:
        return build_model(name, shape, device=device, **config)
    get_model_entry(name)  # an unknown architecture is named as such, with suggestions
    if config:
        raise ConfigError(f"create({name!r}, pretrained=True) takes its architecture from the zoo checkpoint; "
                          f"drop the options {sorted(config)} or pass pretrained=False.")
    wanted = shape if isinstance(shape, Shape) else get_shape(shape)
    zoo_name = f"{name}-{wanted.name}"
    available = [r["name"] for r in list_pretrained()]
    if zoo_name not in available and f"{name}-any" in available:  # one set of weights for every shape
        general = load_checkpoint(pretrained_path(f"{name}-any"), device=device)
        return bind_to_shape(general, wanted).model
    if zoo_name not in available:
        for_model = [n for n in available if n.startswith(f"{name}-")]
        raise CheckpointError(f"no pretrained {name!r} model for shape {wanted.name!r} in the zoo (pretrained "
                              f"{name!r} models: {', '.join(for_model) or 'none'}); train one with `pushctl zoo "
                              f"train --model {name}` and load it with pushmodels.load_checkpoint.")
    model = load_pretrained(zoo_name, device=device)
    if not shapes_match(model.shape, wanted):
        raise CheckpointError(f"zoo model {zoo_name!r} was trained for another geometry or perimeter table than "
                              f"the shape {wanted.name!r} given; train a model for it with `pushctl zoo train`.")
    return model


def describe_models(pattern: str | None = None, shape: Shape | str = "U") -> list[dict[str, Any]]:
    """One record per registered model (what ``pushctl zoo list`` shows).

    Returns:
        ``[{"name", "summary", "default_epochs", "n_parameters" (for ``shape``), "config"}, ...]``.
    """
    records = []
    for name in list_models(pattern):
        entry = get_model_entry(name)
        model = build_model(name, shape)
        records.append({"name": name, "summary": entry.summary, "default_epochs": entry.default_epochs,
                        "n_parameters": model.n_parameters(), "config": model.config()})
    return records

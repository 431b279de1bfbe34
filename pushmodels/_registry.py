"""The model registry: names -> builders of :class:`~pushmodels.base.DynamicsModel` (in the style of timm).

A builder is registered with :func:`register_model`; :func:`list_models` filters the names with shell-style
wildcards. Building lives in :mod:`pushmodels._factory`.
"""

from __future__ import annotations

import fnmatch
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from pushdata.errors import ConfigError, unknown_name_message

__all__ = ["ModelEntry", "register_model", "list_models", "get_model_entry", "is_model"]


@dataclass(frozen=True)
class ModelEntry:
    """One registered model.

    Attributes:
        name: registry name (``"baseline"``, ``"deep"``).
        builder: ``builder(shape, **config) -> DynamicsModel``, usually the model class itself.
        default_epochs: training epochs used when :class:`~pushmodels.config.TrainConfig` leaves them unset.
        summary: first line of the builder's docstring.
        default_schedule: learning-rate schedule used when :class:`~pushmodels.config.TrainConfig` leaves it
            unset (``"plateau"`` or ``"onecycle"``).
        default_lr: (initial or peak) learning rate used when the :class:`~pushmodels.config.TrainConfig`
            leaves it unset.
    """

    name: str
    builder: Callable[..., Any]
    default_epochs: int
    summary: str
    default_schedule: str = "plateau"
    default_lr: float = 1e-3


_MODELS: dict[str, ModelEntry] = {}


def register_model(
    name: str, *, default_epochs: int = 200, default_schedule: str = "plateau", default_lr: float = 1e-3
) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Class/function decorator registering a model builder under ``name``.

    Args:
        name: the registry name; registering a name twice raises :class:`ConfigError`.
        default_epochs: the number of training epochs that suits this model.
        default_schedule: the learning-rate schedule that suits it (see :class:`~pushmodels.config.TrainConfig`).
        default_lr: the learning rate that suits it under that schedule.
    """

    def decorator(builder: Callable[..., Any]) -> Callable[..., Any]:
        if name in _MODELS:
            raise ConfigError(f"model {name!r} is already registered (by {_MODELS[name].builder!r}); "
                              "choose another name.")
        doc = (builder.__doc__ or "").strip().splitlines()
        _MODELS[name] = ModelEntry(name, builder, int(default_epochs), doc[0] if doc else "", str(default_schedule),
                                   float(default_lr))
        if isinstance(builder, type):
            builder.model_name = name  # type: ignore[attr-defined]
        return builder

    return decorator


def list_models(pattern: str | None = None) -> list[str]:
    """Sorted registered model names, optionally filtered by an fnmatch pattern such as ``"d*"``."""
    names = sorted(_MODELS)
    return names if pattern is None else [n for n in names if fnmatch.fnmatchcase(n, pattern)]


def is_model(name: str) -> bool:
    """Whether ``name`` is registered."""
    return name in _MODELS


def get_model_entry(name: str) -> ModelEntry:
    """The registry entry of ``name``; unknown names raise :class:`ConfigError` suggesting close ones."""
    try:
        return _MODELS[name]
    except KeyError:
        raise ConfigError(unknown_name_message("model", str(name), _MODELS)) from None

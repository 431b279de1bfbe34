"""Torch device names, checked once with a clear error."""

from __future__ import annotations

import torch

from pushdata.errors import ConfigError

__all__ = ["resolve_device"]


def resolve_device(name: str) -> torch.device:
    """Parse a torch device name; raise :class:`ConfigError` if it is malformed or not available here."""
    try:
        device = torch.device(name)
    except (RuntimeError, TypeError, ValueError) as exc:
        raise ConfigError(f"device {name!r} is not a torch device name ({exc}); use 'cpu' or 'cuda'.") from exc
    if device.type == "cuda" and not torch.cuda.is_available():
        raise ConfigError(f"device {name!r} was asked for but CUDA is not available; use device='cpu'.")
    return device

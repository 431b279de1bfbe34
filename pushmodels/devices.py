"""Torch device names, checked once with a clear error."""

from __future__ import annotations

import torch

from pushdata.errors import ConfigError

__all__ = ["resolve_device"]

_COMPUTE_TYPES = ("cpu", "cuda", "mps")


def resolve_device(name: str) -> torch.device:
    """Parse a torch device name; raise :class:`ConfigError` if it is malformed or not available here."""
    try:
        device = torch.device(name)
    except (RuntimeError, TypeError, ValueError) as exc:
        raise ConfigError(f"device {name!r} is not a torch device name ({exc}); use 'cpu' or 'cuda'.") from exc
    if device.type not in _COMPUTE_TYPES:
        raise ConfigError(f"device {name!r} cannot run pushctl's models; use one of {', '.join(_COMPUTE_TYPES)}.")
    if device.type == "cuda" and not torch.cuda.is_available():
        raise ConfigError(f"device {name!r} was asked for but CUDA is not available; use device='cpu'.")
    if device.type == "cuda" and device.index is not None and device.index >= torch.cuda.device_count():
        raise ConfigError(f"device {name!r}: this machine has {torch.cuda.device_count()} CUDA device(s).")
    if device.type == "mps" and not torch.backends.mps.is_available():
        raise ConfigError(f"device {name!r} was asked for but Apple's MPS is not available here; use device='cpu'.")
    return device

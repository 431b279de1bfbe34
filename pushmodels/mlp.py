"""The paper's two networks (sections II.B and II.C), registered as ``baseline`` and ``deep``.

Both read the same input (:mod:`pushmodels.features`) and predict the normalised body-frame displacement
(:mod:`pushmodels.base`).
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence
from typing import Any

import torch
from torch import nn

from pushdata.errors import ConfigError
from pushdata.shapes import Shape
from pushmodels._registry import register_model
from pushmodels.base import DynamicsModel, PaperInputLayer

__all__ = ["BaselineMLP", "DeepMLP"]


MAX_WIDTH = 4096
"""Widest hidden layer accepted (from options or a checkpoint's config.json), so that a bad value cannot ask
for gigabytes of weights."""
MAX_LAYERS = 32


def _positive_int(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or not 1 <= int(value) <= MAX_WIDTH:
        raise ConfigError(f"{name} must be an integer in [1, {MAX_WIDTH}], got {value!r}.")
    return int(value)


@register_model("baseline", default_epochs=100)
class BaselineMLP(DynamicsModel):
    """The paper's baseline MLP: input -> 200 -> ReLU -> 200 -> tanh -> 3.

    Two hidden layers of ``hidden`` (200) units; ReLU after the first ("due to the binary nature of the
    input data"), tanh after the second. Trained for 100 epochs by default: the paper trains the deep
    network for 200 epochs "due to the larger number of parameters", i.e. the baseline for fewer.

    Args:
        shape: the pushed shape.
        hidden: width of both hidden layers.
        pose_inputs: feed ``x_t`` and ``p^W`` (the paper does; see :mod:`pushmodels.base`).
    """

    def __init__(self, shape: Shape, hidden: int = 200, pose_inputs: bool = True) -> None:
        super().__init__(shape, pose_inputs)
        self.hidden = _positive_int("hidden", hidden)
        self.input_layer = PaperInputLayer(self.n_points, self.hidden)
        self.hidden_layer = nn.Linear(self.hidden, self.hidden)
        self.output_layer = nn.Linear(self.hidden, 3)

    def network(self, features: torch.Tensor, p: torch.Tensor) -> torch.Tensor:
        """``(B, 8)``, ``(B,)`` -> normalised ``delta (B, 3)``."""
        h = self.input_layer(features, p).relu_()
        h = self.hidden_layer(h).tanh_()
        return self.output_layer(h)

    def config(self) -> dict[str, Any]:
        """``{"hidden": 200, "pose_inputs": True}``."""
        return {"hidden": self.hidden, "pose_inputs": self.pose_inputs}


@register_model("deep", default_epochs=200)
class DeepMLP(DynamicsModel):
    """The paper's deeper "point-cloud inspired" MLP: input -> 256 -> 128 -> 64 -> 3, batch norm and dropout.

    Each hidden layer is ``Linear -> BatchNorm1d -> ReLU -> Dropout(0.1)`` (the paper: "batch
    normalization and dropout (with a rate of 0.1) after each layer"; it does not name the activation, we
    use ReLU). Trained for 200 epochs by default, as in the paper.

    Args:
        shape: the pushed shape.
        hidden: widths of the hidden layers.
        dropout: dropout probability after each hidden layer.
        pose_inputs: feed ``x_t`` and ``p^W`` (the paper does; see :mod:`pushmodels.base`).
    """

    def __init__(
        self, shape: Shape, hidden: Sequence[int] = (256, 128, 64), dropout: float = 0.1, pose_inputs: bool = True
    ) -> None:
        super().__init__(shape, pose_inputs)
        if isinstance(hidden, (str, bytes)) or not isinstance(hidden, Sequence):
            raise ConfigError(f"hidden must be a list of layer widths such as [256, 128, 64], got {hidden!r}.")
        if len(hidden) > MAX_LAYERS:
            raise ConfigError(f"hidden must list at most {MAX_LAYERS} layer widths, got {len(hidden)}.")
        widths = [_positive_int("each hidden width", w) for w in hidden]
        if not widths:
            raise ConfigError("hidden must list at least one layer width, e.g. [256, 128, 64].")
        if not (isinstance(dropout, (int, float)) and 0.0 <= float(dropout) < 1.0):
            raise ConfigError(f"dropout must be in [0, 1), got {dropout!r}.")
        self.hidden = tuple(widths)
        self.dropout = float(dropout)
        self.input_layer = PaperInputLayer(self.n_points, widths[0])
        self.linears = nn.ModuleList(nn.Linear(a, b) for a, b in zip(widths[:-1], widths[1:]))
        self.norms = nn.ModuleList(nn.BatchNorm1d(w) for w in widths)
        self.drop = nn.Dropout(self.dropout)
        self.output_layer = nn.Linear(widths[-1], 3)

    def network(self, features: torch.Tensor, p: torch.Tensor) -> torch.Tensor:
        """``(B, 8)``, ``(B,)`` -> normalised ``delta (B, 3)``."""
        h = self.drop(torch.relu(self.norms[0](self.input_layer(features, p))))
        for linear, norm in zip(self.linears, self.norms[1:]):
            h = self.drop(torch.relu(norm(linear(h))))
        return self.output_layer(h)

    def config(self) -> dict[str, Any]:
        """``{"hidden": [256, 128, 64], "dropout": 0.1, "pose_inputs": True}``."""
        return {"hidden": list(self.hidden), "dropout": self.dropout, "pose_inputs": self.pose_inputs}

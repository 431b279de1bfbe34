"""The :class:`DynamicsModel` interface: ``f(x_t, u_t) -> x_t+1`` for one shape, batched, in torch.

Output mapping (shared by every model). The network does not predict ``x_t+1`` directly but the
**body-frame displacement** ``delta = [dx_body, dy_body, dtheta]`` of the push, as a residual on ``x_t``::

    x_t+1 = [x, y] + R(theta) [dx_body, dy_body],    theta_t+1 = wrap(theta + dtheta)

Why: pushing a rigid body on a uniform table does not depend on where the body is or how it is turned in
the world, only on where and how it is pushed in its own frame. In the body frame the targets of all
training transitions are alike (a push at point ``p`` along ``phi`` always moves the body "the same way"),
so the network does not have to learn the rotation ``R(theta)`` itself, the "no motion" prediction is
``delta = 0``, and ``theta`` stays wrapped by construction. Inputs keep the paper's layout
(:mod:`pushmodels.features`; ``theta`` as cos/sin). Inputs (the 8 continuous features) and outputs
(``delta``) are standardised with the mean and standard deviation of the training set; the statistics are
buffers, so they travel with the weights in the checkpoint.

Option ``pose_inputs=False`` (both models): the paper feeds the world pose ``x_t`` and the world point
``p^W``; for a body-frame residual these carry no information about the push on a uniform table, and with
the paper's 2000 transitions the networks fit noise through them. With ``pose_inputs=False`` the features
``x, y, cos theta, sin theta, p_x^W, p_y^W`` are multiplied by 0 (the layer keeps the paper's shape); in our
runs this lowers the validation loss markedly, most for the baseline (``scripts/bench_models.py accuracy``
measures it). The default stays the paper's input.

Every model holds its shape context as buffers: the perimeter table (for ``p^W``) and the body-frame cloud
(for the loss). Call the model in eval mode for prediction (``model.eval()``; :meth:`DynamicsModel.predict`
does that, validates the input and works in chunks under ``torch.inference_mode``).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import torch
from torch import nn

from pushdata.errors import ConfigError
from pushdata.shapes import Shape
from pushmodels.features import CONTINUOUS_NAMES, check_actions, check_states, continuous_features, input_names
from pushmodels.planar import compose, relative_pose

__all__ = ["DynamicsModel", "PaperInputLayer", "set_statistics"]

_N_CONTINUOUS = len(CONTINUOUS_NAMES)


class PaperInputLayer(nn.Linear):
    """The dense first layer on the paper's input row ``(n_p + 8)``, evaluated without the one-hot block.

    ``weight`` is ``(out, n_p + 8)`` in the column order of :func:`pushmodels.features.input_names`, exactly the
    paper's layer (and its default initialisation). ``forward(features, p)`` computes
    ``W_cont @ features + W[:, 6 + p] + bias``, which equals ``W @ I + bias`` for the full row ``I``.
    """

    continuous_columns: torch.Tensor

    def __init__(self, n_points: int, out_features: int) -> None:
        super().__init__(n_points + _N_CONTINUOUS, out_features)
        self.n_points = int(n_points)
        columns = [*range(6), n_points + 6, n_points + 7]
        self.register_buffer("continuous_columns", torch.tensor(columns, dtype=torch.long), persistent=False)

    def forward(self, features: torch.Tensor, p: torch.Tensor) -> torch.Tensor:  # type: ignore[override]
        """``features (B, 8)`` (normalised), ``p (B,)`` long -> ``(B, out)``."""
        table = (self.weight[:, 6 : 6 + self.n_points].t() + self.bias).contiguous()
        # In-place addmm_ into the gathered rows is ~10x faster on CPU than an out-of-place addmm here.
        return table.index_select(0, p).addmm_(features, self.weight.index_select(1, self.continuous_columns).t())


def set_statistics(model: nn.Module, features: torch.Tensor, delta: torch.Tensor) -> None:
    """Set ``model``'s ``input_mean/std`` from raw features ``(N, F)`` and ``output_mean/std`` from body-frame
    displacements ``(N, 3)`` (population statistics; columns with (near) zero spread keep a std of 1)."""
    for (mean_name, std_name), values in ((("input_mean", "input_std"), features),
                                          (("output_mean", "output_std"), delta)):
        mean, std = values.mean(0), values.std(0, unbiased=False)
        std = torch.where(std > 1e-9, std, torch.ones_like(std))
        getattr(model, mean_name).copy_(mean)
        getattr(model, std_name).copy_(std)


class DynamicsModel(nn.Module):
    """Base class: a learned ``x_t+1 = f(x_t, u_t)`` for one shape (see the module docstring).

    Subclasses build their layers in ``__init__(shape, **config)``, implement :meth:`network` and
    :meth:`config`, and register with :func:`pushmodels.register_model`.

    Args:
        shape: the pushed shape; its perimeter table and cloud become float32 buffers.
        pose_inputs: feed the pose-dependent features (the paper does); see the module docstring.

    Attributes:
        shape: the :class:`~pushdata.shapes.Shape`.
        perimeter_points_body: ``(n_p, 2)`` buffer, m. cloud_body: ``(N, 2)`` buffer, m.
        input_mean, input_std: ``(8,)`` buffers; output_mean, output_std: ``(3,)`` buffers.
    """

    model_name: ClassVar[str] = ""
    invariant: ClassVar[bool] = False
    """Whether the prediction is ``compose(x_t, displacement(u_t))`` with a displacement that depends on the
    action only (no world pose): then :meth:`displacement` exists and planners may batch it over a horizon."""
    perimeter_points_body: torch.Tensor
    cloud_body: torch.Tensor
    input_mean: torch.Tensor
    input_std: torch.Tensor
    output_mean: torch.Tensor
    output_std: torch.Tensor
    input_mask: torch.Tensor

    def __init__(self, shape: Shape, pose_inputs: bool = True) -> None:
        super().__init__()
        if not isinstance(pose_inputs, bool):
            raise ConfigError(f"pose_inputs must be true or false, got {pose_inputs!r}.")
        self.shape = shape
        self.pose_inputs = pose_inputs
        mask = [1.0 if pose_inputs or name in ("l", "phi") else 0.0 for name in CONTINUOUS_NAMES]
        self.register_buffer("input_mask", torch.tensor(mask), persistent=False)
        self.register_buffer("perimeter_points_body", torch.tensor(shape.perimeter_points_body, dtype=torch.float32))
        self.register_buffer("cloud_body", torch.tensor(shape.cloud_body, dtype=torch.float32))
        self.register_buffer("input_mean", torch.zeros(_N_CONTINUOUS))
        self.register_buffer("input_std", torch.ones(_N_CONTINUOUS))
        self.register_buffer("output_mean", torch.zeros(3))
        self.register_buffer("output_std", torch.ones(3))

    # ------------------------------------------------------------------ to implement
    def network(self, features: torch.Tensor, p: torch.Tensor) -> torch.Tensor:
        """Map normalised continuous features ``(B, 8)`` and point indices ``(B,)`` to normalised ``delta (B, 3)``."""
        raise NotImplementedError

    def config(self) -> dict[str, Any]:
        """The architecture keyword arguments (``create(name, shape, **model.config())`` rebuilds it)."""
        return {}

    # ------------------------------------------------------------------ properties
    @property
    def n_points(self) -> int:
        """Number of perimeter points ``n_p`` (the size of the one-hot block)."""
        return int(self.perimeter_points_body.shape[0])

    @property
    def device(self) -> torch.device:
        """Device of the model's buffers."""
        return self.cloud_body.device

    def input_layout(self) -> list[str]:
        """Names of the input columns the network reads (the paper's row, :func:`pushmodels.features.input_names`)."""
        return input_names(self.n_points)

    def n_parameters(self) -> int:
        """Number of trainable parameters."""
        return sum(p.numel() for p in self.parameters() if p.requires_grad)

    # ------------------------------------------------------------------ the hot path
    def features(
        self, state: torch.Tensor, action: torch.Tensor, point_index: torch.Tensor | None = None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Normalised continuous features ``(B, 8)`` and point indices ``(B,)`` of a batch."""
        features, p = continuous_features(state, action, self.perimeter_points_body, point_index)
        normalised = (features - self.input_mean) / self.input_std
        return (normalised if self.pose_inputs else normalised * self.input_mask), p

    def predict_delta(
        self, state: torch.Tensor, action: torch.Tensor, point_index: torch.Tensor | None = None
    ) -> torch.Tensor:
        """Body-frame displacement ``(B, 3)`` ``[dx_body (m), dy_body (m), dtheta (rad)]`` of each push."""
        dtype = self.cloud_body.dtype
        state, action = state.to(dtype), action.to(dtype)
        features, p = self.features(state, action, point_index)
        return self.network(features, p) * self.output_std + self.output_mean

    def displacement(self, action: torch.Tensor, point_index: torch.Tensor | None = None) -> torch.Tensor:
        """Body-frame displacement ``(B, 3)`` from actions ``(B, 3)`` alone; only for :attr:`invariant` models.

        Raises:
            ConfigError: the model reads the world pose (``invariant`` is false); call it with states.
        """
        raise ConfigError(f"model {self.model_name!r} is not SE(2)-invariant (its prediction depends on the world "
                          "pose); use model(state, action) or predict_delta(state, action).")

    def forward(
        self, state: torch.Tensor, action: torch.Tensor, point_index: torch.Tensor | None = None
    ) -> torch.Tensor:
        """Next states ``(B, 3)`` world ``[x, y, theta]`` (theta wrapped) from states and actions ``(B, 3)``.

        Args:
            state: ``(B, 3)`` world states (m, m, rad), any float dtype (cast to the model's).
            action: ``(B, 3)`` ``[p, phi, l]``; ``p`` is the perimeter index as float values that are
                integers (MPPI's averages may be off by a little): it is rounded here and taken modulo
                ``n_p`` (see :func:`pushmodels.features.point_index`).
            point_index: optional ``(B,)`` long tensor of indices ``p``, used instead of ``action[:, 0]``.

        Returns:
            ``(B, 3)`` in the dtype of ``state`` (the network itself runs in the model's dtype, float32
            unless ``model.double()``; the residual is added to the state at the state's precision).

        No validation happens here (the hot path); use :meth:`predict` or
        :func:`pushmodels.features.check_actions` on untrusted input.
        """
        if not state.is_floating_point():
            state = state.to(self.cloud_body.dtype)
        return compose(state, self.predict_delta(state, action, point_index).to(state.dtype))

    # ------------------------------------------------------------------ conveniences
    def fit_normalization(self, state: torch.Tensor, action: torch.Tensor, next_state: torch.Tensor) -> None:
        """Set the input/output statistics from training transitions ``(N, 3)`` each (computed in float64).

        Columns with (near) zero spread keep a standard deviation of 1.
        """
        state64, action64 = state.detach().double().cpu(), action.detach().double().cpu()
        features, _ = continuous_features(state64, action64, self.perimeter_points_body.double().cpu())
        delta = relative_pose(state64, next_state.detach().double().cpu())
        set_statistics(self, features, delta)

    def normalization(self) -> dict[str, list[float]]:
        """The four normalisation vectors as plain lists (for JSON)."""
        return {name: getattr(self, name).detach().cpu().double().tolist()
                for name in ("input_mean", "input_std", "output_mean", "output_std")}

    def predict(
        self, state: Any, action: Any, *, batch_size: int = 4096, check: bool = True
    ) -> Any:
        """Validated, batched prediction in eval mode under ``torch.inference_mode``.

        Args:
            state: ``(B, 3)`` or ``(3,)`` world states (numpy array, list or tensor).
            action: ``(B, 3)`` or ``(3,)`` actions ``[p, phi, l]``.
            batch_size: rows per chunk (chunks of a few thousand rows keep the work in the CPU caches).
            check: validate with :func:`~pushmodels.features.check_actions` (refuses fractional or
                out-of-range ``p``) and :func:`~pushmodels.features.check_states`.

        Returns:
            Next states with the batch shape of the input: a float64 numpy array for non-tensor input, a
            tensor on the model's device otherwise.
        """
        as_tensor = isinstance(state, torch.Tensor)
        single = np.ndim(state) == 1 if not as_tensor else state.dim() == 1
        if check:
            state_t = torch.from_numpy(check_states(state))
            action_t = torch.from_numpy(check_actions(action, self.n_points))
        else:
            state_t, action_t = torch.as_tensor(state).reshape(-1, 3), torch.as_tensor(action).reshape(-1, 3)
        if len(state_t) != len(action_t):
            raise ConfigError(f"got {len(state_t)} states but {len(action_t)} actions; pass one action per state.")
        dtype, device = self.cloud_body.dtype, self.device
        was_training = self.training
        self.eval()
        try:
            with torch.inference_mode():
                chunks = [
                    self(state_t[i : i + batch_size].to(device, dtype), action_t[i : i + batch_size].to(device, dtype))
                    for i in range(0, len(state_t), batch_size)
                ]
                out = torch.cat(chunks) if chunks else torch.zeros((0, 3), dtype=dtype, device=device)
        finally:
            self.train(was_training)
        if single:
            out = out[0]
        return out if as_tensor else out.double().cpu().numpy()

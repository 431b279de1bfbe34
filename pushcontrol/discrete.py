"""How MPPI samples and updates its integer action dimensions (e.g. the push point index ``p``).

Two strategies, chosen once when the controller is built (``MPPIConfig.discrete_strategy``):

- :class:`RoundStrategy` (``"round"``, the paper's way): the integer dimension is sampled like a continuous one
  (Gaussian around the nominal), then rounded, clipped to the bounds and moved to the nearest allowed value
  before anything sees it. The nominal stays real-valued and is averaged like the other dimensions; this only
  works because the clockwise numbering of the perimeter makes neighbouring indices push similarly.
- :class:`CategoricalStrategy` (``"categorical"``): one categorical distribution per horizon step over the
  allowed values, sampled directly. After each rollout the distribution moves towards the MPPI weights of the
  values sampled (``smoothing``), spreads a little mass to neighbouring values (``neighbour_mix``, wrapping
  for circular dimensions) and keeps a floor of uniform mass over the allowed values (``floor``) so that it
  never stops exploring. Averaging indices never happens, so an index between two good ones is never chosen
  merely because it lies between them, and a wrap from ``n_p - 1`` to ``0`` is not a jump across the table.
  The continuous dimensions of a step are averaged over the samples that used that step's most likely
  discrete value (a "conditional" mean), so the returned ``phi``/``l`` belong to the returned ``p``.

Both produce action tensors whose integer dimensions hold exact integers (as floats) inside the bounds and
inside the allowed mask; nothing fractional, out of range or disallowed is ever given to the dynamics.
"""

from __future__ import annotations

import numpy as np
import torch

from pushcontrol.action_space import ActionSpace, nearest_allowed

__all__ = ["RoundStrategy", "CategoricalStrategy", "nearest_allowed_table"]


def nearest_allowed_table(mask: np.ndarray, circular: bool) -> np.ndarray:
    """For every value offset ``i`` the nearest allowed offset (ties go to the lower offset).

    Args:
        mask: ``(n,)`` bool, allowed values.
        circular: measure distance around a circle of ``n`` values.

    Returns:
        ``(n,)`` int64 offsets ``j`` with ``mask[j]`` True.
    """
    return nearest_allowed(np.arange(mask.size), mask, circular)


class RoundStrategy:
    """Gaussian sampling of the integer dimensions, rounded for the dynamics (the paper's way).

    Args:
        space: the action space.
        device: torch device of the controller.
        dtype: floating dtype of the controller.
    """

    uses_gaussian = True
    """The integer dimensions get Gaussian noise from the controller (their sigma is in index units)."""

    def __init__(self, space: ActionSpace, device: torch.device, dtype: torch.dtype) -> None:
        self._dims = torch.tensor(space.discrete, dtype=torch.long, device=device)
        self._low = torch.tensor([space.low[d] for d in space.discrete], dtype=dtype, device=device)
        self._high = torch.tensor([space.high[d] for d in space.discrete], dtype=dtype, device=device)
        # One lookup table for all discrete dims: offset of dim j is stored at _base[j] + value - low.
        tables = [nearest_allowed_table(space.allowed_mask(d), d in space.circular) for d in space.discrete]
        sizes = np.array([len(t) for t in tables], dtype=np.int64)
        base = np.cumsum(sizes) - sizes
        self._base = torch.tensor(base, dtype=torch.long, device=device)
        table = np.concatenate(tables) if tables else np.zeros(0, dtype=np.int64)
        self._table = torch.tensor(table, dtype=torch.long, device=device)

    def _to_allowed(self, values: torch.Tensor) -> torch.Tensor:
        """``(..., D)`` real values -> ``(..., D)`` allowed integers (as floats): round, clip, look up."""
        offset = (torch.round(values).clamp(self._low, self._high) - self._low).long()
        return self._table[offset + self._base].to(values.dtype) + self._low

    def sample(self, perturbed: torch.Tensor) -> torch.Tensor:
        """Make the executable actions from the Gaussian samples.

        Args:
            perturbed: ``(K, T, A)`` clamped Gaussian samples (the controller's ``V``).

        Returns:
            ``(K, T, A)`` with the integer dimensions rounded to allowed values (a new tensor).
        """
        actions = perturbed.clone()
        actions[..., self._dims] = self._to_allowed(perturbed[..., self._dims])
        return actions

    def continuous_weights(self, weights: torch.Tensor, horizon: int) -> torch.Tensor:
        """``(K,)`` MPPI weights -> ``(K, T)`` weights for the nominal update (the same at every step)."""
        return weights[:, None].expand(-1, horizon)

    def update(self, weights: torch.Tensor) -> None:
        """Nothing to do: the integer dimensions are part of the averaged Gaussian nominal."""

    def nominal(self, nominal: torch.Tensor) -> torch.Tensor:
        """``(T, A)`` real nominal -> ``(T, A)`` executable nominal (integer dims rounded to allowed values)."""
        out = nominal.clone()
        out[:, self._dims] = self._to_allowed(nominal[:, self._dims])
        return out

    def shift(self) -> None:
        """Nothing to shift besides the controller's nominal."""

    def reset(self) -> None:
        """No state of its own."""


class CategoricalStrategy:
    """One categorical distribution per horizon step and integer dimension, updated from the MPPI weights.

    Args:
        space: the action space.
        num_samples: K.
        horizon: T.
        smoothing: step size ``alpha`` in ``P <- (1 - alpha) P + alpha * weighted_counts`` (0 < alpha <= 1).
        floor: share ``epsilon`` of uniform mass over the allowed values mixed in after each update.
        neighbour_mix: share of each value's mass given to each of its two neighbours (``0 <= . < 0.5``).
        include_nominal: sample 0 uses the most likely value of each step (the nominal plan).
        generator: the controller's torch generator.
        device: torch device.
        dtype: floating dtype.
    """

    uses_gaussian = False
    """The integer dimensions get no Gaussian noise; they are drawn here."""

    def __init__(
        self,
        space: ActionSpace,
        num_samples: int,
        horizon: int,
        smoothing: float,
        floor: float,
        neighbour_mix: float,
        include_nominal: bool,
        generator: torch.Generator,
        device: torch.device,
        dtype: torch.dtype,
    ) -> None:
        self._dims = list(space.discrete)
        self._low = [space.low[d] for d in space.discrete]
        self._K, self._T = num_samples, horizon
        self._alpha, self._eps = float(smoothing), float(floor)
        self._n_nominal = 1 if include_nominal else 0
        self._gen = generator
        self._uniform: list[torch.Tensor] = []  # (n,) per dim, zero on disallowed values
        self._mix: list[torch.Tensor] = []  # (n, n) row-stochastic neighbour mixing, zero on disallowed
        for d in space.discrete:
            mask = space.allowed_mask(d)
            self._uniform.append(torch.tensor(mask / mask.sum(), dtype=dtype, device=device))
            self._mix.append(torch.tensor(_mixing_matrix(mask, neighbour_mix, d in space.circular),
                                          dtype=dtype, device=device))
        self._probs: list[torch.Tensor] = []
        self._index: list[torch.Tensor] = []  # last sampled offsets (K, T) per dim
        self.reset()

    @property
    def probabilities(self) -> list[torch.Tensor]:
        """Per discrete dimension, the ``(T, n)`` probabilities over values ``low .. high``."""
        return list(self._probs)

    def sample(self, perturbed: torch.Tensor) -> torch.Tensor:
        """Draw the integer dimensions.

        Args:
            perturbed: ``(K, T, A)`` clamped Gaussian samples of the continuous dimensions (integer columns
                are ignored).

        Returns:
            ``(K, T, A)`` actions whose integer dimensions hold values drawn from the distributions (sample 0
            holds the most likely values when ``include_nominal``).
        """
        actions = perturbed.clone()
        self._index = []
        for j, d in enumerate(self._dims):
            probs = self._probs[j]
            index = torch.multinomial(probs, self._K, replacement=True, generator=self._gen).T  # (K, T)
            index[: self._n_nominal] = probs.argmax(dim=1)
            self._index.append(index)
            actions[..., d] = index.to(actions.dtype) + self._low[j]
        return actions

    def update(self, weights: torch.Tensor) -> None:
        """Move each step's distribution towards the weighted histogram of the values sampled.

        Args:
            weights: ``(K,)`` normalised MPPI weights of the last samples.
        """
        for j in range(len(self._dims)):
            probs = self._probs[j]
            one_hot = torch.nn.functional.one_hot(self._index[j], probs.shape[1]).to(weights.dtype)  # (K,T,n)
            counts = torch.einsum("k,ktn->tn", weights, one_hot) @ self._mix[j]
            probs = (1.0 - self._alpha) * probs + self._alpha * counts
            self._probs[j] = (1.0 - self._eps) * probs + self._eps * self._uniform[j]

    def continuous_weights(self, weights: torch.Tensor, horizon: int) -> torch.Tensor:
        """``(K,)`` weights -> ``(K, T)``: at step t only the samples that used step t's most likely values.

        A tiny share of the plain weights is kept so that a step whose most likely value was not sampled
        falls back to the ordinary weighted mean. Call after :meth:`update`.
        """
        match = torch.ones_like(self._index[0], dtype=weights.dtype)
        for j in range(len(self._dims)):
            match = match * (self._index[j] == self._probs[j].argmax(dim=1)).to(weights.dtype)
        return weights[:, None] * (match + 1e-6)

    def nominal(self, nominal: torch.Tensor) -> torch.Tensor:
        """``(T, A)`` nominal -> ``(T, A)`` with integer dims set to each step's most likely value."""
        out = nominal.clone()
        for j, d in enumerate(self._dims):
            out[:, d] = self._probs[j].argmax(dim=1).to(out.dtype) + self._low[j]
        return out

    def shift(self) -> None:
        """Warm start: drop step 0, move the others forward, start the last step uniform."""
        for j in range(len(self._dims)):
            self._probs[j] = torch.cat([self._probs[j][1:], self._uniform[j][None]], dim=0)

    def reset(self) -> None:
        """Uniform over the allowed values at every step."""
        self._probs = [u[None].repeat(self._T, 1) for u in self._uniform]


def _mixing_matrix(mask: np.ndarray, share: float, circular: bool) -> np.ndarray:
    """``(n, n)`` row-stochastic matrix spreading ``share`` of each value's mass to each allowed neighbour."""
    n = mask.size
    mix = np.eye(n) * (1.0 - 2.0 * share)
    for step in (-1, 1):
        cols = np.arange(n) + step
        rows = np.arange(n)
        if circular:
            cols = cols % n
        else:
            keep = (cols >= 0) & (cols < n)
            rows, cols = rows[keep], cols[keep]
        mix[rows, cols] += share
    mix[:, ~mask] = 0.0
    mix[~mask, :] = 0.0
    sums = mix.sum(axis=1, keepdims=True)
    return np.divide(mix, sums, out=np.zeros_like(mix), where=sums > 0)

"""The box of actions MPPI may choose from: bounds, integer dimensions and their allowed values.

An :class:`ActionSpace` knows nothing about pushing. For the push action ``u = [p, phi, l]`` of pushctl it is
built by :func:`push_action_space`: ``p`` is an integer dimension over ``[0, n_p - 1]`` whose allowed values
are the reachable perimeter points, and it is *circular* (index ``n_p - 1`` neighbours index ``0`` because the
perimeter table is numbered clockwise around a closed outline).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pushdata.errors import ConfigError
from pushdata.shapes import Shape
from pushdata.sim.config import ActionBounds

__all__ = ["ActionSpace", "push_action_space", "nearest_allowed"]


def nearest_allowed(offsets: Any, mask: np.ndarray, circular: bool) -> np.ndarray:
    """The nearest allowed value offset for every integer offset (ties go to the lower offset).

    The one rule for moving an index (a push point ``p``) onto an allowed one, used by
    :meth:`ActionSpace.clip`, the controller's integer strategies and its initial plan.

    Args:
        offsets: ``(...)`` integer offsets ``value - low`` in ``[0, n)``.
        mask: ``(n,)`` bool, the allowed offsets.
        circular: measure the distance around a circle of ``n`` values (offset ``n - 1`` neighbours 0).

    Returns:
        ``(...)`` offsets ``j`` with ``mask[j]`` True (int64).
    """
    allowed = np.flatnonzero(mask)
    distance = np.abs(np.asarray(offsets)[..., None] - allowed)
    if circular:
        distance = np.minimum(distance, mask.size - distance)
    return allowed[np.argmin(distance, axis=-1)].astype(np.int64)


@dataclass(frozen=True)
class ActionSpace:
    """Bounds and integer structure of an ``A``-dimensional action.

    Args:
        low: ``(A,)`` lower bounds, in the units of each dimension.
        high: ``(A,)`` upper bounds (``>= low``).
        discrete: indices of the dimensions that take integer values ``low[d], low[d] + 1, ..., high[d]``
            (their bounds must be integers).
        circular: indices (a subset of ``discrete``) whose values wrap around: ``high[d]`` neighbours
            ``low[d]``. Used for "nearest allowed value" and for the neighbour mixing of the categorical
            strategy.
        allowed: for some discrete dimensions, a boolean mask over the values ``low[d] .. high[d]``
            (length ``high[d] - low[d] + 1``); values whose mask is False are never sampled or returned.

    All fields are stored as tuples, so an ActionSpace is hashable and serialisable with :meth:`to_dict`.
    """

    low: tuple[float, ...]
    high: tuple[float, ...]
    discrete: tuple[int, ...] = ()
    circular: tuple[int, ...] = ()
    allowed: Mapping[int, tuple[bool, ...]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        low = tuple(float(v) for v in np.asarray(self.low, dtype=float).reshape(-1))
        high = tuple(float(v) for v in np.asarray(self.high, dtype=float).reshape(-1))
        if len(low) == 0 or len(low) != len(high):
            raise ConfigError(f"action bounds need equal non-zero lengths, got low={low} and high={high}.")
        if not all(np.isfinite(low) & np.isfinite(high)) or any(lo > hi for lo, hi in zip(low, high)):
            raise ConfigError(f"action bounds must be finite with low <= high, got low={low}, high={high}.")
        dims = len(low)
        discrete = tuple(sorted({int(d) for d in self.discrete}))
        circular = tuple(sorted({int(d) for d in self.circular}))
        for d in discrete:
            if not 0 <= d < dims:
                raise ConfigError(f"discrete dimension {d} is outside [0, {dims - 1}].")
            if low[d] != round(low[d]) or high[d] != round(high[d]):
                raise ConfigError(
                    f"discrete dimension {d} needs integer bounds, got [{low[d]}, {high[d]}]."
                )
        if not set(circular) <= set(discrete):
            raise ConfigError(f"circular dimensions {circular} must all be discrete ({discrete}).")
        allowed: dict[int, tuple[bool, ...]] = {}
        for key, mask in dict(self.allowed).items():
            d = int(key)
            if d not in discrete:
                raise ConfigError(f"an 'allowed' mask was given for dimension {d}, which is not discrete.")
            values = np.asarray(mask, dtype=bool).reshape(-1)
            expected = int(high[d] - low[d]) + 1
            if values.size != expected:
                raise ConfigError(
                    f"the allowed mask of dimension {d} has {values.size} entries; it needs one per value "
                    f"{int(low[d])}..{int(high[d])}, i.e. {expected}."
                )
            if not values.any():
                raise ConfigError(f"the allowed mask of dimension {d} allows no value at all.")
            allowed[d] = tuple(bool(v) for v in values)
        object.__setattr__(self, "low", low)
        object.__setattr__(self, "high", high)
        object.__setattr__(self, "discrete", discrete)
        object.__setattr__(self, "circular", circular)
        object.__setattr__(self, "allowed", allowed)

    @property
    def dim(self) -> int:
        """Number of action dimensions ``A``."""
        return len(self.low)

    def num_values(self, d: int) -> int:
        """Number of integer values of discrete dimension ``d``."""
        return int(self.high[d] - self.low[d]) + 1

    def allowed_mask(self, d: int) -> np.ndarray:
        """``(num_values(d),)`` bool mask of the allowed values of discrete dimension ``d``."""
        mask = self.allowed.get(d)
        return np.ones(self.num_values(d), dtype=bool) if mask is None else np.array(mask, dtype=bool)

    def contains(self, action: Any) -> bool:
        """True when ``action`` ``(..., A)`` is inside the bounds, integral and allowed on discrete dims.

        The bounds are compared at the precision of ``action`` (a float32 action equal to ``float32(high)``
        is inside); use :meth:`clip` to get float64 values inside the float64 bounds.
        """
        a = np.asarray(action)
        a = a if np.issubdtype(a.dtype, np.floating) else a.astype(float)
        if a.shape[-1:] != (self.dim,) or not np.isfinite(a).all():
            return False
        if (a < np.asarray(self.low, dtype=a.dtype)).any() or (a > np.asarray(self.high, dtype=a.dtype)).any():
            return False
        for d in self.discrete:
            values = a[..., d]
            if not np.array_equal(values, np.round(values)):
                return False
            index = (values - self.low[d]).astype(int)
            if not self.allowed_mask(d)[index].all():
                return False
        return True

    def clip(self, action: Any) -> np.ndarray:
        """``(..., A)`` float64 copy of ``action`` inside the bounds, with discrete dims on allowed integers.

        Use it to hand a controller's (float32) action to something that checks the bounds in float64,
        such as the simulator: ``float32(0.1) > 0.1``.
        """
        a = np.clip(np.asarray(action, dtype=float), self.low, self.high)
        for d in self.discrete:
            offset = (np.round(a[..., d]) - self.low[d]).astype(int)
            a[..., d] = nearest_allowed(offset, self.allowed_mask(d), d in self.circular) + self.low[d]
        return a

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON description; :meth:`from_dict` inverts it."""
        return {
            "low": list(self.low),
            "high": list(self.high),
            "discrete": list(self.discrete),
            "circular": list(self.circular),
            "allowed": {str(d): list(mask) for d, mask in self.allowed.items()},
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> ActionSpace:
        """Inverse of :meth:`to_dict`; raises :class:`ConfigError` on missing keys."""
        try:
            allowed = {int(d): tuple(mask) for d, mask in dict(data.get("allowed", {})).items()}
            return cls(
                low=tuple(data["low"]),
                high=tuple(data["high"]),
                discrete=tuple(data.get("discrete", ())),
                circular=tuple(data.get("circular", ())),
                allowed=allowed,
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"bad action space description ({exc}); expected ActionSpace.to_dict() keys.") from exc


def push_action_space(shape: Shape, bounds: ActionBounds | None = None) -> ActionSpace:
    """The action space of a push ``u = [p, phi, l]`` on ``shape``.

    Args:
        shape: the pushed shape; its unreachable perimeter points are never sampled.
        bounds: ranges of ``phi`` and ``l`` (the simulator's :class:`~pushdata.sim.ActionBounds` by
            default; pass tighter ones to keep MPPI inside the range the model was trained on).

    Returns:
        An :class:`ActionSpace` with ``p`` (dimension 0) discrete and circular over ``[0, n_p - 1]``,
        ``phi`` in ``[-max_phi, max_phi]`` (rad) and ``l`` in ``[min_push_length, max_push_length]`` (m).
    """
    bounds = ActionBounds() if bounds is None else bounds
    n_p = len(shape.perimeter_points_body)
    return ActionSpace(
        low=tuple(bounds.low(n_p)),
        high=tuple(bounds.high(n_p)),
        discrete=(0,),
        circular=(0,),
        allowed={0: tuple(bool(r) for r in shape.reachable)},
    )

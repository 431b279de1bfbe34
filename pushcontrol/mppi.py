"""Model Predictive Path Integral control (Williams et al., 2017), batched in PyTorch.

The controller knows nothing of pushing. It is given

- ``dynamics(state (K, S), action (K, A)) -> next_state (K, S)``,
- ``cost(state (K, S), action (K, A), t) -> (K,)``, the running cost of the state *reached* by applying
  ``action`` at horizon step ``t`` (``0 <= t < T``), and optionally
- ``terminal_cost(state (K, S)) -> (K,)`` of the last predicted state,

an :class:`~pushcontrol.action_space.ActionSpace` (bounds, integer dimensions, allowed values) and an
:class:`MPPIConfig`. Each :meth:`MPPI.command` samples ``K`` perturbed action sequences ``(K, T, A)`` around the
nominal sequence ``(T, A)``, rolls them out through the dynamics, weighs sequence ``k`` by

    w_k = exp(-(S_k - min_j S_j) / lambda) / sum_i exp(-(S_i - min_j S_j) / lambda),

moves the nominal to the weighted mean of the samples, returns its first action and shifts it one step
(warm start). This is a *softmin*: the sequence with the **lowest** cost weighs most. (Section III.D of the
paper says MPPI "averages the trajectories around the one giving the highest costs"; that is a slip of the
pen, the update concentrates on the lowest cost.) The control-cost term ``lambda * u^T Sigma^-1 eps`` of
Williams et al. is left out; put any action penalty into ``cost``.

Integer dimensions (the push point ``p``) are handled by a strategy from :mod:`pushcontrol.discrete`
(``"round"``: the paper's rounding; ``"categorical"``: per-step categorical distributions). Whatever the
strategy, the dynamics and cost only ever see integer values inside the bounds and the allowed mask.

**Invariant dynamics** (the fast path). When ``dynamics`` declares ``invariant = True`` and has a method
``displacement(action (N, A)) -> (N, 3)`` (e.g. :class:`pushmodels.geo.GeoMLP`), the state is a planar pose
``[x, y, theta]`` and each step's outcome is ``compose(x_t, displacement(u_t))`` with a displacement that does
not depend on ``x_t``. The rollout then predicts all ``K x T`` displacements at once, independent of the
states (one call on CUDA; on a CPU in cache-sized chunks of 2048 rows, see :data:`_CPU_DISPLACEMENT_ROWS`),
and composes them along the horizon with cumulative sums (:func:`compose_horizon`) instead of ``T``
sequential dynamics calls; the costs are the same. ``MPPI(..., invariant=False)`` forces the sequential rollout.

The constructor decides every option once (strategy, terminal cost, nominal sample, rollout), so
:meth:`MPPI.command` runs the same straight-line tensor code every call. All randomness comes from the controller's own
``torch.Generator`` seeded by ``MPPIConfig.seed``; the global RNG is never touched.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any, cast

import numpy as np
import torch

from pushcontrol.action_space import ActionSpace, nearest_allowed
from pushcontrol.discrete import CategoricalStrategy, RoundStrategy
from pushdata.config import check_config_keys
from pushdata.errors import ConfigError
from pushmodels.devices import resolve_device
from pushmodels.planar import wrap_angle

__all__ = ["MPPIConfig", "MPPI", "Dynamics", "RunningCost", "TerminalCost", "DISCRETE_STRATEGIES",
           "compose_horizon"]

Dynamics = Callable[[torch.Tensor, torch.Tensor], torch.Tensor]
"""``(state (K, S), action (K, A)) -> next_state (K, S)``."""
RunningCost = Callable[[torch.Tensor, torch.Tensor, int], torch.Tensor]
"""``(state (K, S), action (K, A), t) -> cost (K,)``."""
TerminalCost = Callable[[torch.Tensor], torch.Tensor]
"""``(state (K, S)) -> cost (K,)``."""

DISCRETE_STRATEGIES = ("round", "categorical")
_DTYPES = {"float32": torch.float32, "float64": torch.float64}
_BAD_COST = 1e12  # replaces NaN / inf costs so a diverging sample simply gets no weight
_CPU_DISPLACEMENT_ROWS = 2048
"""Rows per displacement call of the batched rollout on a CPU. Beyond a few thousand rows the activations of
a model like geo-U (3 x 256) spill out of the CPU caches and one call gets slower than several: 10,000 rows
took 52 ms in one call and 38 ms in chunks of 1000-2000 (1 thread, ``BENCHMARKS.md``). On CUDA: one call."""


@dataclass(frozen=True)
class MPPIConfig:
    """Hyper-parameters of :class:`MPPI`.

    Args:
        noise_sigma: ``(A,)`` standard deviation of the Gaussian perturbation per action dimension, in that
            dimension's units (index units for an integer dimension under ``"round"``; ignored for integer
            dimensions under ``"categorical"``).
        num_samples: K, sampled action sequences per command.
        horizon: T, steps per sequence.
        lambda_: temperature (in cost units, > 0); smaller concentrates the weights on the best samples.
        discrete_strategy: ``"round"`` or ``"categorical"`` (see :mod:`pushcontrol.discrete`).
        categorical_smoothing: ``"categorical"`` only: step size of the distribution update, in (0, 1].
        categorical_floor: ``"categorical"`` only: share of uniform mass kept over the allowed values, [0, 1).
        neighbour_mix: ``"categorical"`` only: mass each value gives to each neighbour per update, [0, 0.5).
        include_nominal: make sample 0 the unperturbed nominal sequence (so the plan never gets worse than
            the warm start because of unlucky noise).
        init: ``(A,)`` action the nominal starts from and the shift fills in at the end; ``None`` gives the
            middle of the bounds (integer dims rounded down).
        seed: seed of the controller's own ``torch.Generator``.
        device: torch device string, e.g. ``"cpu"`` or ``"cuda"``.
        dtype: ``"float32"`` or ``"float64"``.
    """

    noise_sigma: tuple[float, ...]
    num_samples: int = 1000
    horizon: int = 10
    lambda_: float = 1.0
    discrete_strategy: str = "categorical"
    categorical_smoothing: float = 0.7
    categorical_floor: float = 0.1
    neighbour_mix: float = 0.1
    include_nominal: bool = True
    init: tuple[float, ...] | None = None
    seed: int = 0
    device: str = "cpu"
    dtype: str = "float32"

    def __post_init__(self) -> None:
        sigma = tuple(float(s) for s in np.asarray(self.noise_sigma, dtype=float).reshape(-1))
        object.__setattr__(self, "noise_sigma", sigma)
        if self.init is not None:
            object.__setattr__(self, "init", tuple(float(v) for v in np.asarray(self.init).reshape(-1)))
        checks = [
            (len(sigma) > 0 and all(np.isfinite(sigma)) and min(sigma) >= 0.0,
             f"noise_sigma={sigma} must be finite and >= 0 per dimension"),
            (int(self.num_samples) >= 2, f"num_samples={self.num_samples} must be >= 2"),
            (int(self.horizon) >= 1, f"horizon={self.horizon} must be >= 1"),
            (np.isfinite(self.lambda_) and self.lambda_ > 0.0, f"lambda_={self.lambda_} must be > 0"),
            (self.discrete_strategy in DISCRETE_STRATEGIES,
             f"discrete_strategy={self.discrete_strategy!r} must be one of {DISCRETE_STRATEGIES}"),
            (0.0 < self.categorical_smoothing <= 1.0,
             f"categorical_smoothing={self.categorical_smoothing} must be in (0, 1]"),
            (0.0 <= self.categorical_floor < 1.0, f"categorical_floor={self.categorical_floor} must be in [0, 1)"),
            (0.0 <= self.neighbour_mix < 0.5, f"neighbour_mix={self.neighbour_mix} must be in [0, 0.5)"),
            (self.dtype in _DTYPES, f"dtype={self.dtype!r} must be one of {sorted(_DTYPES)}"),
        ]
        for ok, message in checks:
            if not ok:
                raise ConfigError(f"MPPIConfig: {message}.")
        resolve_device(self.device)

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON dict of every field."""
        data = asdict(self)
        data["noise_sigma"] = list(self.noise_sigma)
        data["init"] = None if self.init is None else list(self.init)
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> MPPIConfig:
        """Inverse of :meth:`to_dict`; unknown keys raise :class:`ConfigError`."""
        check_config_keys(cls, data)
        try:
            return cls(**data)
        except TypeError as exc:
            raise ConfigError(f"MPPIConfig: {exc}.") from exc


class MPPI:
    """Batched MPPI controller.

    Args:
        dynamics: ``(state (K, S), action (K, A)) -> next_state (K, S)``.
        cost: ``(state (K, S), action (K, A), t) -> (K,)`` running cost of the state reached at step ``t``.
        space: action bounds and integer dimensions, ``A = space.dim``.
        config: hyper-parameters; ``len(config.noise_sigma)`` must equal ``A``.
        terminal_cost: optional ``(state (K, S)) -> (K,)`` added for the last predicted state.
        invariant: ``None`` (default): use the batched rollout when ``dynamics`` declares ``invariant = True``
            and has ``displacement``; ``False``: always the sequential rollout; ``True``: require the batched
            one (:class:`ConfigError` if ``dynamics`` does not offer it).

    Example:
        >>> import torch
        >>> from pushcontrol import MPPI, MPPIConfig, ActionSpace
        >>> space = ActionSpace(low=(-1.0,), high=(1.0,))
        >>> ctrl = MPPI(lambda x, u: x + u, lambda x, u, t: (x ** 2).sum(1), space,
        ...             MPPIConfig(noise_sigma=(0.5,), num_samples=64, horizon=5, lambda_=0.1))
        >>> action = ctrl.command(torch.tensor([0.8]))  # (A,) = (1,)
        >>> bool(action[0] < 0)
        True
    """

    def __init__(
        self,
        dynamics: Dynamics,
        cost: RunningCost,
        space: ActionSpace,
        config: MPPIConfig,
        terminal_cost: TerminalCost | None = None,
        *,
        invariant: bool | None = None,
    ) -> None:
        if len(config.noise_sigma) != space.dim:
            raise ConfigError(
                f"MPPIConfig.noise_sigma has {len(config.noise_sigma)} entries but the action space has "
                f"{space.dim} dimensions; give one sigma per dimension."
            )
        if config.init is not None and len(config.init) != space.dim:
            raise ConfigError(f"MPPIConfig.init={config.init} needs {space.dim} entries.")
        self.config = config
        self.space = space
        self.device = torch.device(config.device)
        self.dtype = _DTYPES[config.dtype]
        self._dynamics = dynamics
        self._displacement = _displacement_of(dynamics) if invariant is not False else None
        if invariant and self._displacement is None:
            raise ConfigError(f"MPPI(invariant=True) needs dynamics with invariant = True and a displacement(action) "
                              f"method; {type(dynamics).__name__} has none. Leave invariant unset.")
        self._rollout = self._rollout_invariant if self._displacement is not None else self._rollout_sequential
        self._chunk = _CPU_DISPLACEMENT_ROWS if self.device.type == "cpu" else config.num_samples * config.horizon
        self._cost = cost
        self._terminal: TerminalCost = terminal_cost if terminal_cost is not None else self._zero_cost
        self._K, self._T, self._A = int(config.num_samples), int(config.horizon), space.dim
        self._lambda = float(config.lambda_)
        self._generator = torch.Generator(device=self.device)
        self._generator.manual_seed(int(config.seed))
        as_tensor = lambda v: torch.tensor(v, dtype=self.dtype, device=self.device)  # noqa: E731
        self._low, self._high = as_tensor(space.low), as_tensor(space.high)
        self._init = as_tensor(config.init if config.init is not None else _middle(space))
        self._init = torch.clamp(self._init, self._low, self._high)
        self._n_nominal = 1 if config.include_nominal else 0
        if config.discrete_strategy == "categorical" and space.discrete:
            self._strategy: RoundStrategy | CategoricalStrategy = CategoricalStrategy(
                space, self._K, self._T, config.categorical_smoothing, config.categorical_floor,
                config.neighbour_mix, config.include_nominal, self._generator, self.device, self.dtype,
            )
        else:
            self._strategy = RoundStrategy(space, self.device, self.dtype)
        sigma = np.asarray(config.noise_sigma, dtype=float).copy()
        if not self._strategy.uses_gaussian:
            sigma[list(space.discrete)] = 0.0
        self._sigma = as_tensor(sigma)
        self._nominal = self._init[None].repeat(self._T, 1)  # (T, A), real-valued
        self.last_costs: torch.Tensor | None = None
        """``(K,)`` total costs of the last command's samples."""
        self.last_weights: torch.Tensor | None = None
        """``(K,)`` normalised weights of the last command's samples."""
        self.last_actions: torch.Tensor | None = None
        """``(K, T, A)`` executable action sequences of the last command (what the dynamics saw)."""

    # ------------------------------------------------------------------ public API
    @property
    def invariant_rollout(self) -> bool:
        """Whether :meth:`command` predicts the whole horizon in one batched call (see the module docstring)."""
        return self._displacement is not None

    @property
    def nominal(self) -> torch.Tensor:
        """``(T, A)`` the current plan as executable actions (integer dims are allowed integers)."""
        return self._strategy.nominal(self._nominal)

    def command(self, state: Any) -> torch.Tensor:
        """Plan from ``state`` and return the first action of the updated plan, then shift the plan.

        Args:
            state: ``(S,)`` current state (array-like or tensor, any device).

        Returns:
            ``(A,)`` action on the controller's device; integer dimensions hold allowed integer values.
        """
        with torch.no_grad():
            x0 = torch.as_tensor(state, dtype=self.dtype).to(self.device).reshape(1, -1)
            noise = torch.randn(self._K, self._T, self._A, generator=self._generator, device=self.device,
                                dtype=self.dtype) * self._sigma
            noise[: self._n_nominal] = 0.0
            perturbed = torch.clamp(self._nominal + noise, self._low, self._high)  # (K, T, A)
            actions = self._strategy.sample(perturbed)  # (K, T, A), integer dims exact
            costs = self._rollout(x0, actions)  # (K,)
            weights = torch.softmax(-(costs - costs.min()) / self._lambda, dim=0)
            self._strategy.update(weights)
            step_weights = self._strategy.continuous_weights(weights, self._T)  # (K, T)
            step_weights = step_weights / step_weights.sum(dim=0, keepdim=True)
            # a weighted mean of in-bounds samples, clamped again: float32 weights summing to 1 + eps can put it
            # one ulp past a bound (seen with an action at high = 0.1 on an AMD EPYC machine)
            self._nominal = torch.clamp(torch.einsum("kt,kta->ta", step_weights, perturbed), self._low, self._high)
            action = self._strategy.nominal(self._nominal)[0]
            self.last_costs, self.last_weights, self.last_actions = costs, weights, actions
            self._shift()
        return action

    def reset(self, *, seed: int | None = None) -> None:
        """Forget the plan (back to ``init``); re-seed the generator when ``seed`` is given."""
        self._nominal = self._init[None].repeat(self._T, 1)
        self._strategy.reset()
        if seed is not None:
            self._generator.manual_seed(int(seed))

    def effective_sample_size(self) -> float:
        """``1 / sum(w^2)`` of the last command (1 = one sample took all the weight, K = uniform)."""
        if self.last_weights is None:
            return float("nan")
        return float(1.0 / (self.last_weights**2).sum())

    # ------------------------------------------------------------------ internals
    def _rollout_sequential(self, x0: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        """Total cost ``(K,)`` of the action sequences ``(K, T, A)`` from ``x0`` ``(1, S)``: T dynamics calls."""
        state = x0.expand(self._K, -1)
        states = []
        for t in range(self._T):
            state = self._dynamics(state, actions[:, t])
            states.append(state)
        return self._total_cost(states, actions.transpose(0, 1))

    def _rollout_invariant(self, x0: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        """Total cost ``(K,)`` as :meth:`_rollout_sequential`, with one displacement call for all K x T pushes."""
        # the constructor picks this rollout only when there is a displacement
        displacement = cast(Callable[[torch.Tensor], torch.Tensor], self._displacement)
        by_step = actions.transpose(0, 1)  # (T, K, A) view: row t * K + k is action t of sample k
        flat = by_step.reshape(self._T * self._K, self._A)
        if self._chunk >= len(flat):
            delta = displacement(flat)
        else:
            delta = torch.cat([displacement(part) for part in torch.split(flat, self._chunk)])
        delta = delta.reshape(self._T, self._K, 3)
        states = compose_horizon(x0.expand(self._K, -1), delta.to(self.dtype))  # (T, K, 3)
        return self._total_cost(states, by_step)

    def _total_cost(self, states: Sequence[torch.Tensor] | torch.Tensor, by_step: torch.Tensor) -> torch.Tensor:
        """Running costs of the states ``(T, K, S)`` after each action ``(T, K, A)``, plus the terminal cost of
        the last, ``(K,)``; NaN and infinite totals become a large finite cost."""
        total = torch.zeros(self._K, dtype=self.dtype, device=self.device)
        for t in range(self._T):
            total = total + self._cost(states[t], by_step[t], t)
        total = total + self._terminal(states[-1])
        return torch.nan_to_num(total, nan=_BAD_COST, posinf=_BAD_COST, neginf=_BAD_COST)

    def _shift(self) -> None:
        self._nominal = torch.cat([self._nominal[1:], self._init[None]], dim=0)
        self._strategy.shift()

    def _zero_cost(self, state: torch.Tensor) -> torch.Tensor:
        return torch.zeros(state.shape[0], dtype=self.dtype, device=self.device)


def compose_horizon(start: torch.Tensor, delta: torch.Tensor) -> torch.Tensor:
    """Planar poses along a horizon: ``x_t+1 = compose(x_t, delta_t)`` for all steps at once.

    Args:
        start: ``(K, 3)`` world poses ``[x, y, theta]`` (m, m, rad) before the first step.
        delta: ``(T, K, 3)`` body-frame displacements ``[dx_body, dy_body, dtheta]`` of each step.

    Returns:
        ``(T, K, 3)`` the pose after each step, theta wrapped to ``(-pi, pi]``. Equal, up to float rounding, to
        applying :func:`pushmodels.planar.compose` T times: the heading before step t is ``theta_0`` plus the
        sum of the earlier ``dtheta``, and the positions are cumulative sums of the rotated displacements.
    """
    theta_after = start[:, 2] + torch.cumsum(delta[..., 2], dim=0)  # (T, K), not wrapped
    theta_before = torch.cat([start[None, :, 2], theta_after[:-1]], dim=0)
    cos, sin = torch.cos(theta_before), torch.sin(theta_before)
    x = start[:, 0] + torch.cumsum(cos * delta[..., 0] - sin * delta[..., 1], dim=0)
    y = start[:, 1] + torch.cumsum(sin * delta[..., 0] + cos * delta[..., 1], dim=0)
    return torch.stack([x, y, wrap_angle(theta_after)], dim=-1)


def _displacement_of(dynamics: Any) -> Callable[[torch.Tensor], torch.Tensor] | None:
    """``dynamics.displacement`` when ``dynamics`` declares ``invariant = True``, else ``None``."""
    method = getattr(dynamics, "displacement", None)
    return method if getattr(dynamics, "invariant", False) is True and callable(method) else None


def _middle(space: ActionSpace) -> list[float]:
    """Middle of the bounds, integer dimensions rounded down to an allowed value."""
    middle = [0.5 * (lo + hi) for lo, hi in zip(space.low, space.high)]
    for d in space.discrete:
        offset = int(np.floor(middle[d]) - space.low[d])
        middle[d] = float(nearest_allowed(offset, space.allowed_mask(d), d in space.circular) + space.low[d])
    return middle

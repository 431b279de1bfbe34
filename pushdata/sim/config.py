"""Configuration of the pushing simulator: action bounds and physical / control parameters.

Both classes are frozen dataclasses whose ``to_dict()`` output is plain JSON (it is stored in dataset
attributes) and whose ``from_dict()`` rebuilds them exactly. Values are validated on construction and a bad
value raises :class:`~pushdata.errors.ConfigError` quoting it.

Frames: the world frame has its origin at the Panda's base, ``z`` up, and the table surface at ``z = 0``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from pushdata.config import check_config_keys, check_int, check_range, check_xy
from pushdata.errors import ConfigError
from pushdata.sim.scene import Workspace

__all__ = ["FRICTION_MODELS", "ActionBounds", "SimConfig"]

FRICTION_MODELS = ("uniform_pressure", "bullet")
"""Choices of :attr:`SimConfig.friction_model`."""


@dataclass(frozen=True)
class ActionBounds:
    """Box bounds of the push action ``u = [p, phi, l]``.

    Args:
        max_phi: largest ``|phi|`` (rad), the angle between the push direction and the inward normal.
            At most ``pi / 2`` (a push along the edge); beyond that the pusher would pull.
        max_push_length: largest push length ``l`` (m).
        min_push_length: smallest push length ``l`` (m), ``>= 0``.

    The point index ``p`` ranges over ``0 .. n_p - 1`` (the shape's perimeter table).
    """

    max_phi: float = math.pi / 2
    max_push_length: float = 0.1
    min_push_length: float = 0.0

    def __post_init__(self) -> None:
        owner = "ActionBounds"
        object.__setattr__(self, "max_phi", check_range(owner, "max_phi", self.max_phi, 0.0, math.pi / 2,
                                                         low_open=True))
        object.__setattr__(self, "max_push_length",
                           check_range(owner, "max_push_length", self.max_push_length, 0.0, 0.3, low_open=True))
        object.__setattr__(self, "min_push_length",
                           check_range(owner, "min_push_length", self.min_push_length, 0.0, 0.3))
        if self.min_push_length > self.max_push_length:
            raise ConfigError(
                f"ActionBounds.min_push_length={self.min_push_length!r} exceeds "
                f"max_push_length={self.max_push_length!r}."
            )

    def low(self, n_p: int) -> np.ndarray:
        """Lower bounds ``(3,)`` of ``[p, phi, l]`` for a shape with ``n_p`` perimeter points."""
        del n_p  # the lowest index is 0 whatever the table size
        return np.array([0.0, -self.max_phi, self.min_push_length])

    def high(self, n_p: int) -> np.ndarray:
        """Upper bounds ``(3,)`` of ``[p, phi, l]`` for a shape with ``n_p`` perimeter points."""
        if int(n_p) < 1:
            raise ConfigError(f"n_p={n_p!r} must be a positive number of perimeter points.")
        return np.array([float(int(n_p) - 1), self.max_phi, self.max_push_length])

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON form."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ActionBounds:
        """Inverse of :meth:`to_dict`; raises :class:`ConfigError` on unknown keys or bad values."""
        check_config_keys(cls, data)
        return cls(**data)


@dataclass(frozen=True)
class SimConfig:
    """Physical and control parameters of :class:`pushdata.sim.PushSim`.

    World frame: origin at the Panda's base, ``z`` up, table surface at ``z = 0``.

    Args:
        time_step: physics step (s).
        solver_iterations: constraint-solver iterations per step (PyBullet ``numSolverIterations``, whose
            own default is 50); fewer is faster, more is stiffer.
        gravity: gravitational acceleration (m/s^2), acting along ``-z``.
        push_speed: cruise speed (m/s) of the pusher along the straight push line.
        push_acceleration: acceleration and deceleration (m/s^2) of the trapezoidal speed profile of the
            push. Below ``friction * gravity`` the object decelerates with the pusher instead of sliding on.
        pusher_height: height (m) of the pusher rod's lower end above the table during the push.
        pusher_length: length (m) of the cylindrical rod fixed below the Panda hand; its radius is the
            shape's ``pusher_radius``. It must stick out below the fingers by more than the object's height.
        standoff: distance (m) the rod travels along the push direction before its surface reaches the
            contact point (for ``phi = 0``, the gap between rod and object at the start); see
            :mod:`pushdata.sim`.
        table_friction: lateral friction coefficient of the table. As in PyBullet, coefficients multiply:
            the object-table friction is ``mu = shape.friction * table_friction``.
        friction_model: how object-table friction is simulated. ``"uniform_pressure"`` (default): the
            exact Coulomb force and torque of a uniform pressure over the footprint, applied each step
            (:class:`pushdata.sim.body.SupportFriction`); isotropic, so a push's outcome in the body frame does
            not depend on the object's heading. ``"bullet"``: PyBullet's contact friction, which is
            anisotropic along the world axes (a centred push turns the object 0..2 degrees depending on
            its heading).
        friction_samples: about how many footprint cells the ``"uniform_pressure"`` model integrates over.
        pusher_friction: lateral friction coefficient of the rod (object-rod friction is
            ``shape.friction * pusher_friction``).
        joint_position_gain: PyBullet position-control gain ``kp`` of the arm's joint motors (dimensionless,
            0..1, the fraction of the position error corrected per step).
        joint_velocity_gain: PyBullet velocity gain ``kd`` of the arm's joint motors (0..1).
        ik_tolerance: largest allowed rod-tip position error (m) of an inverse-kinematics solution on the
            push line; larger means "ik_failed".
        ik_waypoint_spacing: distance (m) between push-line points solved by inverse kinematics; the joint
            targets are interpolated linearly between them.
        settle_linear_speed: the object is at rest when its speed (m/s) is below this ...
        settle_angular_speed: ... and its angular speed (rad/s) below this ...
        settle_steps: ... for this many consecutive physics steps.
        settle_max_time: longest wait (s) for the object to come to rest after the pusher lifts off; the
            state is read then even if it still moves slowly.
        max_tilt: tilt (rad; the angle between the object's ``z`` axis and the vertical, i.e. roll and
            pitch together) above which it counts as tipped over.
        workspace_low: ``(x, y)`` lower corner (m) of the box the object's centre must stay in (where the
            Panda comfortably reaches; near its edges the far side of an object can be out of reach, see
            :data:`pushdata.sim.REACH_M`).
        workspace_high: ``(x, y)`` upper corner (m) of that box.
        table_low: ``(x, y)`` lower corner (m) of the table top; the object falls off outside it.
        table_high: ``(x, y)`` upper corner (m) of the table top.
        start_low: ``(x, y)`` lower corner (m) of the region random start positions are drawn from (inside
            the workspace; chosen so that the rod reaches (nearly) every side of the built-in shapes there).
        start_high: ``(x, y)`` upper corner (m) of that region.
        bounds: action bounds.
    """

    time_step: float = 1.0 / 240.0
    solver_iterations: int = 50
    gravity: float = 9.81
    push_speed: float = 0.25
    push_acceleration: float = 2.5
    pusher_height: float = 0.02
    pusher_length: float = 0.1
    standoff: float = 0.01
    table_friction: float = 1.0
    friction_model: str = "uniform_pressure"
    friction_samples: int = 100
    pusher_friction: float = 0.5
    joint_position_gain: float = 0.5
    joint_velocity_gain: float = 1.0
    ik_tolerance: float = 2e-3
    ik_waypoint_spacing: float = 0.01
    settle_linear_speed: float = 2e-3
    settle_angular_speed: float = 2e-2
    settle_steps: int = 3
    settle_max_time: float = 1.0
    max_tilt: float = 0.2
    workspace_low: tuple[float, float] = (0.30, -0.35)
    workspace_high: tuple[float, float] = (0.80, 0.35)
    table_low: tuple[float, float] = (0.10, -0.60)
    table_high: tuple[float, float] = (1.00, 0.60)
    start_low: tuple[float, float] = (0.40, -0.20)
    start_high: tuple[float, float] = (0.65, 0.20)
    bounds: ActionBounds = field(default_factory=ActionBounds)

    def __post_init__(self) -> None:
        owner = "SimConfig"
        ranges: dict[str, tuple[float, float]] = {
            "time_step": (0.0, 0.02),
            "gravity": (0.0, 100.0),
            "push_speed": (0.0, 2.0),
            "push_acceleration": (0.0, 100.0),
            "pusher_height": (0.0, 0.2),
            "pusher_length": (0.0, 0.3),
            "standoff": (0.0, 0.1),
            "table_friction": (0.0, 5.0),
            "pusher_friction": (0.0, 5.0),
            "joint_position_gain": (0.0, 1.0),
            "joint_velocity_gain": (0.0, 1.0),
            "ik_tolerance": (0.0, 0.05),
            "ik_waypoint_spacing": (0.0, 0.1),
            "settle_linear_speed": (0.0, 1.0),
            "settle_angular_speed": (0.0, 10.0),
            "settle_max_time": (0.0, 30.0),
            "max_tilt": (0.0, math.pi / 2),
        }
        strictly_positive = {"time_step", "push_speed", "push_acceleration", "pusher_length",
                             "joint_position_gain", "ik_tolerance", "ik_waypoint_spacing",
                             "settle_linear_speed", "settle_angular_speed", "max_tilt"}
        for name, (low, high) in ranges.items():
            value = check_range(owner, name, getattr(self, name), low, high, low_open=name in strictly_positive)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "solver_iterations",
                           check_int(owner, "solver_iterations", self.solver_iterations, 1, 1000))
        object.__setattr__(self, "settle_steps", check_int(owner, "settle_steps", self.settle_steps, 1, 1000))
        object.__setattr__(self, "friction_samples",
                           check_int(owner, "friction_samples", self.friction_samples, 4, 10000))
        if self.friction_model not in FRICTION_MODELS:
            raise ConfigError(f"SimConfig.friction_model={self.friction_model!r} is not one of {FRICTION_MODELS}.")
        for name in ("workspace_low", "workspace_high", "table_low", "table_high", "start_low", "start_high"):
            object.__setattr__(self, name, check_xy(owner, name, getattr(self, name)))
        for low_name, high_name in (("workspace_low", "workspace_high"), ("table_low", "table_high"),
                                    ("start_low", "start_high")):
            low, high = getattr(self, low_name), getattr(self, high_name)
            if not (low[0] < high[0] and low[1] < high[1]):
                raise ConfigError(f"SimConfig.{low_name}={low!r} must be below {high_name}={high!r} in x and y.")
        for inner, outer in (("start", "workspace"), ("workspace", "table")):
            in_low, in_high = getattr(self, f"{inner}_low"), getattr(self, f"{inner}_high")
            out_low, out_high = getattr(self, f"{outer}_low"), getattr(self, f"{outer}_high")
            if not (all(a >= b for a, b in zip(in_low, out_low)) and all(a <= b for a, b in zip(in_high, out_high))):
                raise ConfigError(
                    f"SimConfig: the {inner} box {in_low!r}..{in_high!r} must lie inside the {outer} box "
                    f"{out_low!r}..{out_high!r}."
                )
        if not isinstance(self.bounds, ActionBounds):
            raise ConfigError(f"SimConfig.bounds must be an ActionBounds, got {type(self.bounds).__name__}.")

    @property
    def workspace(self) -> Workspace:
        """The :class:`~pushdata.sim.scene.Workspace` ``workspace_low .. workspace_high``."""
        return Workspace(self.workspace_low, self.workspace_high)

    @property
    def table(self) -> Workspace:
        """The table top ``table_low .. table_high`` as a :class:`~pushdata.sim.scene.Workspace`."""
        return Workspace(self.table_low, self.table_high)

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON form (tuples become lists, ``bounds`` a nested dict)."""
        data = asdict(self)
        for key, value in data.items():
            if isinstance(value, tuple):
                data[key] = list(value)
        data["bounds"] = self.bounds.to_dict()
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SimConfig:
        """Inverse of :meth:`to_dict`; raises :class:`ConfigError` on unknown keys or bad values."""
        check_config_keys(cls, data)
        kwargs = dict(data)
        if "bounds" in kwargs and not isinstance(kwargs["bounds"], ActionBounds):
            kwargs["bounds"] = ActionBounds.from_dict(kwargs["bounds"])
        try:
            return cls(**kwargs)
        except TypeError as exc:
            raise ConfigError(f"bad SimConfig description: {exc}.") from exc

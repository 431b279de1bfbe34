"""The PyBullet pushing simulator: a Franka Panda with a pusher rod pushes a planar rigid body on a table.

World frame: origin at the Panda's base, ``z`` up, table surface at ``z = 0``. State ``x = [x, y, theta]``
of the object's body frame (origin at the polygon centroid) in the world frame, ``theta`` wrapped to
``(-pi, pi]``. Action ``u = [p, phi, l]`` (see :mod:`pushdata.sim.actions`).

How a push ``u`` is executed (:meth:`PushSim.push`):

1. The paper's push line ``x_start -> x_end`` (eq. (1)-(2), :func:`~pushdata.sim.actions.push_path_world`) is
   computed from the current state. With ``n`` the outward normal at ``x_start`` and ``d`` the unit push
   direction (world frame), the **rod centre** moves on the parallel line ``c(s) = x_start + r n + s d``
   (``r`` the rod radius): at ``s = 0`` the rod's surface touches the contact point ``x_start``, tangent to
   the edge there, and the rod's material point that touched ``x_start`` ends at ``x_end``.
2. **Meaning of ``l``**: the rod travels ``s`` from ``-standoff`` to ``l``: it starts ``standoff`` metres
   before touching the contact point (so it never starts inside the object) and then moves ``l`` metres
   past it. A centred push along the inward normal (``phi = 0``) therefore moves the object by about
   ``l``; ``l = 0`` only brings the rod to the surface.
3. Free-space moves touch nothing and are kinematic: the arm is placed (``resetJointState``) at the
   inverse-kinematics solution of the stand-off point, rod tip ``pusher_height`` above the table, rod
   vertical. If the rod there overlaps the object, the push fails with ``approach_collision``; if any
   point of the line cannot be reached within ``ik_tolerance``, with ``ik_failed`` (both before anything
   moves: the state is unchanged).
4. The push itself is real dynamics: the arm's joints follow, under position control with the joint
   effort limits of the URDF, a straight Cartesian line at a trapezoidal speed profile (``push_speed``,
   ``push_acceleration``); the joint targets interpolate IK solutions every ``ik_waypoint_spacing``.
5. The rod lifts off (kinematically back to the home pose) and the simulation runs until the object is
   at rest (speed below ``settle_linear_speed`` and ``settle_angular_speed`` for ``settle_steps``
   steps, at most ``settle_max_time``); then the new state is read. An object whose centre left the table
   fails with ``off_table``, one tilted by more than ``max_tilt`` with ``tipped``, one outside the
   workspace box with ``out_of_workspace``; after these the simulator must be ``reset`` or ``set_state``.

**Obstacles** (:meth:`PushSim.add_obstacle`, :mod:`pushdata.sim.obstacles`) are static boxes standing on the
table: the object collides with them physically (a push into a box stops the object at the box, or turns it
along it). The rod must not touch them: a push whose rod path (stand-off point to end, widened by the rod
radius) meets an obstacle taller than the rod's lower end is refused *before anything moves* with the failure
``obstacle_collision`` (the state is unchanged, like ``approach_collision``). Obstacles stay through
:meth:`~PushSim.reset` and :meth:`~PushSim.set_state` until :meth:`~PushSim.clear_obstacles`; the object may
not be placed overlapping one (``ConfigError``), and adding a box over the object's current pose makes the
next push fail with ``obstacle_collision`` until the object is placed anew.

Object-table friction is, by default, the exact Coulomb friction of a uniform pressure over the footprint
(:class:`~pushdata.sim.body.SupportFriction`), because PyBullet's own friction depends on the object's heading
(``SimConfig.friction_model``). The vertical rod's tip reaches the push height between about
:data:`REACH_M` metres from the robot's base axis.

Every push starts with empty contact caches and the object placed flat and at rest at ``[x, y, theta]``,
so its outcome depends only on the state and the action (bit for bit, no wall clock), never on earlier
pushes or on other simulators in the process.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from types import TracebackType
from typing import Any

import numpy as np
from shapely.geometry import Polygon

from pushdata.errors import ConfigError, SimulationError
from pushdata.format.schema import FAILURE_REASONS
from pushdata.planar import body_to_world, wrap_angle, yaw_from_quaternion
from pushdata.shapes.shape import Shape
from pushdata.sim.actions import (
    approach_is_clear,
    push_path_world,
    rod_contact_centre_world,
    rod_line_world,
    validate_action,
)
from pushdata.sim.body import SupportFriction, create_object_body, create_table
from pushdata.sim.config import SimConfig
from pushdata.sim.obstacles import BoxObstacle, create_obstacle_body, max_obstacle_height
from pushdata.sim.panda import FINGER_CLEARANCE_M, FINGERTIP_IN_HAND, ROD_TOP_IN_HAND, PandaArm, TrapezoidProfile
from pushdata.sim.scene import Box

__all__ = ["FAILURE_REASONS", "REACH_M", "PushResult", "SimStats", "PushSim"]

"""Values of :attr:`SimulationError.reason` raised by :meth:`PushSim.push`."""

REACH_M = (0.27, 0.80)
"""Approximate horizontal distances (m) from the Panda's base axis between which the vertical rod's tip
reaches the push height (measured with the default rod; outside, pushes fail with ``ik_failed``)."""

_PARKING_HEIGHT = 5.0  # m above the table where the object waits while contact caches are emptied
_OVERLAP_TOLERANCE = 1e-3  # m an object may overlap an obstacle when placed (a pose measured pressed against it)
_RANDOM_START_TRIES = 1000  # random start poses drawn before giving up on one clear of the obstacles


@dataclass(frozen=True)
class PushResult:
    """One executed push.

    Attributes:
        state_before: ``[x, y, theta]`` before the push (m, m, rad; world frame).
        action: ``[p, phi, l]`` as executed (``p`` an integer value).
        state_after: ``[x, y, theta]`` after the object came to rest.
        push_start_world: the paper's ``x_start`` (eq. (1)), the contact point (m, ``(2,)``).
        push_end_world: the paper's ``x_end`` (eq. (2)) (m, ``(2,)``).
        sim_steps: physics steps simulated (push and settle).
        sim_seconds: simulated time (s), ``sim_steps * time_step``.
    """

    state_before: np.ndarray
    action: np.ndarray
    state_after: np.ndarray
    push_start_world: np.ndarray
    push_end_world: np.ndarray
    sim_steps: int
    sim_seconds: float


@dataclass
class SimStats:
    """Counters of a :class:`PushSim` (wall times in seconds, from ``time.perf_counter``).

    Attributes:
        pushes: successful pushes. failures: pushes that raised :class:`SimulationError`.
        sim_steps: physics steps. step_seconds: wall time inside ``stepSimulation``.
        push_seconds: wall time inside :meth:`PushSim.push` (includes ``step_seconds``).
    """

    pushes: int = 0
    failures: int = 0
    sim_steps: int = 0
    step_seconds: float = 0.0
    push_seconds: float = 0.0

    @property
    def step_share(self) -> float:
        """Fraction of the push wall time spent stepping the physics."""
        return self.step_seconds / self.push_seconds if self.push_seconds > 0 else 0.0


class PushSim:
    """A Panda pushing one planar shape in its own PyBullet client (see the module docstring).

    Args:
        shape: the pushed object.
        config: physics, control and workspace parameters.
        gui: open the PyBullet GUI (one per process) instead of the headless ``DIRECT`` mode.

    Attributes:
        shape, config, action_bounds (``config.bounds``), stats (:class:`SimStats`).

    Gymnasium-style use::

        with PushSim(get_shape("U")) as sim:
            state, info = sim.reset(seed=0)
            state, reward, terminated, truncated, info = sim.step([10, 0.0, 0.05])
    """

    def __init__(self, shape: Shape, config: SimConfig | None = None, *, gui: bool = False) -> None:
        import pybullet as p

        self.shape = shape
        self.config = config if config is not None else SimConfig()
        self.action_bounds = self.config.bounds
        self.stats = SimStats()
        cfg = self.config
        _check_rod_fits(shape, cfg)
        self._p = p
        self._client = p.connect(p.GUI if gui else p.DIRECT)
        if self._client < 0:
            raise ConfigError("could not start a PyBullet client (only one GUI per process; is there a display?).")
        self._closed = False
        c = self._client
        p.setGravity(0.0, 0.0, -cfg.gravity, physicsClientId=c)
        p.setPhysicsEngineParameter(fixedTimeStep=cfg.time_step, numSolverIterations=cfg.solver_iterations,
                                    numSubSteps=0, deterministicOverlappingPairs=1, physicsClientId=c)
        if gui:
            p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, physicsClientId=c)
            p.resetDebugVisualizerCamera(1.1, 50.0, -45.0, [0.55, 0.0, 0.0], physicsClientId=c)
        own_friction = cfg.friction_model == "uniform_pressure"
        self._table = create_table(c, 0.0 if own_friction else cfg.table_friction, cfg.table_low, cfg.table_high,
                                   visual=gui)
        self._arm = PandaArm(c, shape.pusher_radius, cfg.pusher_length, cfg.pusher_friction)
        self._object = create_object_body(shape, c, visual=gui)
        self._friction = (SupportFriction(shape, c, self._object, mu=shape.friction * cfg.table_friction,
                                          gravity=cfg.gravity, time_step=cfg.time_step,
                                          n_samples=cfg.friction_samples) if own_friction else None)
        self._obstacles: list[BoxObstacle] = []
        self._rng = np.random.default_rng(0)  # reset(seed=...) reseeds; without it runs still repeat
        self._state = np.array([*np.add(cfg.start_low, cfg.start_high) / 2.0, 0.0])
        self._failure: str | None = None
        self._on_step: Callable[[], None] | None = None  # the hook of the push under way, if any
        self._place(self._state)

    @property
    def client_id(self) -> int:
        """The PyBullet client id of this simulator (for inspection, e.g. ``p.getContactPoints``)."""
        return self._client

    @property
    def object_id(self) -> int:
        """The PyBullet body id of the pushed object."""
        return self._object

    @property
    def arm_id(self) -> int:
        """The PyBullet body id of the Panda (with its rod)."""
        return self._arm.body

    # ------------------------------------------------------------------ episode API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode: place the object and send the arm home.

        Args:
            seed: seeds the generator of random start poses (``None`` continues the current one).
            options: ``{"state": [x, y, theta]}`` places the object exactly there instead of drawing a
                pose uniformly from the start box (``config.start_low .. start_high``, any ``theta``).

        Returns:
            ``(state, info)``: the start state ``(3,)`` and ``{"seed": seed}``.
        """
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        options = dict(options or {})
        unknown = sorted(set(options) - {"state"})
        if unknown:
            raise ConfigError(f"unknown reset options {unknown}; the only option is 'state': [x, y, theta].")
        if "state" in options:
            state = self._checked_state(options["state"])
        else:
            for _ in range(_RANDOM_START_TRIES):
                xy = self._rng.uniform(self.config.start_low, self.config.start_high)
                state = np.array([xy[0], xy[1], wrap_angle(self._rng.uniform(-math.pi, math.pi))])
                if self._overlapped_obstacle(state) is None:
                    break
            else:
                raise ConfigError(f"no random start pose in {self.config.start_low}..{self.config.start_high} "
                                  f"clears the {len(self._obstacles)} obstacles; remove some or pass a state.")
        self.set_state(state)
        return self.get_state(), {"seed": seed}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Gymnasium-style push: ``(state, reward, terminated, truncated, info)``.

        The reward is always ``0.0`` and ``truncated`` ``False``. On a :class:`SimulationError`,
        ``terminated`` is ``True`` and ``info`` holds ``"failure"`` (the reason) and ``"message"``; else
        ``info["result"]`` is the :class:`PushResult`. An invalid action raises :class:`ActionError`.
        """
        try:
            result = self.push(action)
        except SimulationError as exc:
            return self.get_state(), 0.0, True, False, {"failure": exc.reason, "message": str(exc)}
        return result.state_after.copy(), 0.0, False, False, {"result": result}

    def get_state(self) -> np.ndarray:
        """The current state ``[x, y, theta]`` (m, m, rad; a copy)."""
        return self._state.copy()

    def set_state(self, state: Any) -> None:
        """Place the object flat and at rest at ``[x, y, theta]`` and send the arm home.

        Raises:
            ConfigError: the state is malformed, outside the workspace, or overlaps an obstacle (by more
                than 1 mm).
        """
        checked = self._checked_state(state)
        hit = self._overlapped_obstacle(checked)
        if hit is not None:
            raise ConfigError(f"state {checked.tolist()!r} puts the object inside obstacle {hit} "
                              f"{self._obstacles[hit].to_dict()}; place it elsewhere or clear_obstacles().")
        self._state = checked
        self._failure = None
        self._forget_contacts()
        self._place(self._state)

    # ------------------------------------------------------------------ obstacles
    @property
    def obstacles(self) -> tuple[BoxObstacle, ...]:
        """The static boxes on the table, in the order they were added."""
        return tuple(self._obstacles)

    def add_obstacle(self, centre_xy: Any, size_xy: Any, yaw: float = 0.0, height: float = 0.05) -> BoxObstacle:
        """Put a static box on the table: ``add_box(Box(centre_xy, size_xy, yaw), height)``.

        Args:
            centre_xy: ``(x, y)`` of the box centre, world frame (m).
            size_xy: ``(sx, sy)`` side lengths along the box's own axes (m), each in ``(0, 1]``.
            yaw: rotation of the box about ``z`` (rad).
            height: box height (m), see :meth:`add_box`.

        Raises:
            ConfigError: bad values (the message names the argument).
        """
        try:
            box = Box(centre_xy, size_xy, yaw)
        except ConfigError as exc:
            raise ConfigError(f"add_obstacle(centre_xy={centre_xy!r}, size_xy={size_xy!r}, yaw={yaw!r}): {exc}") \
                from exc
        return self.add_box(box, height)

    def add_box(self, box: Box, height: float = 0.05) -> BoxObstacle:
        """Put ``box`` on the table as a static obstacle (see the module docstring for how pushes treat it).

        Args:
            box: the footprint (:class:`~pushdata.sim.scene.Box`).
            height: box height (m); at most the fingertips' height during a push minus 5 mm (about 0.10 m
                with the default rod).

        Returns:
            The :class:`~pushdata.sim.obstacles.BoxObstacle` with its PyBullet ``body_id``.

        Raises:
            ConfigError: a bad height (see :meth:`BoxObstacle.checked`).
        """
        protrusion = ROD_TOP_IN_HAND + self.config.pusher_length - FINGERTIP_IN_HAND
        record = BoxObstacle.checked(box, height, max_obstacle_height(self.config.pusher_height, protrusion))
        obstacle = BoxObstacle(record.box, record.height, create_obstacle_body(self._client, record))
        self._obstacles.append(obstacle)
        if self._overlapped_obstacle(self._state) is not None:
            self._failure = "obstacle_collision"  # the object sits inside the new box: it must be placed anew
        return obstacle

    def clear_obstacles(self) -> None:
        """Remove every obstacle from the simulator."""
        for obstacle in self._obstacles:
            self._p.removeBody(obstacle.body_id, physicsClientId=self._client)
        self._obstacles = []
        if self._failure == "obstacle_collision":
            self._failure = None

    def _overlapped_obstacle(self, state: np.ndarray) -> int | None:
        """Index of the first obstacle the footprint at ``state`` overlaps by more than the tolerance."""
        if not self._obstacles:
            return None
        core = Polygon(body_to_world(self.shape.polygon_body, state)).buffer(-_OVERLAP_TOLERANCE)
        for i, obstacle in enumerate(self._obstacles):
            if core.intersects(obstacle.box.footprint()):
                return i
        return None

    def _check_rod_path(self, rod_start: np.ndarray, rod_end: np.ndarray) -> None:
        radius = float(self.shape.pusher_radius)
        for i, obstacle in enumerate(self._obstacles):
            if obstacle.height > self.config.pusher_height and obstacle.box.blocks_segment(rod_start, rod_end, radius):
                raise SimulationError(
                    "obstacle_collision",
                    f"the rod's path {np.round(rod_start, 4).tolist()} -> {np.round(rod_end, 4).tolist()} hits "
                    f"obstacle {i} {obstacle.to_dict()}; choose another p, phi or a shorter l.",
                )

    def observe_cloud(self, state: Any) -> np.ndarray:
        """The shape's body-frame cloud moved to ``state``: world-frame points ``(N, 2)`` (m)."""
        return body_to_world(self.shape.cloud_body, np.asarray(state, dtype=float))

    # ------------------------------------------------------------------ the push
    def push(self, action: Any, *, on_step: Callable[[], None] | None = None) -> PushResult:
        """Execute ``action = [p, phi, l]`` from the current state (see the module docstring).

        Args:
            action: ``[p, phi, l]``.
            on_step: called after every physics step of the push (the rod driving, then the object settling),
                e.g. to note poses and film the push (``pushcontrol.render``). It must only read the
                simulation; a refused push calls it never.

        Returns:
            The :class:`PushResult`; the simulator's state becomes ``result.state_after``.

        Raises:
            ActionError: the action is malformed or outside ``action_bounds``.
            SimulationError: with ``reason`` in :data:`FAILURE_REASONS`. ``ik_failed``,
                ``approach_collision`` and ``obstacle_collision`` (the rod's path meets an obstacle) leave the
                state unchanged; after the others call :meth:`reset` or :meth:`set_state`.
        """
        wall_start = time.perf_counter()
        self._on_step = on_step
        try:
            result = self._push(action)
        except SimulationError:
            self.stats.failures += 1
            raise
        finally:
            self._on_step = None
            self.stats.push_seconds += time.perf_counter() - wall_start
        self.stats.pushes += 1
        return result

    def _push(self, action: Any) -> PushResult:
        p_index, phi, length = validate_action(self.shape, action, self.action_bounds)
        if self._failure is not None:
            why = ("an obstacle was added over the object" if self._failure == "obstacle_collision"
                   else f"the last push failed ({self._failure})")
            raise SimulationError(self._failure, f"{why}; call reset() or set_state() first.")
        cfg = self.config
        state_before = self._state.copy()
        executed = np.array([float(p_index), phi, length])
        start_world, end_world, _ = push_path_world(self.shape, state_before, executed)
        line_origin, direction = rod_contact_centre_world(self.shape, state_before, executed)
        rod_start, rod_end = rod_line_world(self.shape, state_before, executed, cfg.standoff)
        s_values = np.linspace(-cfg.standoff, length, max(2, math.ceil((length + cfg.standoff)
                                                                     / cfg.ik_waypoint_spacing) + 1))
        if not approach_is_clear(self.shape, state_before, executed, cfg.standoff):
            raise SimulationError(
                "approach_collision",
                f"the rod at its stand-off point {np.round(rod_start, 4).tolist()} overlaps the object; "
                "choose another p or a smaller |phi|.",
            )
        self._check_rod_path(rod_start, rod_end)
        q_waypoints = self._solve_line(line_origin, direction, s_values)
        self._forget_contacts()
        self._place(state_before, q_waypoints[0])
        self._check_rod_clear()
        steps = self._drive(q_waypoints, s_values)
        self._arm.set_joints(self._arm.home)  # lift off (kinematic: nothing is touched on the way)
        steps += self._settle()
        state_after = self._read_state()
        self._state = state_after
        return PushResult(state_before, executed, state_after.copy(), start_world, end_world, steps,
                          steps * cfg.time_step)

    def _solve_line(self, origin: np.ndarray, direction: np.ndarray, s_values: np.ndarray) -> np.ndarray:
        cfg = self.config
        xy = origin + s_values[:, None] * direction
        targets = np.column_stack([xy, np.full(len(xy), cfg.pusher_height)])
        q_waypoints, errors = self._arm.solve_path(targets, cfg.ik_tolerance)
        if len(errors) < len(targets) or errors[-1] > cfg.ik_tolerance:
            self._arm.set_joints(self._arm.home)
            bad = targets[len(errors) - 1]
            raise SimulationError(
                "ik_failed",
                f"the arm cannot put the rod tip at {np.round(bad, 4).tolist()}, {math.hypot(bad[0], bad[1]):.3f} m "
                f"from the base axis (error {errors[-1]:.4f} m > ik_tolerance {cfg.ik_tolerance} m); the rod "
                f"reaches about {REACH_M[0]}..{REACH_M[1]} m from the base.",
            )
        return q_waypoints

    def _check_rod_clear(self) -> None:
        points = self._p.getClosestPoints(self._arm.body, self._object, 0.0, physicsClientId=self._client)
        depth = min((pt[8] for pt in points), default=0.0)
        if depth < -1e-4:
            self._place(self._state)
            raise SimulationError(
                "approach_collision",
                f"the arm at the stand-off pose penetrates the object by {-depth:.4f} m.",
            )

    def _drive(self, q_waypoints: np.ndarray, s_values: np.ndarray) -> int:
        """Follow the push line with a trapezoidal speed profile under joint position control."""
        cfg = self.config
        profile = TrapezoidProfile(float(s_values[-1] - s_values[0]), cfg.push_speed, cfg.push_acceleration)
        return self._arm.follow_path(q_waypoints, s_values - s_values[0], profile, time_step=cfg.time_step,
                                     kp=cfg.joint_position_gain, kd=cfg.joint_velocity_gain, step=self._step)

    def _settle(self) -> int:
        cfg, p, c = self.config, self._p, self._client
        calm = 0
        max_steps = math.ceil(cfg.settle_max_time / cfg.time_step)
        for k in range(1, max_steps + 1):
            self._step()
            linear, angular = p.getBaseVelocity(self._object, physicsClientId=c)
            if math.hypot(*linear) < cfg.settle_linear_speed and math.hypot(*angular) < cfg.settle_angular_speed:
                calm += 1
                if calm >= cfg.settle_steps:
                    return k
            else:
                calm = 0
        return max_steps

    def _step(self) -> None:
        if self._friction is not None:
            self._friction.apply()
        started = time.perf_counter()
        self._p.stepSimulation(physicsClientId=self._client)
        self.stats.step_seconds += time.perf_counter() - started
        self.stats.sim_steps += 1
        if self._on_step is not None:
            self._on_step()

    # ------------------------------------------------------------------ helpers
    def _read_state(self) -> np.ndarray:
        cfg = self.config
        position, orientation = self._p.getBasePositionAndOrientation(self._object, physicsClientId=self._client)
        state = np.array([position[0], position[1], wrap_angle(yaw_from_quaternion(orientation))])
        up_z = self._p.getMatrixFromQuaternion(orientation)[8]  # z component of the body's z axis
        tilt = math.acos(min(1.0, max(-1.0, up_z)))
        where = np.round(state, 4).tolist()
        failure = None
        if not (cfg.table.contains(state[:2]) and position[2] > -self.shape.thickness):
            failure = ("off_table", f"the object left the table: state {where}, z={position[2]:.3f} m.")
        elif tilt > cfg.max_tilt:
            failure = ("tipped", f"the object tipped over: tilt {tilt:.3f} rad > max_tilt {cfg.max_tilt} rad.")
        elif not cfg.workspace.contains(state[:2]):
            failure = ("out_of_workspace", f"the object left the workspace {cfg.workspace_low}..{cfg.workspace_high}: "
                       f"state {where}.")
        if failure is not None:
            self._state = state
            self._failure = failure[0]
            raise SimulationError(*failure)
        return state

    def _checked_state(self, state: Any) -> np.ndarray:
        try:
            values = np.asarray(state, dtype=float).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"state {state!r} must be three numbers [x, y, theta] ({exc}).") from exc
        if values.shape != (3,) or not np.isfinite(values).all():
            raise ConfigError(f"state must be three finite numbers [x, y, theta], got {state!r}.")
        if not self.config.workspace.contains(values[:2]):
            raise ConfigError(
                f"state {values.tolist()!r} is outside the workspace {self.config.workspace_low}.."
                f"{self.config.workspace_high} (m); place the object inside it."
            )
        return np.array([values[0], values[1], wrap_angle(values[2])])

    def _forget_contacts(self) -> None:
        """Empty every contact cache (warm-start impulses included), so no push depends on earlier ones.

        The object is lifted far above the table and the arm sent home; one collision-detection pass then
        drops all cached contact points, as every pair is farther apart than the contact threshold.
        """
        p, c = self._p, self._client
        p.resetBasePositionAndOrientation(self._object, [0.0, 0.0, _PARKING_HEIGHT], [0.0, 0.0, 0.0, 1.0],
                                          physicsClientId=c)
        self._arm.set_joints(self._arm.home)
        p.performCollisionDetection(physicsClientId=c)

    def _place(self, state: np.ndarray, arm_joints: np.ndarray | None = None) -> None:
        p, c = self._p, self._client
        quaternion = p.getQuaternionFromEuler([0.0, 0.0, float(state[2])])
        p.resetBasePositionAndOrientation(self._object, [float(state[0]), float(state[1]),
                                                         self.shape.thickness / 2.0], quaternion, physicsClientId=c)
        p.resetBaseVelocity(self._object, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], physicsClientId=c)
        self._arm.set_joints(self._arm.home if arm_joints is None else arm_joints)

    # ------------------------------------------------------------------ lifetime
    def close(self) -> None:
        """Disconnect the PyBullet client (idempotent)."""
        if not getattr(self, "_closed", True):
            self._closed = True
            try:
                self._p.disconnect(physicsClientId=self._client)
            except Exception:  # the client may already be gone at interpreter shutdown
                pass

    def __enter__(self) -> PushSim:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    def __del__(self) -> None:
        self.close()


def _check_rod_fits(shape: Shape, cfg: SimConfig) -> None:
    """The rod must reach below the object's top while the fingers stay above it."""
    protrusion = ROD_TOP_IN_HAND + cfg.pusher_length - FINGERTIP_IN_HAND
    if cfg.pusher_height + protrusion < shape.thickness + FINGER_CLEARANCE_M:
        needed = shape.thickness + FINGER_CLEARANCE_M - cfg.pusher_height - ROD_TOP_IN_HAND + FINGERTIP_IN_HAND
        raise ConfigError(
            f"shape {shape.name!r} is {shape.thickness} m thick but the rod sticks out only {protrusion:.3f} m "
            f"below the fingers at pusher_height={cfg.pusher_height}; use SimConfig.pusher_length >= {needed:.3f}."
        )
    if cfg.pusher_height >= shape.thickness:
        raise ConfigError(
            f"SimConfig.pusher_height={cfg.pusher_height} m is not below the top of shape {shape.name!r} "
            f"({shape.thickness} m thick): the rod would pass over it; lower pusher_height."
        )


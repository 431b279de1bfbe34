"""The pushing simulator as a Gymnasium environment: :class:`PushEnv`, registered as ``pushctl/Push-v0``.

``import pushdata`` registers the id (cheaply: only an entry-point string, nothing of PyBullet loads), so::

    import gymnasium, pushdata
    env = gymnasium.make("pushctl/Push-v0", shape="L", task="forward")   # TimeLimit at the task's max_steps
    observation, info = env.reset(seed=0)
    observation, reward, terminated, truncated, info = env.step(env.action_space.sample())

The class docstring of :class:`PushEnv` is the specification.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, cast

import gymnasium
import numpy as np
from gymnasium import spaces

from pushdata.errors import ActionError, ConfigError, SimulationError, TaskError
from pushdata.planar import body_to_world, mean_point_distance
from pushdata.shapes.shape import Shape, get_shape
from pushdata.sim.config import SimConfig
from pushdata.sim.simulator import PushSim
from pushdata.tasks import Task, get_task

__all__ = ["PushEnv", "make_push_env", "REFUSALS", "LOSSES", "OUTCOMES"]

REFUSALS = ("unreachable", "ik_failed", "approach_collision", "obstacle_collision")
"""Outcomes of a step that moved nothing: the state stays and the episode goes on."""
LOSSES = ("off_table", "out_of_workspace", "tipped")
"""Outcomes of a step that lost the object: the episode terminates."""
OUTCOMES = ("start", "pushed", "success", *REFUSALS, *LOSSES)
"""Values of ``info["outcome"]``."""
_START_TRIES = 100  # noisy start poses drawn before giving up on one clear of the obstacles
_IMAGE_WIDTH, _IMAGE_HEIGHT = 480, 360  # px, the camera of pushcontrol.render.CameraConfig's defaults
_OBJECT_RGBA = (0.15, 0.35, 0.85, 1.0)
_CAMERA_EYE, _CAMERA_TARGET, _CAMERA_FOV = [0.55, -0.95, 0.85], [0.55, 0.02, 0.0], 48.0  # m, m, degrees


class PushEnv(gymnasium.Env[np.ndarray, dict[str, Any]]):
    """## Description

    A Franka Panda with a 10 mm rod pushes a planar rigid body (U, L, block-M, or any
    :class:`~pushdata.shapes.Shape`) on a table in PyBullet (:class:`~pushdata.sim.PushSim`), from a task's
    start pose towards its goal pose, around the task's box obstacles (:class:`~pushdata.tasks.Task`). One
    step is one whole push ``u = [p, phi, l]``: the rod approaches perimeter point ``p``, pushes at angle
    ``phi`` from the inward normal for ``l`` metres, lifts off, and the object comes to rest.

    ## Action Space

    ``Dict({"p": Discrete(n_p), "push": Box([-max_phi, min_l], [max_phi, max_l], float64)})``, with ``n_p``
    the shape's perimeter points and the bounds of ``SimConfig.bounds`` (``|phi| <= pi/2`` rad,
    ``0 <= l <= 0.1`` m by default). Why a ``Dict``: ``p`` indexes a look-up table, so it is categorical
    (neighbouring indices lie on different edges at a corner; averaging them means nothing), while ``phi``
    and ``l`` are continuous; named keys read better than a ``Tuple``'s positions. ``float64`` so that a
    sampled action is exactly the action executed. Points inside concavities narrower than the rod are
    unreachable: ``info["action_mask"]`` (``int8``, 1 = reachable) marks the others, for masked policies.
    ``step`` also takes the flat form ``[p, phi, l]`` (what MPPI plans); anything that is neither raises
    :class:`~pushdata.errors.ActionError`, as does a value outside the bounds.

    ## Observation Space

    ``Box(float64)`` of shape ``(6,)``: the pose ``[x, y, theta]`` and the goal ``[x_g, y_g, theta_g]``
    (world frame: m, m, rad, ``theta`` in ``(-pi, pi]``); with ``observe_cloud=True`` also the shape's ``N``
    cloud points at the pose, world frame, flattened ``[x_0, y_0, x_1, ...]``, shape ``(6 + 2 N,)``. Positions
    are bounded by the table top (cloud points by the table grown by the shape's radius) and clipped to it
    (only a lost object, whose episode has ended, ever lies beyond); ``info["state"]`` is never clipped.

    ## Rewards

    ``-d``, with ``d`` the task's goal distance after the step: the mean distance (m) between the shape's
    cloud points at the pose and at the goal (the paper's success metric). A refused push also costs
    ``refusal_penalty`` (0.1 by default). Losing the object costs ``d`` for every step left in the task's
    budget as well (``d * (max_steps - steps + 1)``), so ending an episode that way never pays.

    ## Starting State

    The task's start pose (exactly, by default; with ``start_noise=(position_std, angle_std)`` perturbed by
    Gaussian noise from the environment's ``np_random``, redrawn until the shape clears the obstacles),
    or ``options={"state": [x, y, theta]}``. ``reset`` puts the task's boxes into the simulator
    (``physical_obstacles``, ``obstacle_height`` m tall; otherwise none: the boxes are then only the task's).

    ## Episode End

    - ``terminated``: success, ``d <= task.tolerance`` and, if the task sets them, its position and angle
      tolerances (:meth:`Task.reached <pushdata.tasks.Task.reached>`; ``info["is_success"]``), or a lost object
      (``info["outcome"]`` in :data:`LOSSES`: off the table, out of the workspace, tipped over).
    - ``truncated``: by ``gymnasium.wrappers.TimeLimit`` at the task's ``max_steps`` pushes, which
      ``gymnasium.make("pushctl/Push-v0", ...)`` applies (:func:`make_push_env`).

    Refusals never end an episode: an unreachable ``p`` (outcome ``"unreachable"``), or a push the simulator
    refuses before moving anything (``"ik_failed"``, ``"approach_collision"``, ``"obstacle_collision"``: the
    rod would hit a box) leave the state as it was, with ``info["refused"]`` naming the reason.

    ## Info

    Plain, comparable values only, fresh objects on every call: ``state`` (``(3,)`` float64, the true pose),
    ``distance`` (float, m), ``outcome`` (:data:`OUTCOMES`), ``refused`` and ``failure`` (the reason or
    ``""``), ``is_success`` (bool), ``steps`` (int, pushes attempted this episode), ``action_mask``
    (``(n_p,)`` int8).

    ## Arguments

    ``shape`` (a name, a shape file, or a :class:`~pushdata.shapes.Shape`; default ``"U"``, or the shape of
    ``sim``), ``task`` (a
    registered name, a ``.toml``/``.json`` task file, or a :class:`~pushdata.tasks.Task`; default
    ``"forward"``), ``render_mode`` (``"rgb_array"``: ``render()`` returns an ``(360, 480, 3)`` uint8 image
    from a fixed camera, headless; ``"human"``: the PyBullet GUI shows the scene live, one per process),
    ``sim_config`` (:class:`~pushdata.sim.SimConfig`), ``observe_cloud``, ``refusal_penalty``,
    ``physical_obstacles``, ``obstacle_height``, ``start_noise`` (see above), and ``sim``: an existing
    :class:`~pushdata.sim.PushSim` to drive instead of a new one (borrowed: ``close`` leaves it open; its
    obstacles are replaced by the task's at every reset).

    ## Version History

    - v0: first version (pushctl 0.1).
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 2}

    def __init__(
        self,
        shape: str | Path | Shape | None = None,
        task: str | Path | Task = "forward",
        *,
        render_mode: str | None = None,
        sim_config: SimConfig | None = None,
        observe_cloud: bool = False,
        refusal_penalty: float = 0.1,
        physical_obstacles: bool = True,
        obstacle_height: float = 0.05,
        start_noise: tuple[float, float] = (0.0, 0.0),
        sim: PushSim | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"render_mode={render_mode!r} is not one of {self.metadata['render_modes']} or None.")
        self.render_mode = render_mode
        self.task = get_task(task)
        if sim is not None:
            if sim_config is not None or render_mode == "human":
                raise ConfigError("PushEnv(sim=...) drives that simulator: pass neither sim_config nor "
                                  "render_mode='human' with it (make the PushSim with gui=True instead).")
            wanted = shape if isinstance(shape, Shape) or shape is None else get_shape(shape)
            if wanted is not None and not wanted.same_geometry(sim.shape):
                raise ConfigError(f"shape {wanted.name!r} is not the simulator's shape {sim.shape.name!r}.")
            self.shape = sim.shape
        else:
            self.shape = shape if isinstance(shape, Shape) else get_shape("U" if shape is None else shape)
        self.task.check_shape(self.shape)
        self.refusal_penalty = _non_negative("refusal_penalty", refusal_penalty)
        self.obstacle_height = _non_negative("obstacle_height", obstacle_height)
        self.physical_obstacles = bool(physical_obstacles)
        self.observe_cloud = bool(observe_cloud)
        noise = tuple(float(v) for v in np.asarray(start_noise, dtype=float).reshape(-1))
        if len(noise) != 2 or not all(math.isfinite(v) and v >= 0.0 for v in noise):
            raise ConfigError(f"start_noise={start_noise!r} must be two numbers >= 0 (position std in m, "
                              "angle std in rad).")
        self.start_noise: tuple[float, float] = (noise[0], noise[1])
        self._owns_sim = sim is None
        self.sim = sim if sim is not None else PushSim(self.shape, sim_config, gui=render_mode == "human")
        self.goal = np.asarray(self.task.goal, dtype=float)
        self._mask = self.shape.reachable.astype(np.int8)
        bounds = self.sim.action_bounds
        self.action_space = spaces.Dict({
            "p": spaces.Discrete(len(self.shape.perimeter_points_body)),
            "push": spaces.Box(np.array([-bounds.max_phi, bounds.min_push_length]),
                               np.array([bounds.max_phi, bounds.max_push_length]), dtype=np.float64),
        })
        self._low, self._high = _observation_bounds(self.shape, self.sim.config, self.observe_cloud)
        self.observation_space = spaces.Box(self._low, self._high, dtype=np.float64)
        if render_mode == "rgb_array":  # visual only: the object blue, so it shows on the white table squares
            import pybullet as p

            p.changeVisualShape(self.sim.object_id, -1, rgbaColor=list(_OBJECT_RGBA),
                                physicsClientId=self.sim.client_id)
        self._state = self.sim.get_state()
        self._steps = 0
        self.on_physics_step: Callable[[], None] | None = None
        """Called after every physics step of a push (``PushSim.push(..., on_step=...)``), e.g. to film it."""

    # ------------------------------------------------------------------ the Gymnasium API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode at the task's start (see the class docstring); ``options={"state": [x, y, theta]}``."""
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = sorted(set(options) - {"state"})
        if unknown:
            raise ConfigError(f"unknown reset options {unknown}; the only option is 'state': [x, y, theta].")
        start = np.asarray(options["state"], dtype=float) if "state" in options else self._start_pose()
        self.sim.clear_obstacles()
        self.sim.set_state(start)
        if self.physical_obstacles:
            for box in self.task.obstacles:
                self.sim.add_box(box, height=self.obstacle_height)
        self._state, self._steps = self.sim.get_state(), 0
        return self._observation(), self._info("start")

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One push; see the class docstring for the outcomes, the reward and the episode end."""
        push = self.flat_action(action)
        self._steps += 1
        outcome = "pushed"
        if not self.shape.reachable[int(push[0])]:
            outcome = "unreachable"
        else:
            try:
                hook = self.on_physics_step
                pushed = self.sim.push(push) if hook is None else cast(Any, self.sim).push(push, on_step=hook)
                self._state = pushed.state_after
            except SimulationError as exc:
                outcome = exc.reason if exc.reason in REFUSALS or exc.reason in LOSSES else "out_of_workspace"
                if outcome in LOSSES:
                    self._state = self.sim.get_state()
        info = self._info(outcome)
        distance = info["distance"]
        if outcome in LOSSES:
            reward = -distance * max(1, self.task.max_steps - self._steps + 1)
        else:
            reward = -distance - (self.refusal_penalty if outcome in REFUSALS else 0.0)
        if self.render_mode == "human":
            self.render()
        return self._observation(), float(reward), outcome in LOSSES or info["is_success"], False, info

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        """``"rgb_array"``: the scene from a fixed camera as ``(360, 480, 3)`` uint8; ``"human"``: None."""
        if self.render_mode != "rgb_array":
            return None
        import pybullet as p

        client, width, height = self.sim.client_id, _IMAGE_WIDTH, _IMAGE_HEIGHT
        view = p.computeViewMatrix(_CAMERA_EYE, _CAMERA_TARGET, [0.0, 0.0, 1.0], physicsClientId=client)
        projection = p.computeProjectionMatrixFOV(_CAMERA_FOV, width / height, 0.05, 5.0, physicsClientId=client)
        _, _, rgba, _, _ = p.getCameraImage(width, height, view, projection, renderer=p.ER_TINY_RENDERER,
                                            lightDirection=[0.4, -0.3, 1.0], shadow=1, physicsClientId=client)
        return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[..., :3].copy()

    def close(self) -> None:
        """Disconnect the simulator this environment made (a borrowed one stays open)."""
        if self._owns_sim:
            self.sim.close()

    # ------------------------------------------------------------------ helpers
    def flat_action(self, action: Any) -> np.ndarray:
        """``action`` (the ``Dict`` form or ``[p, phi, l]``) as a float64 ``[p, phi, l]``; ActionError if neither.

        Only the form and ``p`` are checked here (an integer in ``0 .. n_p - 1``); the simulator checks the bounds.
        """
        try:
            if isinstance(action, Mapping):
                push = np.asarray(action["push"], dtype=float).reshape(-1)
                if push.shape != (2,):
                    raise ValueError(f"'push' must be [phi, l], got {action['push']!r}")
                flat = np.array([float(np.asarray(action["p"]).reshape(())), push[0], push[1]])
            else:
                flat = np.asarray(action, dtype=float).reshape(-1)
        except (KeyError, TypeError, ValueError) as exc:
            raise ActionError(f"action {action!r} must be {{'p': int, 'push': [phi, l]}} or [p, phi, l] "
                              f"({exc}).") from exc
        n_p = len(self._mask)
        if flat.shape != (3,) or not np.isfinite(flat).all() or flat[0] != round(flat[0]) or not 0 <= flat[0] < n_p:
            raise ActionError(f"action {action!r} must be [p, phi, l] with p an integer in 0..{n_p - 1} and "
                              "finite phi (rad) and l (m).")
        return flat

    def _start_pose(self) -> np.ndarray:
        start = np.asarray(self.task.start, dtype=float)
        position_std, angle_std = self.start_noise
        if position_std == 0.0 and angle_std == 0.0:
            return start
        workspace = self.sim.config.workspace
        low, high = np.asarray(workspace.low), np.asarray(workspace.high)
        for _ in range(_START_TRIES):
            candidate = start + self.np_random.normal(0.0, [position_std, position_std, angle_std])
            candidate[:2] = np.clip(candidate[:2], low, high)
            try:
                dataclasses.replace(self.task, start=tuple(candidate)).check_shape(self.shape)
            except TaskError:
                continue
            return candidate
        raise TaskError(f"task {self.task.name!r}: no start pose within start_noise={list(self.start_noise)} of "
                        f"{list(self.task.start)} clears the obstacles; lower the noise.")

    def _observation(self) -> np.ndarray:
        parts = [self._state, self.goal]
        if self.observe_cloud:
            parts.append(body_to_world(self.shape.cloud_body, self._state).reshape(-1))
        return np.clip(np.concatenate(parts), self._low, self._high)

    def _info(self, outcome: str) -> dict[str, Any]:
        distance = float(mean_point_distance(self.shape.cloud_body, self._state, self.goal))
        success = outcome not in REFUSALS and outcome not in LOSSES and self.task.reached(self.shape.cloud_body,
                                                                                          self._state)
        if success and outcome == "pushed":
            outcome = "success"
        return {"state": self._state.copy(), "distance": distance, "outcome": outcome,
                "refused": outcome if outcome in REFUSALS else "", "failure": outcome if outcome in LOSSES else "",
                "is_success": bool(success), "steps": self._steps, "action_mask": self._mask.copy()}


def make_push_env(**kwargs: Any) -> gymnasium.Env[np.ndarray, dict[str, Any]]:
    """The entry point of ``pushctl/Push-v0``: a :class:`PushEnv` in a ``TimeLimit`` at the task's ``max_steps``."""
    env = PushEnv(**kwargs)
    return gymnasium.wrappers.TimeLimit(env, max_episode_steps=env.task.max_steps)


def _observation_bounds(shape: Shape, config: SimConfig, cloud: bool) -> tuple[np.ndarray, np.ndarray]:
    table = config.table
    pose_low = [table.low[0], table.low[1], -math.pi]
    pose_high = [table.high[0], table.high[1], math.pi]
    low, high = pose_low * 2, pose_high * 2
    if cloud:
        radius = float(np.linalg.norm(shape.cloud_body, axis=1).max())
        n = len(shape.cloud_body)
        low += [table.low[0] - radius, table.low[1] - radius] * n
        high += [table.high[0] + radius, table.high[1] + radius] * n
    return np.array(low, dtype=np.float64), np.array(high, dtype=np.float64)


def _non_negative(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not (math.isfinite(float(value)) and float(value) >= 0.0):
        raise ConfigError(f"PushEnv {name}={value!r} must be a finite number >= 0.")
    return float(value)

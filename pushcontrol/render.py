"""Recording closed-loop runs as GIF (or MP4) from a fixed camera, headless.

:class:`Recorder` is a :func:`~pushcontrol.run.run_task` callback: at the start of a run and after every push
it renders the simulator with PyBullet's software renderer (``ER_TINY_RENDERER``, works in ``DIRECT`` mode, no
display or GPU needed) from the fixed camera of a :class:`CameraConfig`, and stamps a caption (run, step,
distance to the goal) on the frame, which shows the object at rest after the push (the arm back home).

**The pushes themselves**: given :meth:`Recorder.on_physics_step` as the simulator's per-step hook
(:meth:`pushdata.sim.PushSim.push` ``on_step``, passed by :func:`~pushcontrol.run.run_task`'s
``on_physics_step``), the recorder notes the poses of the object and of the arm's joints after every physics
step of a push (cheap: no rendering), and when the push's frame at rest is captured it first renders
``CameraConfig.frames_per_push`` frames of the push in motion, evenly spaced in simulated time from the rod at
its stand-off point until the object stops sliding: the rod moving along the push line and the object
sliding. Those frames are replayed by placing the bodies at the noted poses and rendering; afterwards the
bodies are put back exactly as they were, and every push starts by placing the bodies anew anyway, so the
recording changes no push outcome. A run of ``n`` pushes thus gives ``n * (frames_per_push + 1) + 1``
frames (a refused push moves nothing and adds only its frame at rest). Frames in motion play at
``CameraConfig.fps``; frames at rest stay ``CameraConfig.hold`` seconds, the last one ``hold_last``.
:meth:`Recorder.save` writes a GIF (Pillow) or an MP4 (needs ``imageio-ffmpeg``).

What the recorder adds to the scene is visual only, so it changes no push outcome: a translucent green copy
of the shape's footprint at the goal (a body without a collision shape), thin dark lines around the
workspace, and colours for the object (blue) and the table. Obstacle boxes are the simulator's own (grey).
:meth:`Recorder.close` removes the added bodies (it is a context manager).

Example::

    with PushSim(shape) as sim, Recorder(sim, task, CameraConfig(frames_per_push=6)) as recorder:
        result = run_task(task, model, sim, callback=recorder, on_physics_step=recorder.on_physics_step)
        recorder.save("run.gif")
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from pushcontrol.errors import TaskError
from pushcontrol.run import StepEvent
from pushcontrol.tasks import Task
from pushdata.config import check_config_keys
from pushdata.errors import ConfigError, MissingDependencyError
from pushdata.planar import wrap_angle, yaw_from_quaternion

__all__ = ["CameraConfig", "Recorder", "render_frame", "save_animation", "check_animation_path", "ANIMATION_SUFFIXES"]

ANIMATION_SUFFIXES = (".gif", ".mp4")
"""File types :func:`save_animation` writes."""
_OBJECT_RGBA = (0.15, 0.35, 0.85, 1.0)
_GOAL_RGBA = (0.30, 0.85, 0.40, 0.5)
_TABLE_RGBA = (0.86, 0.83, 0.76, 1.0)
_LINE_RGBA = (0.25, 0.25, 0.25, 1.0)
_GOAL_THICKNESS = 0.002  # m: a flat plate, so the object shows on top of it
_LINE_WIDTH = 0.004  # m
_CAPTION_HEIGHT = 20  # px


@dataclass(frozen=True)
class CameraConfig:
    """A fixed pinhole camera looking at the table (world frame, m).

    Args:
        width: image width (px). height: image height (px).
        eye: camera position (m). target: the point it looks at (m). up: the image's up direction.
        fov: vertical field of view (degrees).
        near, far: clipping distances (m).
        fps: frames per second of the frames in motion (the push being made).
        frames_per_push: frames of each push in motion, before its frame at rest (0: only frames at rest, one
            per push; needs the simulator's per-step hook, see the module docstring).
        hold: seconds each frame at rest (the start, and the object after each push) is shown.
        hold_last: seconds the last frame is shown in a GIF.
    """

    width: int = 480
    height: int = 360
    eye: tuple[float, float, float] = (0.55, -0.95, 0.85)
    target: tuple[float, float, float] = (0.55, 0.02, 0.0)
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    fov: float = 48.0
    near: float = 0.05
    far: float = 5.0
    fps: float = 10.0
    frames_per_push: int = 6
    hold: float = 0.5
    hold_last: float = 2.0

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 16 <= value <= 4096:
                raise ConfigError(f"CameraConfig.{name}={value!r} must be an integer number of pixels in [16, 4096].")
        for name in ("eye", "target", "up"):
            values = tuple(float(v) for v in np.asarray(getattr(self, name), dtype=float).reshape(-1))
            if len(values) != 3 or not all(math.isfinite(v) for v in values):
                raise ConfigError(f"CameraConfig.{name}={getattr(self, name)!r} must be three finite numbers.")
            object.__setattr__(self, name, values)
        frames = self.frames_per_push
        if isinstance(frames, bool) or not isinstance(frames, (int, np.integer)) or not 0 <= frames <= 100:
            raise ConfigError(f"CameraConfig.frames_per_push={frames!r} must be an integer in [0, 100] "
                              "(0: one frame per push, at rest).")
        checks = [(0.0 < self.fov < 180.0, f"fov={self.fov!r} must be in (0, 180) degrees"),
                  (0.0 < self.near < self.far, f"near={self.near!r} and far={self.far!r} need 0 < near < far"),
                  (0.0 < self.fps <= 60.0, f"fps={self.fps!r} must be in (0, 60]"),
                  (0.0 < self.hold <= 60.0, f"hold={self.hold!r} must be in (0, 60] s"),
                  (0.0 <= self.hold_last <= 60.0, f"hold_last={self.hold_last!r} must be in [0, 60] s")]
        for ok, message in checks:
            if not ok:
                raise ConfigError(f"CameraConfig: {message}.")

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON dict."""
        data = asdict(self)
        for key in ("eye", "target", "up"):
            data[key] = list(data[key])
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> CameraConfig:
        """Inverse of :meth:`to_dict`."""
        check_config_keys(cls, data)
        return cls(**data)


def render_frame(sim: Any, camera: CameraConfig | None = None) -> np.ndarray:
    """The scene of ``sim`` (a :class:`pushdata.sim.PushSim`) as an ``(height, width, 3)`` uint8 RGB image."""
    import pybullet as p

    camera = camera if camera is not None else CameraConfig()
    client = sim.client_id
    view = p.computeViewMatrix(list(camera.eye), list(camera.target), list(camera.up), physicsClientId=client)
    projection = p.computeProjectionMatrixFOV(camera.fov, camera.width / camera.height, camera.near, camera.far,
                                              physicsClientId=client)
    _, _, rgba, _, _ = p.getCameraImage(camera.width, camera.height, view, projection,
                                        renderer=p.ER_TINY_RENDERER, lightDirection=[0.4, -0.3, 1.0], shadow=1,
                                        physicsClientId=client)
    return np.asarray(rgba, dtype=np.uint8).reshape(camera.height, camera.width, 4)[..., :3].copy()


@dataclass(frozen=True)
class _Snapshot:
    """Where the object and the arm's joints were after one physics step of a push."""

    position: tuple[float, ...]
    orientation: tuple[float, ...]
    joints: tuple[float, ...]


class Recorder:
    """Collects frames at rest per :class:`~pushcontrol.run.StepEvent` and of the pushes in motion (see the
    module docstring).

    Args:
        sim: the :class:`pushdata.sim.PushSim` the run uses.
        task: the task (its goal is drawn).
        camera: camera and timing settings.
        title: text put in front of every caption, e.g. ``"forward U deep"``.

    Call it as ``recorder(event)`` (a ``run_task`` callback) or ``recorder.capture(event, run=i)``, and give
    :meth:`on_physics_step` to the simulator's pushes to animate them.
    """

    def __init__(self, sim: Any, task: Task, camera: CameraConfig | None = None, title: str = "") -> None:
        import pybullet as p

        self._p = p
        self.sim = sim
        self.task = task
        self.camera = camera if camera is not None else CameraConfig()
        self.title = title
        self.frames: list[np.ndarray] = []
        """``(height, width, 3)`` uint8 frames, in order."""
        self.durations: list[float] = []
        """Seconds each frame is shown (``1 / fps`` in motion, ``hold`` at rest)."""
        self._client = sim.client_id
        self._snapshots: list[_Snapshot] = []
        self._joints = [j for j in range(p.getNumJoints(sim.arm_id, physicsClientId=self._client))
                        if p.getJointInfo(sim.arm_id, j, physicsClientId=self._client)[3] >= 0]  # movable ones
        self._bodies: list[int] = []
        p.changeVisualShape(sim.object_id, -1, rgbaColor=list(_OBJECT_RGBA), physicsClientId=self._client)
        table = _table_body(sim)
        if table is not None:
            p.changeVisualShape(table, -1, rgbaColor=list(_TABLE_RGBA), textureUniqueId=-1,
                                physicsClientId=self._client)
        self._bodies.append(self._goal_body(sim.shape, task.goal))
        low, high = sim.config.workspace_low, sim.config.workspace_high
        self._bodies.extend(self._outline(np.array(low), np.array(high)))

    # ------------------------------------------------------------------ recording
    def __call__(self, event: StepEvent) -> None:
        """Record a frame for ``event`` (the ``run_task`` callback signature)."""
        self.capture(event)

    def on_physics_step(self) -> None:
        """Note where the object and the arm are now (the simulator's per-step hook during a push; cheap)."""
        if self.camera.frames_per_push == 0:
            return
        p, c = self._p, self._client
        position, orientation = p.getBasePositionAndOrientation(self.sim.object_id, physicsClientId=c)
        joints = p.getJointStates(self.sim.arm_id, self._joints, physicsClientId=c)
        self._snapshots.append(_Snapshot(tuple(position), tuple(orientation), tuple(j[0] for j in joints)))

    def capture(self, event: StepEvent, run: int | None = None) -> np.ndarray:
        """Render the push just made in motion (if its steps were noted), then the scene now, captioned with
        the event; returns the last frame (all are kept in :attr:`frames`)."""
        parts = [self.title] if self.title else []
        if run is not None:
            parts.append(f"run {run + 1}")
        parts.append(f"step {event.step}")
        if self._snapshots:
            self._replay_push(parts, event)
        parts.append(f"distance {event.distance * 100:.1f} cm")
        if event.outcome not in ("start", "pushed"):
            parts.append(event.outcome)
        frame = _caption(render_frame(self.sim, self.camera), " | ".join(parts))
        self.frames.append(frame)
        self.durations.append(self.camera.hold)
        return frame

    def save(self, path: str | Path) -> Path:
        """Write the frames to ``path`` (``.gif`` or ``.mp4``, see :func:`save_animation`)."""
        return save_animation(self.frames, path, fps=self.camera.fps, hold_last=self.camera.hold_last,
                              durations=self.durations)

    # ------------------------------------------------------------------ the push in motion
    def _replay_push(self, parts: list[str], event: StepEvent) -> None:
        """Render ``frames_per_push`` noted poses of the push, evenly spaced in time, and put the bodies back."""
        p, c, body, arm = self._p, self._client, self.sim.object_id, self.sim.arm_id
        snapshots, self._snapshots = self._snapshots, []
        position, orientation = p.getBasePositionAndOrientation(body, physicsClientId=c)
        velocity = p.getBaseVelocity(body, physicsClientId=c)
        joints = p.getJointStates(arm, self._joints, physicsClientId=c)
        end = _motion_end(snapshots, np.asarray(position), np.asarray(orientation))
        picks = np.unique(np.round(np.linspace(0, end, self.camera.frames_per_push)).astype(int))
        action = "" if event.action is None else (f" p={int(event.action[0])} phi={event.action[1]:+.2f} rad "
                                                  f"l={event.action[2] * 100:.1f} cm")
        caption = " | ".join([*parts, f"pushing{action}"])
        try:
            for index in picks:
                shot = snapshots[int(index)]
                p.resetBasePositionAndOrientation(body, shot.position, shot.orientation, physicsClientId=c)
                for joint, value in zip(self._joints, shot.joints):
                    p.resetJointState(arm, joint, value, physicsClientId=c)
                self.frames.append(_caption(render_frame(self.sim, self.camera), caption))
                self.durations.append(1.0 / self.camera.fps)
        finally:
            p.resetBasePositionAndOrientation(body, position, orientation, physicsClientId=c)
            p.resetBaseVelocity(body, velocity[0], velocity[1], physicsClientId=c)
            for joint, state in zip(self._joints, joints):
                p.resetJointState(arm, joint, state[0], state[1], physicsClientId=c)

    # ------------------------------------------------------------------ scene
    def _goal_body(self, shape: Any, goal: tuple[float, float, float]) -> int:
        import trimesh

        from pushdata.shapes.polygon import triangulate

        p, c = self._p, self._client
        plate = trimesh.creation.extrude_triangulation(shape.polygon_body, np.array(triangulate(shape.polygon_body)),
                                                       _GOAL_THICKNESS)
        visual = p.createVisualShape(p.GEOM_MESH, vertices=plate.vertices.tolist(),
                                     indices=plate.faces.reshape(-1).tolist(), rgbaColor=list(_GOAL_RGBA),
                                     physicsClientId=c)
        return int(p.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=-1, baseVisualShapeIndex=visual,
                                     basePosition=[goal[0], goal[1], 0.0],
                                     baseOrientation=p.getQuaternionFromEuler([0.0, 0.0, goal[2]]),
                                     physicsClientId=c))

    def _outline(self, low: np.ndarray, high: np.ndarray) -> list[int]:
        p, c = self._p, self._client
        centre, size = (low + high) / 2.0, high - low
        bodies = []
        sides = (((centre[0], low[1]), (size[0], _LINE_WIDTH)), ((centre[0], high[1]), (size[0], _LINE_WIDTH)),
                 ((low[0], centre[1]), (_LINE_WIDTH, size[1])), ((high[0], centre[1]), (_LINE_WIDTH, size[1])))
        for middle, extent in sides:
            visual = p.createVisualShape(p.GEOM_BOX, halfExtents=[extent[0] / 2, extent[1] / 2, 0.0005],
                                         rgbaColor=list(_LINE_RGBA), physicsClientId=c)
            bodies.append(int(p.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=-1, baseVisualShapeIndex=visual,
                                                basePosition=[middle[0], middle[1], 0.0005], physicsClientId=c)))
        return bodies

    # ------------------------------------------------------------------ lifetime
    def close(self) -> None:
        """Remove the bodies the recorder added (idempotent; the frames stay)."""
        for body in self._bodies:
            try:
                self._p.removeBody(body, physicsClientId=self._client)
            except Exception:  # the simulator may already be closed
                pass
        self._bodies = []

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


def check_animation_path(path: str | Path) -> Path:
    """Check, before a run, that :func:`save_animation` can write ``path`` (suffix, MP4 encoder).

    Raises:
        TaskError: a suffix other than ``.gif`` / ``.mp4``. MissingDependencyError: ``.mp4`` without
            ``imageio-ffmpeg``.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in ANIMATION_SUFFIXES:
        raise TaskError(f"cannot write an animation to {str(path)!r}: use a file ending in "
                        f"{' or '.join(ANIMATION_SUFFIXES)}.")
    if suffix == ".mp4":
        _ffmpeg()
    from pushcontrol.plotting import check_parent_folder

    check_parent_folder(path)
    return path


def save_animation(frames: list[np.ndarray], path: str | Path, *, fps: float = 2.0, hold_last: float = 2.0,
                   durations: list[float] | None = None) -> Path:
    """Write RGB frames ``(H, W, 3)`` uint8 as an animated GIF or an MP4 (chosen by the suffix of ``path``).

    Args:
        frames: at least one frame, all of the same size.
        path: ``.gif`` (Pillow, always available) or ``.mp4`` (needs ``pip install imageio-ffmpeg``).
        fps: frames per second (of the MP4; of the GIF where ``durations`` is not given).
        hold_last: GIF only: seconds the last frame stays (so a looping GIF pauses at the end).
        durations: seconds each frame is shown (one per frame); an MP4 repeats a frame to approximate it.

    Returns:
        ``path``.

    Raises:
        TaskError: no frames, or another suffix. MissingDependencyError: MP4 without ``imageio-ffmpeg``.
    """
    path = check_animation_path(path)
    suffix = path.suffix.lower()
    if not frames:
        raise TaskError(f"no frames to write to {str(path)!r}: the run recorded nothing.")
    seconds = [1.0 / fps] * len(frames) if durations is None else [float(d) for d in durations]
    if len(seconds) != len(frames) or not all(math.isfinite(d) and d > 0 for d in seconds):
        raise TaskError(f"durations must be one positive number of seconds per frame ({len(frames)} frames), "
                        f"got {len(seconds)} values.")
    path.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".gif":
        from PIL import Image

        images = [Image.fromarray(np.asarray(f, dtype=np.uint8)) for f in frames]
        shown = [max(10, int(round(1000.0 * d))) for d in seconds]  # GIF delays are in 10 ms units
        shown[-1] = max(shown[-1], int(round(1000.0 * hold_last)))
        images[0].save(path, save_all=True, append_images=images[1:], duration=shown, loop=0, optimize=False,
                       disposal=1)
        return path
    imageio_ffmpeg = _ffmpeg()
    height, width = frames[0].shape[:2]
    writer = imageio_ffmpeg.write_frames(str(path), (width - width % 2, height - height % 2), fps=fps,
                                         macro_block_size=1)
    writer.send(None)
    for frame, duration in zip(frames, seconds):
        for _ in range(max(1, int(round(duration * fps)))):
            writer.send(np.ascontiguousarray(frame[: height - height % 2, : width - width % 2]))
    writer.close()
    return path


def _ffmpeg() -> Any:
    try:
        import imageio_ffmpeg
    except ImportError as exc:
        raise MissingDependencyError("writing .mp4 needs imageio-ffmpeg: pip install imageio-ffmpeg "
                                     "(or write a .gif).") from exc
    return imageio_ffmpeg


def _motion_end(snapshots: list[_Snapshot], position: np.ndarray, orientation: np.ndarray) -> int:
    """Index of the last snapshot in which something still moves: the arm, or the object away from its rest pose.

    Frames after it would all show the object at rest while the simulator waits for it to settle.
    """
    rest_yaw = yaw_from_quaternion(np.asarray(orientation, dtype=float))
    end = 0
    for index, shot in enumerate(snapshots):
        arm_moved = index > 0 and max(abs(a - b) for a, b in zip(shot.joints, snapshots[index - 1].joints)) > 1e-6
        yaw = yaw_from_quaternion(np.asarray(shot.orientation, dtype=float))
        turn = abs(wrap_angle(yaw - rest_yaw))
        if arm_moved or float(np.linalg.norm(np.asarray(shot.position[:2]) - position[:2])) > 5e-4 or turn > 5e-3:
            end = index
    return end


def _caption(frame: np.ndarray, text: str) -> np.ndarray:
    """The frame with a white band and ``text`` at the top."""
    from PIL import Image, ImageDraw

    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image)
    draw.rectangle([0, 0, image.width, _CAPTION_HEIGHT], fill=(255, 255, 255))
    draw.text((6, 4), text, fill=(20, 20, 20))
    return np.asarray(image, dtype=np.uint8).copy()


def _table_body(sim: Any) -> int | None:
    """The PyBullet id of the table plane (the body with a plane collision shape), if any."""
    import pybullet as p

    client = sim.client_id
    for index in range(p.getNumBodies(physicsClientId=client)):
        body = p.getBodyUniqueId(index, physicsClientId=client)
        shapes = p.getCollisionShapeData(body, -1, physicsClientId=client)
        if shapes and shapes[0][2] == p.GEOM_PLANE:
            return int(body)
    return None

"""Recording closed-loop runs as GIF (or MP4) from a fixed camera, headless.

:class:`Recorder` is a :func:`~pushcontrol.run.run_task` callback: at the start of a run and after every push
it renders the simulator with PyBullet's software renderer (``ER_TINY_RENDERER``, works in ``DIRECT`` mode, no
display or GPU needed) from the fixed camera of a :class:`CameraConfig`, and stamps a caption (run, step,
distance to the goal) on the frame. So a run of ``n`` pushes gives ``n + 1`` frames, each showing the object
at rest after a push (the arm back at its home pose); the push itself is not animated. :meth:`Recorder.save`
writes the frames as a GIF (Pillow; the last frame held longer) or an MP4 (needs ``imageio-ffmpeg``).

What the recorder adds to the scene is visual only, so it changes no push outcome: a translucent green copy
of the shape's footprint at the goal (a body without a collision shape), thin dark lines around the
workspace, and colours for the object (blue) and the table. Obstacle boxes are the simulator's own (grey).
:meth:`Recorder.close` removes the added bodies (it is a context manager).

Example::

    with PushSim(shape) as sim, Recorder(sim, task) as recorder:
        result = run_task(task, model, sim, callback=recorder)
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
        fps: frames per second of the animation (one frame per push).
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
    fps: float = 2.0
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
        checks = [(0.0 < self.fov < 180.0, f"fov={self.fov!r} must be in (0, 180) degrees"),
                  (0.0 < self.near < self.far, f"near={self.near!r} and far={self.far!r} need 0 < near < far"),
                  (0.0 < self.fps <= 60.0, f"fps={self.fps!r} must be in (0, 60]"),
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


class Recorder:
    """Collects one frame per :class:`~pushcontrol.run.StepEvent` of a run (see the module docstring).

    Args:
        sim: the :class:`pushdata.sim.PushSim` the run uses.
        task: the task (its goal is drawn).
        camera: camera and timing settings.
        title: text put in front of every caption, e.g. ``"forward U deep"``.

    Call it as ``recorder(event)`` (a ``run_task`` callback) or ``recorder.capture(event, run=i)``.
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
        self._client = sim.client_id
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

    def capture(self, event: StepEvent, run: int | None = None) -> np.ndarray:
        """Render the scene now and caption it with the event; returns the frame (also kept in :attr:`frames`)."""
        frame = render_frame(self.sim, self.camera)
        parts = [self.title] if self.title else []
        if run is not None:
            parts.append(f"run {run + 1}")
        parts.append(f"step {event.step}")
        parts.append(f"distance {event.distance * 100:.1f} cm")
        if event.outcome not in ("start", "pushed"):
            parts.append(event.outcome)
        frame = _caption(frame, " | ".join(parts))
        self.frames.append(frame)
        return frame

    def save(self, path: str | Path) -> Path:
        """Write the frames to ``path`` (``.gif`` or ``.mp4``, see :func:`save_animation`)."""
        return save_animation(self.frames, path, fps=self.camera.fps, hold_last=self.camera.hold_last)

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


def save_animation(frames: list[np.ndarray], path: str | Path, *, fps: float = 2.0, hold_last: float = 2.0) -> Path:
    """Write RGB frames ``(H, W, 3)`` uint8 as an animated GIF or an MP4 (chosen by the suffix of ``path``).

    Args:
        frames: at least one frame, all of the same size.
        path: ``.gif`` (Pillow, always available) or ``.mp4`` (needs ``pip install imageio-ffmpeg``).
        fps: frames per second.
        hold_last: GIF only: seconds the last frame stays (so a looping GIF pauses at the end).

    Returns:
        ``path``.

    Raises:
        TaskError: no frames, or another suffix. MissingDependencyError: MP4 without ``imageio-ffmpeg``.
    """
    path = check_animation_path(path)
    suffix = path.suffix.lower()
    if not frames:
        raise TaskError(f"no frames to write to {str(path)!r}: the run recorded nothing.")
    path.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".gif":
        from PIL import Image

        images = [Image.fromarray(np.asarray(f, dtype=np.uint8)) for f in frames]
        step_ms = int(round(1000.0 / fps))
        durations = [step_ms] * (len(images) - 1) + [max(step_ms, int(round(1000.0 * hold_last)))]
        images[0].save(path, save_all=True, append_images=images[1:], duration=durations, loop=0, optimize=False,
                       disposal=1)
        return path
    imageio_ffmpeg = _ffmpeg()
    height, width = frames[0].shape[:2]
    writer = imageio_ffmpeg.write_frames(str(path), (width - width % 2, height - height % 2), fps=fps,
                                         macro_block_size=1)
    writer.send(None)
    for frame in frames:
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

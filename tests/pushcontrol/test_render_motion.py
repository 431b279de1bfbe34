"""The pushes themselves in the animation: frames of the rod moving and the object sliding, changing nothing."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from pushcontrol import get_task
from pushcontrol.render import CameraConfig, Recorder, save_animation
from pushcontrol.run import StepEvent
from pushcontrol.tasks import TaskError
from pushdata import PushSim, get_shape
from pushdata.errors import ConfigError

PUSH = [34, 0.2, 0.08]  # a long push of the U from the forward task's start: it slides and turns
SMALL = CameraConfig(width=160, height=120, frames_per_push=4, fps=8.0, hold=0.75)


def _event(step: int, sim: PushSim, action: list[float] | None) -> StepEvent:
    return StepEvent(step, sim.get_state(), 0.1, None if action is None else np.asarray(action), 0.0,
                     "start" if action is None else "pushed")


def test_a_push_gives_frames_in_motion_and_changes_no_outcome(tmp_path: Path) -> None:
    shape, task = get_shape("U"), get_task("forward")
    with PushSim(shape) as plain:
        plain.set_state(task.start)
        first = plain.push(PUSH).state_after
        second = plain.push([10, -0.3, 0.05]).state_after
    with PushSim(shape) as sim, Recorder(sim, task, SMALL) as recorder:
        sim.set_state(task.start)
        recorder.capture(_event(0, sim, None))
        steps: list[int] = []
        result = sim.push(PUSH, on_step=lambda: (steps.append(1), recorder.on_physics_step()))
        recorder.capture(_event(1, sim, PUSH))
        np.testing.assert_array_equal(result.state_after, first)
        np.testing.assert_array_equal(sim.get_state(), first)  # the replay put everything back
        np.testing.assert_array_equal(sim.push([10, -0.3, 0.05]).state_after, second)
    assert len(steps) == result.sim_steps  # the hook ran once per physics step of the push
    assert len(recorder.frames) == 1 + SMALL.frames_per_push + 1
    assert recorder.durations == [0.75] + [1 / 8.0] * 4 + [0.75]
    motion = [f.astype(int) for f in recorder.frames[1:-1]]
    assert all(np.abs(a - b).mean() > 0.2 for a, b in zip(motion, motion[1:]))  # something moves between frames
    assert np.abs(recorder.frames[1].astype(int) - recorder.frames[0]).mean() > 1.0  # the rod came down to push
    gif = recorder.save(tmp_path / "push.gif")
    with Image.open(gif) as image:
        assert image.n_frames == 6
        shown = []
        for index in range(image.n_frames):
            image.seek(index)
            shown.append(image.info["duration"])
    assert shown[1:5] == [120, 120, 120, 120] or shown[1:5] == [130, 130, 130, 130]  # 1/8 s, in GIF units
    assert shown[-1] == 2000  # hold_last


def test_without_frames_per_push_or_without_the_hook_one_frame_per_push() -> None:
    shape, task = get_shape("U"), get_task("forward")
    with PushSim(shape) as sim, Recorder(sim, task, CameraConfig(width=96, height=72, frames_per_push=0)) as rec:
        sim.set_state(task.start)
        sim.push(PUSH, on_step=rec.on_physics_step)
        rec.capture(_event(1, sim, PUSH))
        assert len(rec.frames) == 1
    with PushSim(shape) as sim, Recorder(sim, task, CameraConfig(width=96, height=72)) as rec:
        sim.set_state(task.start)
        sim.push(PUSH)  # no hook: nothing noted, so only the frame at rest
        rec.capture(_event(1, sim, PUSH))
        assert len(rec.frames) == 1


def test_frame_options_and_durations_are_checked(tmp_path: Path) -> None:
    for bad in ({"frames_per_push": -1}, {"frames_per_push": 2.5}, {"fps": 0.0}, {"hold": 0.0}):
        with pytest.raises(ConfigError):
            CameraConfig(**bad)  # type: ignore[arg-type]
    frames = [np.zeros((20, 30, 3), dtype=np.uint8)] * 2
    with pytest.raises(TaskError, match="one positive number of seconds per frame"):
        save_animation(frames, tmp_path / "a.gif", durations=[0.1])
    assert CameraConfig.from_dict(SMALL.to_dict()) == SMALL

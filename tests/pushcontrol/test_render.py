"""Recording a real closed-loop run as a GIF and drawing it from above; the recorder changes no push."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from pushcontrol import get_task
from pushcontrol.plotting import plot_runs
from pushcontrol.render import CameraConfig, Recorder, render_frame, save_animation
from pushcontrol.run import RunConfig, default_mppi_config, run_series
from pushcontrol.tasks import TaskError
from pushdata import get_shape
from pushdata.errors import ConfigError, MissingDependencyError
from pushdata.sim import PushSim
from pushmodels import load_pretrained


@pytest.mark.slow
def test_a_recorded_obstacle_run_gives_one_frame_per_push_and_a_plot(tmp_path: Path) -> None:
    task, shape = get_task("obstacle"), get_shape("M")
    config = RunConfig(mppi=default_mppi_config(num_samples=1000))
    with PushSim(shape) as sim, Recorder(sim, task, title="obstacle M deep") as recorder:
        results = run_series(task, load_pretrained("deep-M"), sim, config, runs=2, seed=1,
                             callback=lambda run, event: recorder.capture(event, run=run))
        gif = recorder.save(tmp_path / "run.gif")
        # the goal plate is drawn in green where the goal lies (visible: the object is elsewhere at the start)
        frame = recorder.frames[0]
    assert all(r.success for r in results)
    expected = sum(r.steps + 1 for r in results)
    with Image.open(gif) as image:
        assert image.format == "GIF" and image.size == (480, 360)
        assert image.n_frames == expected
        durations = []
        for index in range(image.n_frames):
            image.seek(index)
            durations.append(image.info["duration"])
    assert durations[-1] > durations[0]  # the last frame is held
    assert frame.shape == (360, 480, 3) and frame.dtype == np.uint8
    green = (frame[..., 1].astype(int) - frame[..., 0] > 60) & (frame[..., 1].astype(int) - frame[..., 2] > 60)
    grey = (np.abs(frame.astype(int) - [115, 115, 122]).max(axis=-1) < 25)
    assert green.sum() > 200 and grey.sum() > 50  # the goal footprint and the obstacle box are in the picture
    png = tmp_path / "runs.png"
    plot_runs(results, task, shape, png)
    with Image.open(png) as image:
        assert image.format == "PNG" and min(image.size) > 300


def test_the_recorder_changes_no_push_outcome() -> None:
    shape, task = get_shape("U"), get_task("forward")
    push = [34, 0.2, 0.08]
    with PushSim(shape) as plain:
        plain.set_state(task.start)
        expected = plain.push(push).state_after
    with PushSim(shape) as sim, Recorder(sim, task, CameraConfig(width=96, height=72)) as recorder:
        frame_before = render_frame(sim, recorder.camera)
        sim.set_state(task.start)
        np.testing.assert_array_equal(sim.push(push).state_after, expected)
    assert frame_before.shape == (72, 96, 3)


def test_animation_and_plot_paths_are_checked(tmp_path: Path) -> None:
    frames = [np.zeros((20, 30, 3), dtype=np.uint8), np.full((20, 30, 3), 200, dtype=np.uint8)]
    with pytest.raises(TaskError, match=r"\.gif or \.mp4"):
        save_animation(frames, tmp_path / "run.avi")
    with pytest.raises(TaskError, match="no frames"):
        save_animation([], tmp_path / "run.gif")
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        with pytest.raises(MissingDependencyError, match="pip install imageio-ffmpeg"):
            save_animation(frames, tmp_path / "run.mp4")
    else:
        assert save_animation(frames, tmp_path / "run.mp4").stat().st_size > 0
    with Image.open(save_animation(frames, tmp_path / "two.gif", fps=4)) as image:
        assert image.n_frames == 2
    with pytest.raises(TaskError, match=r"\.png"):
        plot_runs([], get_task("forward"), get_shape("U"), tmp_path / "runs.txt")
    with pytest.raises(ConfigError, match="width"):
        CameraConfig(width=2)
    assert CameraConfig.from_dict(CameraConfig(fps=3.0).to_dict()) == CameraConfig(fps=3.0)

"""One closed-loop job, as ``pushctl control run`` performs it: load the model, run, record, plot.

:func:`run_job` checks every output path first (so a bad ``--plot`` fails before minutes of work), loads
the dynamics model (the zoo's ``<model>-<shape>`` or a checkpoint folder), runs the series of closed-loop
runs in one simulator, and writes the animation and the top-down plot when asked.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from pushcontrol.render import CameraConfig
from pushcontrol.run import RunConfig, RunResult, StepEvent, run_series
from pushcontrol.tasks import Task
from pushdata.shapes import Shape

__all__ = ["JobResult", "run_job"]


@dataclass(frozen=True)
class JobResult:
    """What :func:`run_job` did.

    Attributes:
        results: one :class:`RunResult` per run. title: ``"<task> <shape> <model label>"``. shape: the pushed
        shape. animation, plot: the files written (or None). frames: frames in the animation.
    """

    results: list[RunResult]
    title: str
    shape: Shape
    animation: Path | None
    frames: int
    plot: Path | None

    @property
    def successes(self) -> int:
        """Runs that reached the goal."""
        return sum(r.success for r in self.results)


def run_job(
    task: Task,
    config: RunConfig,
    *,
    model: str = "deep",
    shape: str | None = None,
    checkpoint: str | Path | None = None,
    runs: int = 1,
    seed: int = 0,
    render: str | Path | None = None,
    plot: str | Path | None = None,
    callback: Callable[[int, StepEvent], None] | None = None,
    camera: CameraConfig | None = None,
) -> JobResult:
    """Run ``runs`` closed-loop runs of ``task`` and write the requested pictures.

    Args:
        task: the task (start, goal, obstacles, budget, tolerance).
        config: closed-loop settings; ``config.mppi.device`` is also where the model goes.
        model, shape, checkpoint: which dynamics model (see :func:`pushcontrol.reproduce.load_dynamics`).
        runs, seed: run ``i`` uses the MPPI seed derived from ``(seed, i)``.
        render: ``.gif``/``.mp4`` to record the runs to (fixed camera, DIRECT mode), the pushes in motion.
        plot: ``.png``/``.pdf``/``.svg`` for the top-down plot of the object's path.
        callback: called with ``(run index, event)`` after every planning step and push.
        camera: the recording's camera, frame rate and frames per push (:class:`CameraConfig`).
    """
    from contextlib import nullcontext

    from pushcontrol.navigation import task_field
    from pushcontrol.plotting import check_plot_path, plot_runs
    from pushcontrol.render import Recorder, check_animation_path
    from pushcontrol.reproduce import load_dynamics
    from pushdata.sim import PushSim

    render_path = check_animation_path(render) if render is not None else None
    plot_path = check_plot_path(plot) if plot is not None else None
    dynamics, label = load_dynamics(model, shape, checkpoint=checkpoint, device=config.mppi.device)
    pushed = dynamics.shape
    title = f"{task.name} {pushed.name} {label}"
    animation, frames = None, 0
    with PushSim(pushed) as sim:
        recording = Recorder(sim, task, camera, title=title) if render_path is not None else nullcontext()
        with recording as recorder:
            def on_step(index: int, event: StepEvent) -> None:
                if recorder is not None:
                    recorder.capture(event, run=index if runs > 1 else None)
                if callback is not None:
                    callback(index, event)

            results = run_series(task, dynamics, sim, config, runs=runs, seed=seed, callback=on_step,
                                 on_physics_step=recorder.on_physics_step if recorder is not None else None)
            if recorder is not None and render_path is not None:
                animation, frames = recorder.save(render_path), len(recorder.frames)
        workspace = (sim.config.workspace_low, sim.config.workspace_high)
    if plot_path is not None:
        navigation = config.navigation.field
        field = (task_field(task, pushed, navigation, sim.config.workspace)  # cached: the runs' own field
                 if task.obstacles and navigation is not None else None)
        plot_runs(results, task, pushed, plot_path, workspace=workspace, field=field)
    written = plot_path
    return JobResult(results=results, title=title, shape=pushed, animation=animation, frames=frames, plot=written)

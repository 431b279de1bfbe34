"""``pushctl control``: push a shape to a goal in closed loop with MPPI, and reproduce the paper's tables.

Examples::

    pushctl control tasks                                          # the registered tasks
    pushctl control run --task forward --shape U                   # the zoo's deep-U model, one run
    pushctl control run --task obstacle --shape M --model baseline --runs 5 --seed 0
    pushctl control run --task rotate --shape L --render rotate_L.gif --plot rotate_L.png
    pushctl control run --task forward --render forward.gif --fps 15 --frames-per-push 10
    pushctl control run --task my_task.toml --checkpoint checkpoints/deep-U --strategy round
    pushctl control bench --out results/ --overwrite               # Tables I-III: 3 x 3 x 2 cells x 5 runs
    pushctl reproduce --tasks forward --shapes U --runs 2          # the same command, shorter
    pushctl control scenes --scenes 30 --scene-seed 0 --out results/scenes   # random scenes behind obstacles
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from pushctl._checks import FIGURE_SUFFIXES, check_output_file, check_seed
from pushctl._errors import user_errors
from pushctl._progress import progress_bar
from pushctl._tables import print_table
from pushdata.errors import ConfigError

if TYPE_CHECKING:
    from pushcontrol.reproduce import RunRecord
    from pushcontrol.run import RunConfig, StepEvent
    from pushcontrol.scenes import SceneRecord

app = typer.Typer(help="Closed-loop MPPI pushing in the simulator; the paper's Tables I-III.", no_args_is_help=True)

_STRATEGY_HELP = "How MPPI treats the push point p: 'categorical' (default) or 'round' (the paper's rounding)."


def _set_threads(threads: int | None) -> None:
    """Limit torch's CPU threads (1 keeps planning times steady on a busy machine)."""
    if threads is not None:
        import torch

        from pushdata.errors import ConfigError

        if not 1 <= threads <= 1024:
            raise ConfigError(f"--threads {threads} must be an integer in [1, 1024].")
        torch.set_num_threads(threads)


MAX_SAMPLES = 200_000
"""Largest MPPI sample count K (the default is 3000; K x T pushes are predicted per planning step)."""
MAX_HORIZON = 50
MAX_START_NOISE_M = 0.1
"""Largest start-position noise std: the workspace is 0.5 m x 0.7 m."""
MAX_RUNS = 10_000


def _check_range(option: str, value: float | None, low: float, high: float, unit: str = "") -> None:
    if value is not None and not (math.isfinite(value) and low <= value <= high):
        raise ConfigError(f"{option} {value}{unit} is outside [{low}, {high}]{unit}.")


def _run_config(strategy: str, samples: int | None, horizon: int | None, lambda_: float | None, device: str,
                start_noise: float = 0.0, angle_noise: float = 0.0, tabulate: bool = False) -> RunConfig:
    """The library's defaults (:func:`pushcontrol.run.default_mppi_config`) with the options given."""
    from pushcontrol.run import RunConfig, default_mppi_config

    _check_range("--samples", samples, 1, MAX_SAMPLES)
    _check_range("--horizon", horizon, 1, MAX_HORIZON)
    _check_range("--start-noise", start_noise, 0.0, MAX_START_NOISE_M, unit=" m")
    _check_range("--angle-noise", angle_noise, 0.0, math.pi, unit=" rad")
    given = {"num_samples": samples, "horizon": horizon, "lambda_": lambda_}
    mppi = default_mppi_config(discrete_strategy=strategy, device=device,
                               **{k: v for k, v in given.items() if v is not None})
    return RunConfig(mppi=mppi, start_noise=(start_noise, angle_noise), tabulate=tabulate)


@app.command("tasks")
@user_errors
def tasks_command() -> None:
    """List the registered tasks (start, goal, obstacles, budget)."""
    from pushcontrol.tasks import get_task, list_tasks

    rows = []
    for name in list_tasks():
        task = get_task(name)
        rows.append((name, str([round(v, 3) for v in task.start]), str([round(v, 3) for v in task.goal]),
                     len(task.obstacles), task.max_steps, task.describe_tolerance(), task.description))
    print_table("tasks", ["name", "start [x, y, theta]", "goal", "obstacles", "max steps", "success within",
                          "summary"], rows)


@app.command("run")
@user_errors
def run_command(
    task: str = typer.Option("forward", "--task", "-t", help="A task name (see `pushctl control tasks`) or a "
                             ".toml/.json task file."),
    shape: str = typer.Option(None, "--shape", "-s", help="U, L, M or a shape file (default: U, or the "
                              "checkpoint's shape)."),
    model: str = typer.Option("deep", "--model", "-m", help="Zoo architecture: the model <model>-<shape> is used."),
    checkpoint: str = typer.Option(None, "--checkpoint", help="A checkpoint folder to use instead of the zoo model."),
    runs: int = typer.Option(1, help="Number of runs; run i uses the MPPI seed derived from (seed, i)."),
    seed: int = typer.Option(0, help="Seed of the series."),
    strategy: str = typer.Option("categorical", help=_STRATEGY_HELP),
    samples: int = typer.Option(None, help="MPPI samples K (default 3000)."),
    horizon: int = typer.Option(None, help="MPPI horizon T in pushes (default 4)."),
    lambda_: float = typer.Option(None, "--lambda", help="MPPI temperature lambda, cost units (default 0.01)."),
    start_noise: float = typer.Option(0.0, help="Std (m) of a Gaussian perturbation of the start position per run."),
    angle_noise: float = typer.Option(0.0, help="Std (rad) of a perturbation of the start angle per run."),
    render: Path = typer.Option(None, help="Record the runs as an animation (.gif, or .mp4 with imageio-ffmpeg)."),
    fps: float = typer.Option(10.0, help="--render: frames per second while a push is shown in motion."),
    frames_per_push: int = typer.Option(6, help="--render: frames of each push in motion (the rod moving, the "
                                        "object sliding) before its frame at rest; 0 shows only the frames at rest."),
    plot: Path = typer.Option(None, help="Write a top-down plot of the runs (.png, .pdf or .svg)."),
    device: str = typer.Option("cpu", help="torch device for the model and MPPI, e.g. cpu or cuda."),
    threads: int = typer.Option(1, help="torch CPU threads for planning."),
    tabulate: bool = typer.Option(False, help="Plan with an invariant model's (geo, pointnet) displacements "
                                  "tabulated over the action space: several times faster."),
    as_json: bool = typer.Option(False, "--json", help="Print the run results as JSON instead of the table."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress line per step."),
) -> None:
    """Push the shape to the task's goal: plan with MPPI from the measured state, push in PyBullet, repeat."""
    from pushcontrol.job import run_job
    from pushcontrol.render import ANIMATION_SUFFIXES, CameraConfig
    from pushcontrol.tasks import get_task

    check_seed(seed)
    _check_range("--runs", runs, 1, MAX_RUNS)
    if render is not None:
        check_output_file(render, ANIMATION_SUFFIXES, "an animation")
    if plot is not None:
        check_output_file(plot, FIGURE_SUFFIXES, "a plot")
    _set_threads(threads)
    config = _run_config(strategy, samples, horizon, lambda_, device, start_noise, angle_noise, tabulate)
    camera = CameraConfig(fps=fps, frames_per_push=frames_per_push)

    def on_step(index: int, event: StepEvent) -> None:
        if not quiet and event.action is not None:
            p, phi, length = event.action
            typer.echo(f"run {index + 1} step {event.step:3d}: distance {event.distance * 100:6.2f} cm, "
                       f"action p={int(p):3d} phi={phi:+.2f} rad l={length * 100:4.1f} cm, planning "
                       f"{event.planning_seconds * 1e3:5.0f} ms [{event.outcome}]", err=True)

    job = run_job(get_task(task), config, model=model, shape=shape, checkpoint=checkpoint, runs=runs, seed=seed,
                  render=render, plot=plot, callback=on_step, camera=camera)
    results, title = job.results, job.title
    if job.animation is not None:
        typer.echo(f"wrote {job.animation} ({job.frames} frames)", err=as_json)
    if job.plot is not None:
        typer.echo(f"wrote {job.plot}", err=as_json)
    if as_json:
        typer.echo(json.dumps([r.to_dict() for r in results], indent=2))
        return
    rows = [(i + 1, r.seed, r.steps, "yes" if r.success else "no", r.reason, r.final_error.distance * 100,
             r.final_error.position * 100, math.degrees(r.final_error.angle), r.null_pushes, r.mean_planning_ms)
            for i, r in enumerate(results)]
    print_table(f"{title} (success within {results[0].tolerance})", ["run", "seed", "steps", "success", "reason",
                "point error [cm]", "position error [cm]", "angle error [deg]", "null pushes",
                "planning [ms/step]"], rows)
    steps = [r.steps for r in results if r.success]
    mean_steps = f"{sum(steps) / len(steps):.2f} steps on average over the successful runs" if steps else "no success"
    typer.echo(f"{title}: {job.successes}/{len(results)} runs reached the goal; {mean_steps}")


@app.command("bench")
@user_errors
def bench_command(
    tasks: str = typer.Option("forward,rotate,obstacle", help="Comma-separated task names or files."),
    shapes: str = typer.Option("U,L,M", help="Comma-separated shapes (zoo models <model>-<shape> must exist)."),
    models: str = typer.Option("baseline,deep", help="Comma-separated zoo architectures."),
    runs: int = typer.Option(5, help="Runs per cell (the paper: 5)."),
    seed: int = typer.Option(0, help="Seed: run i of every cell uses the MPPI seed derived from (seed, i)."),
    strategy: str = typer.Option("categorical", help=_STRATEGY_HELP),
    samples: int = typer.Option(None, help="MPPI samples K (default 3000)."),
    horizon: int = typer.Option(None, help="MPPI horizon T in pushes (default 4)."),
    lambda_: float = typer.Option(None, "--lambda", help="MPPI temperature lambda, cost units (default 0.01)."),
    device: str = typer.Option("cpu", help="torch device, e.g. cpu or cuda."),
    threads: int = typer.Option(1, help="torch CPU threads for planning."),
    tabulate: bool = typer.Option(False, help="Plan with an invariant model's (geo, pointnet) displacements "
                                  "tabulated over the action space: several times faster."),
    out: Path = typer.Option(Path("results"), "--out", "-o", help="Folder for reproduce.md / .csv / .json / .png."),
    overwrite: bool = typer.Option(False, help="Replace the results of an earlier benchmark in --out."),
) -> None:
    """Reproduce Tables I-III: every task x shape x model, several runs; Markdown, CSV and a figure beside the
    paper's."""
    from pushcontrol.reproduce import MODEL_COLUMNS, ReproduceConfig, reproduce

    check_seed(seed)
    _check_range("--runs", runs, 1, MAX_RUNS)
    _set_threads(threads)
    config = ReproduceConfig(tasks=_split(tasks), shapes=_split(shapes), models=_split(models), runs=runs, seed=seed,
                             run=_run_config(strategy, samples, horizon, lambda_, device, tabulate=tabulate))
    total = len(config.tasks) * len(config.shapes) * len(config.models) * config.runs
    with progress_bar("closed-loop runs") as bar:  # shown with the first finished run, after the grid was checked
        def on_run(record: RunRecord) -> None:
            if not bar.started:
                bar.start(total)
            outcome = f"{record.steps} steps" if record.success else record.reason
            bar.advance(info=f"{record.task} {record.shape} {record.model} run {record.run + 1}: {outcome}")

        result = reproduce(config, out, progress=on_run, overwrite=overwrite)
    rows = [(c.task, c.shape, MODEL_COLUMNS.get(c.model, c.model), c.success_text, c.mean_steps, c.paper_steps,
             c.mean_planning_ms) for c in result.cells]
    print_table("closed-loop MPPI beside the paper", ["task", "shape", "model", "success", "mean steps",
                                                      "paper steps", "planning [ms/step]"], rows)
    for path in result.files.values():
        typer.echo(f"wrote {path}")
    typer.echo(f"{result.successes}/{len(result.records)} runs reached the goal in {result.wall_seconds:.0f} s")


@app.command("scenes")
@user_errors
def scenes_command(
    scenes: int = typer.Option(30, help="Random scenes per shape (the goal behind 1-4 boxes, checked solvable)."),
    scene_seed: int = typer.Option(0, help="Seed of the scene series (scene i: SeedSequence([seed, i]))."),
    shapes: str = typer.Option("U,L,M", help="Comma-separated shapes (zoo models <model>-<shape> must exist)."),
    models: str = typer.Option("deep", help="Comma-separated zoo architectures."),
    threads: int = typer.Option(1, help="torch CPU threads for planning."),
    tabulate: bool = typer.Option(False, help="Plan with an invariant model's (geo, pointnet) displacements "
                                  "tabulated over the action space: several times faster."),
    out: Path = typer.Option(Path("results/scenes"), "--out", "-o", help="Folder for scenes.md/.csv/.json/.png."),
) -> None:
    """Benchmark on seeded random scenes: success, steps and planning time per shape and model, and a figure."""
    from pushcontrol.run import RunConfig
    from pushcontrol.scenes import run_scenes, summarize_scenes, write_scene_results

    check_seed(scene_seed)
    _check_range("--scenes", scenes, 1, MAX_RUNS)
    _set_threads(threads)
    shape_names, model_names = _split(shapes), _split(models)
    total = scenes * len(shape_names) * len(model_names)
    with progress_bar("random scenes") as bar:
        def on_run(record: SceneRecord) -> None:
            if not bar.started:
                bar.start(total)
            outcome = f"{record.steps} steps" if record.success else record.reason
            bar.advance(info=f"{record.model}-{record.shape} scene {record.scene}: {outcome}")

        run = RunConfig(tabulate=True) if tabulate else None
        records, kept = run_scenes(shape_names, model_names, scenes, scene_seed, run=run, progress=on_run)
    header = f"`pushctl control scenes --scenes {scenes} --scene-seed {scene_seed} --shapes {shapes} --models {models}`"
    paths = write_scene_results(records, kept, out, header=header)
    rows = [(r["shape"], r["model"], f"{r['successes']}/{r['runs']}", r["mean_steps"], r["mean_planning_ms"],
             r["null_pushes"], r["recoveries"]) for r in summarize_scenes(records)]
    print_table("random scenes", ["shape", "model", "success", "mean steps", "planning [ms/step]", "null pushes",
                                  "recoveries"], rows)
    for path in paths.values():
        typer.echo(f"wrote {path}")


def _split(text: str) -> tuple[str, ...]:
    return tuple(part.strip() for part in text.split(",") if part.strip())

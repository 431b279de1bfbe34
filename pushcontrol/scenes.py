"""Seeded random scenes whose goal lies behind obstacles, checked solvable with the cost-to-go, and their benchmark.

:func:`random_scene` draws scene ``index`` of a series from ``SeedSequence([seed, index])`` (the same scene
for the same ``(seed, index, shape, config)``, however many are drawn):

1. start and goal on opposite sides of the workspace's middle (``y`` below ``-SceneConfig.half_gap`` and
   above ``+half_gap``, ``x`` anywhere in ``SceneConfig.x_range``), headings uniform in
   ``+-SceneConfig.max_heading``; which side the start is on is drawn too;
2. a *separating* box across the segment from start to goal (centre near its middle, long side
   ``SceneConfig.wall_length`` roughly across it), then 0-3 more boxes anywhere (1-4 in all);
3. kept only if the task is valid (:class:`~pushdata.tasks.Task`), the shape at start and goal clears every
   box by the planner's margin, the obstacles really are in the way (the field's detour at the start is at
   least ``SceneConfig.min_detour``) and the start is connected to the goal in the cost-to-go at the field's
   full margin (:meth:`~pushcontrol.field.CostToGo.reachable`); otherwise redrawn (up to ``max_tries``).

:func:`run_scenes` runs every shape x model on the same number of scenes (one closed-loop run each) and
:func:`write_scene_results` writes ``scenes.md``, ``scenes.csv``, ``scenes.json`` and ``scenes.png`` (success,
steps and planning time per shape and model; and the first scenes' paths over their fields).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pushcontrol.field import CostToGo, FieldConfig, build_field
from pushcontrol.navigation import task_field
from pushcontrol.run import RunConfig, RunResult, run_seed, run_task
from pushdata.errors import ConfigError, TaskError
from pushdata.shapes import Shape
from pushdata.sim.scene import Box, Workspace
from pushdata.tasks import DEFAULT_WORKSPACE, Task

__all__ = ["SceneConfig", "random_scene", "random_scenes", "SceneRecord", "run_scenes", "write_scene_results",
           "summarize_scenes"]


@dataclass(frozen=True)
class SceneConfig:
    """How random scenes are drawn (lengths in m, angles in rad).

    Args:
        min_boxes, max_boxes: obstacles per scene (the separating box included), 1..4 by default.
        x_range: range of the start and goal ``x``.
        y_range: range of ``|y|`` of the start and goal.
        max_heading: start and goal headings are uniform in ``[-max_heading, max_heading]``.
        wall_length: range of the separating box's long side.
        wall_width: range of its short side.
        box_size: range of the other boxes' sides.
        clearance: the shape at start and goal keeps at least this distance from every box.
        min_detour: the obstacles must lengthen the way by at least this much (m of cost-to-go).
        max_steps: the scenes' push budget. max_tries: draws per scene before giving up.
    """

    min_boxes: int = 1
    max_boxes: int = 4
    x_range: tuple[float, float] = (0.40, 0.65)
    y_range: tuple[float, float] = (0.16, 0.25)
    max_heading: float = math.pi / 2
    wall_length: tuple[float, float] = (0.10, 0.25)
    wall_width: tuple[float, float] = (0.04, 0.08)
    box_size: tuple[float, float] = (0.04, 0.10)
    clearance: float = 0.04
    min_detour: float = 0.02
    max_steps: int = 100
    max_tries: int = 200

    def __post_init__(self) -> None:
        if not (isinstance(self.min_boxes, int) and isinstance(self.max_boxes, int)
                and 1 <= self.min_boxes <= self.max_boxes <= 8):
            raise ConfigError(f"SceneConfig: boxes {self.min_boxes}..{self.max_boxes} must satisfy "
                              "1 <= min_boxes <= max_boxes <= 8.")
        for key in ("x_range", "y_range", "wall_length", "wall_width", "box_size"):
            low, high = (float(v) for v in getattr(self, key))
            if not (math.isfinite(low) and math.isfinite(high) and 0.0 <= low <= high):
                raise ConfigError(f"SceneConfig.{key}={getattr(self, key)!r} must be (low, high) with "
                                  "0 <= low <= high.")
            object.__setattr__(self, key, (low, high))


def random_scene(shape: Shape, seed: int, index: int, config: SceneConfig | None = None, *,
                 field: FieldConfig | None = None, workspace: Workspace | None = None) -> Task:
    """Scene ``index`` of the series ``seed`` for ``shape`` (see the module docstring).

    Raises:
        TaskError: no solvable scene in ``config.max_tries`` draws.
    """
    config = config if config is not None else SceneConfig()
    field = field if field is not None else FieldConfig()
    region = workspace if workspace is not None else DEFAULT_WORKSPACE
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), int(index)]))
    for _ in range(config.max_tries):
        task = _draw(rng, config, f"scene-{seed}-{index}")
        if task is None or not _clear(task, shape, config.clearance):
            continue
        cost_to_go = build_field(task, shape, field, workspace=region)  # the full margins only: one build a draw
        if not cost_to_go.reachable(task.start):
            continue  # connected only with a smaller margin than the field's: too tight for a benchmark
        if _detour(cost_to_go, task) < config.min_detour:
            continue
        return task
    raise TaskError(f"no solvable scene {index} of seed {seed} for shape {shape.name!r} in {config.max_tries} "
                    "draws; loosen the SceneConfig (fewer or smaller boxes).")


def random_scenes(shape: Shape, count: int, seed: int = 0, config: SceneConfig | None = None, *,
                  field: FieldConfig | None = None) -> list[Task]:
    """Scenes ``0 .. count - 1`` of the series ``seed`` (:func:`random_scene`)."""
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ConfigError(f"count={count!r} must be a positive integer.")
    return [random_scene(shape, seed, i, config, field=field) for i in range(count)]


@dataclass(frozen=True)
class SceneRecord:
    """One closed-loop run on one scene."""

    shape: str
    model: str
    scene: int
    success: bool
    reason: str
    steps: int
    mean_planning_ms: float
    null_pushes: int
    recoveries: int
    field_seconds: float
    position_error: float
    angle_error: float


def run_scenes(shapes: Sequence[str], models: Sequence[str], count: int, seed: int = 0, *,
               run: RunConfig | None = None, scene: SceneConfig | None = None,
               load_model: Callable[[str, str], Any] | None = None,
               progress: Callable[[SceneRecord], None] | None = None,
               keep: int = 4) -> tuple[list[SceneRecord], dict[str, list[tuple[Task, RunResult, CostToGo]]]]:
    """One closed-loop run per scene, shape and model.

    Args:
        shapes: shape names (each needs a model ``<model>-<shape>`` from ``load_model``).
        models: model names.
        count: scenes per shape.
        seed: the scene series (:func:`random_scene`); run ``i`` uses the MPPI seed ``run_seed(seed, i)``.
        run: closed-loop settings.
        scene: how scenes are drawn.
        load_model: ``(model, shape) -> dynamics``; the zoo's by default.
        progress: called with every finished :class:`SceneRecord`.
        keep: how many scenes per shape and model to return with their results and fields (for plots).

    Returns:
        The records and, per ``"<model>-<shape>"``, the first ``keep`` ``(task, result, field)``.
    """
    from pushcontrol.reproduce import load_dynamics
    from pushdata.shapes import get_shape
    from pushdata.sim import PushSim

    run = run if run is not None else RunConfig()
    field_config = run.navigation.field if run.navigation.field is not None else FieldConfig()
    loader = load_model if load_model is not None else (lambda m, s: load_dynamics(m, s)[0])
    records: list[SceneRecord] = []
    kept: dict[str, list[tuple[Task, RunResult, CostToGo]]] = {}
    for shape_name in shapes:
        shape = get_shape(shape_name)
        tasks = random_scenes(shape, count, seed, scene, field=field_config)
        with PushSim(shape) as sim:
            workspace = sim.config.workspace
            dynamics_of = {model_name: loader(model_name, shape_name) for model_name in models}
            for i, task in enumerate(tasks):
                cost_to_go = task_field(task, shape, field_config, workspace)  # once per scene, for every model
                field_seconds = cost_to_go.build_seconds
                for model_name, dynamics in dynamics_of.items():
                    config = dataclasses.replace(run, mppi=dataclasses.replace(run.mppi, seed=run_seed(seed, i)))
                    result = run_task(task, dynamics, sim, config)
                    record = SceneRecord(shape_name, model_name, i, result.success, result.reason, result.steps,
                                         result.mean_planning_ms, result.null_pushes, result.recoveries,
                                         field_seconds, result.final_error.position,
                                         math.degrees(result.final_error.angle))
                    records.append(record)
                    if i < keep:
                        kept.setdefault(f"{model_name}-{shape_name}", []).append((task, result, cost_to_go))
                    if progress is not None:
                        progress(record)
    records.sort(key=lambda r: (shapes.index(r.shape), models.index(r.model), r.scene))
    return records, kept


def summarize_scenes(records: Sequence[SceneRecord]) -> list[dict[str, Any]]:
    """Per shape and model: runs, successes, mean steps (successful runs), planning ms/step, field build s."""
    rows = []
    for key in dict.fromkeys((r.shape, r.model) for r in records):
        group = [r for r in records if (r.shape, r.model) == key]
        won = [r for r in group if r.success]
        builds = [r.field_seconds for r in group if r.field_seconds > 0]
        rows.append({
            "shape": key[0], "model": key[1], "runs": len(group), "successes": len(won),
            "success_rate": len(won) / len(group),
            "mean_steps": float(np.mean([r.steps for r in won])) if won else math.nan,
            "mean_planning_ms": float(np.nanmean([r.mean_planning_ms for r in group])),
            "null_pushes": sum(r.null_pushes for r in group), "recoveries": sum(r.recoveries for r in group),
            "field_build_s": float(np.mean(builds)) if builds else math.nan,
            "failures": ", ".join(f"{r.scene}:{r.reason}" for r in group if not r.success),
        })
    return rows


def write_scene_results(records: Sequence[SceneRecord],
                        kept: dict[str, list[tuple[Task, RunResult, CostToGo]]], out_dir: str | Path,
                        *, header: str = "") -> dict[str, Path]:
    """Write ``scenes.md`` / ``.csv`` / ``.json`` / ``.png`` into ``out_dir``; returns the paths by kind."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows = summarize_scenes(records)
    lines = [header, "", "| shape | model | success | mean steps | planning [ms/step] | null pushes | recoveries |"
             " field build [s] | failed scenes |", "|:---|:---|---:|---:|---:|---:|---:|---:|:---|"]
    for row in rows:
        lines.append(f"| {row['shape']} | {row['model']} | {row['successes']}/{row['runs']} | "
                     f"{row['mean_steps']:.2f} | {row['mean_planning_ms']:.0f} | {row['null_pushes']} | "
                     f"{row['recoveries']} | {row['field_build_s']:.2f} | {row['failures'] or '-'} |")
    paths = {"md": out / "scenes.md", "csv": out / "scenes.csv", "json": out / "scenes.json",
             "png": out / "scenes.png"}
    paths["md"].write_text("\n".join(lines).lstrip() + "\n", encoding="utf-8")
    with paths["csv"].open("w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(asdict(records[0])))
        writer.writeheader()
        writer.writerows(asdict(r) for r in records)
    paths["json"].write_text(json.dumps({"summary": rows, "runs": [asdict(r) for r in records]}, indent=2) + "\n",
                             encoding="utf-8")
    plot_scenes(rows, kept).savefig(paths["png"], dpi=110)
    return paths


def plot_scenes(rows: Sequence[dict[str, Any]], kept: dict[str, list[tuple[Task, RunResult, CostToGo]]]) -> Any:
    """Success and steps per shape and model (left), and the first scenes' paths over their fields."""
    from matplotlib.figure import Figure

    from pushcontrol.plotting import plot_runs
    from pushdata.shapes import get_shape

    examples = [(key, item) for key, items in kept.items() for item in items[:2]][:6]
    columns = 1 + max(1, math.ceil(len(examples) / 2))
    fig = Figure(figsize=(4.2 * columns, 8.4))
    grid = fig.add_gridspec(2, columns)
    ax = fig.add_subplot(grid[0, 0])
    labels = [f"{r['model']}-{r['shape']}" for r in rows]
    ax.bar(labels, [100 * r["success_rate"] for r in rows], color="#1f4e9c")
    for k, r in enumerate(rows):
        ax.text(k, 100 * r["success_rate"] + 1, f"{r['successes']}/{r['runs']}", ha="center", fontsize=8)
    ax.set_ylim(0, 110)
    ax.set_ylabel("success [%]")
    ax.set_title("random scenes")
    ax2 = fig.add_subplot(grid[1, 0])
    ax2.bar(labels, [r["mean_steps"] for r in rows], color="#16a085")
    ax2.set_ylabel("mean steps (successful runs)")
    for k, (key, (task, result, cost_to_go)) in enumerate(examples):
        axk = fig.add_subplot(grid[k % 2, 1 + k // 2])
        plot_runs(result, task, get_shape(key.split("-", 1)[1]), ax=axk, field=cost_to_go,
                  title=f"{key} {task.name}: {'ok' if result.success else result.reason}")
    fig.tight_layout()
    return fig


# ---------------------------------------------------------------------- internals
def _draw(rng: np.random.Generator, config: SceneConfig, name: str) -> Task | None:
    side = 1.0 if rng.random() < 0.5 else -1.0
    start = (rng.uniform(*config.x_range), -side * rng.uniform(*config.y_range),
             rng.uniform(-config.max_heading, config.max_heading))
    goal = (rng.uniform(*config.x_range), side * rng.uniform(*config.y_range),
            rng.uniform(-config.max_heading, config.max_heading))
    a, b = np.array(start[:2]), np.array(goal[:2])
    along = b - a
    centre = a + rng.uniform(0.4, 0.6) * along + rng.normal(0.0, 0.02, 2)
    across = math.atan2(along[1], along[0]) + math.pi / 2 + rng.uniform(-0.3, 0.3)
    boxes = [Box(centre=tuple(centre), size=(rng.uniform(*config.wall_length), rng.uniform(*config.wall_width)),
                 yaw=across)]
    low, high = np.array(DEFAULT_WORKSPACE.low), np.array(DEFAULT_WORKSPACE.high)
    for _ in range(int(rng.integers(config.min_boxes, config.max_boxes + 1)) - 1):
        boxes.append(Box(centre=tuple(rng.uniform(low, high)), size=tuple(rng.uniform(*config.box_size, 2)),
                         yaw=rng.uniform(-math.pi / 2, math.pi / 2)))
    try:
        return Task(name=name, start=start, goal=goal, obstacles=tuple(boxes), max_steps=config.max_steps,
                    description="random scene: the goal behind obstacles")
    except TaskError:
        return None


def _clear(task: Task, shape: Shape, clearance: float) -> bool:
    try:
        grown = dataclasses.replace(task, obstacles=tuple(b.inflated(clearance) for b in task.obstacles))
        grown.check_shape(shape)
    except TaskError:
        return False
    return True


def _detour(cost_to_go: CostToGo, task: Task) -> float:
    import torch

    return float(cost_to_go.detour_torch(torch.tensor([task.start], dtype=torch.float64))[0])

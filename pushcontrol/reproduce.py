"""Reproducing Tables I-III of the paper: every task x shape x model, several closed-loop runs each.

:func:`reproduce` runs :func:`~pushcontrol.run.run_series` for every cell of a :class:`ReproduceConfig` grid
(by default the paper's: tasks ``forward``, ``rotate``, ``obstacle`` x shapes U, L, M x models ``baseline``,
``deep`` from the pretrained zoo x 5 runs), in the real simulator, and writes to an output folder:

- ``reproduce.md``: the three tables in the paper's layout (rows U / L / Block M, columns Baseline / Point
  Cloud): our mean steps over the successful runs beside the paper's, the success count ``k/N`` and the mean
  planning time per step; then every cell where we need more steps than the paper or fail more than one run
  in five;
- ``reproduce.csv``: one row per cell (the tables in long form, with the paper's numbers);
- ``reproduce_runs.csv``: one row per run (seed, success, reason, steps, final errors, timings);
- ``reproduce.json``: the configuration, the cells and the runs;
- ``reproduce.png``: steps per cell beside the paper's (:func:`pushcontrol.bench_plot.plot_bench`).

A folder that already holds any of these files is refused before any work unless ``overwrite`` is given.

Run ``i`` of every cell uses the MPPI seed ``run_seed(seed, i)``, so a cell's result depends only on the
configuration. The paper's ``baseline`` is its shallow MLP, ``deep`` its "point cloud" network.
"""

from __future__ import annotations

import csv
import json
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pushcontrol.bench_plot import plot_bench
from pushcontrol.errors import TaskError
from pushcontrol.run import RunConfig, RunResult, run_series
from pushcontrol.tasks import get_task
from pushdata.config import check_config_keys
from pushdata.errors import ConfigError

__all__ = [
    "PAPER_STEPS",
    "PAPER_TITLES",
    "MODEL_COLUMNS",
    "ReproduceConfig",
    "RunRecord",
    "CellSummary",
    "ReproduceResult",
    "reproduce",
    "summarize",
    "markdown_tables",
    "write_results",
    "load_dynamics",
    "RESULT_FILES",
    "check_results_folder",
]

PAPER_STEPS: dict[str, dict[str, dict[str, float]]] = {
    "forward": {"U": {"baseline": 3.0, "deep": 3.0}, "L": {"baseline": 8.2, "deep": 5.8},
                "M": {"baseline": 9.2, "deep": 7.0}},
    "rotate": {"U": {"baseline": 18.0, "deep": 14.6}, "L": {"baseline": 17.0, "deep": 16.2},
               "M": {"baseline": 17.4, "deep": 18.0}},
    "obstacle": {"U": {"baseline": 41.0, "deep": 35.0}, "L": {"baseline": 47.4, "deep": 32.0},
                 "M": {"baseline": 41.4, "deep": 37.6}},
}
"""Mean steps over 5 runs reported in the paper, ``PAPER_STEPS[task][shape][model]`` (Tables I, II, III)."""
PAPER_TITLES = {
    "forward": "Table I: steps taken to complete the object pushing task",
    "rotate": "Table II: steps taken to complete the object rotating task",
    "obstacle": "Table III: steps taken to complete the object pushing amid obstacles task",
}
"""The paper's table for each task."""
MODEL_COLUMNS = {"baseline": "Baseline", "deep": "Point Cloud"}
"""The paper's column name for each model."""
_SHAPE_ROWS = {"U": "U shape", "L": "L shape", "M": "Block M"}
RESULT_FILES = {"markdown": "reproduce.md", "cells_csv": "reproduce.csv", "runs_csv": "reproduce_runs.csv",
                "json": "reproduce.json", "figure": "reproduce.png"}
"""The files :func:`write_results` writes into the output folder, by role."""
_MIN_SUCCESS_SHARE = 0.8  # the target: at least 4 of 5 runs succeed


@dataclass(frozen=True)
class ReproduceConfig:
    """The grid :func:`reproduce` runs.

    Args:
        tasks: task names or task files (see :func:`~pushcontrol.tasks.get_task`).
        shapes: shape names; zoo model ``"<model>-<shape>"`` must exist for each model.
        models: zoo model names (``"baseline"``, ``"deep"``).
        runs: runs per cell.
        seed: seed of every cell's series (run ``i`` uses ``run_seed(seed, i)``).
        run: closed-loop settings shared by all cells.
    """

    tasks: tuple[str, ...] = ("forward", "rotate", "obstacle")
    shapes: tuple[str, ...] = ("U", "L", "M")
    models: tuple[str, ...] = ("baseline", "deep")
    runs: int = 5
    seed: int = 0
    run: RunConfig = field(default_factory=RunConfig)

    def __post_init__(self) -> None:
        for name in ("tasks", "shapes", "models"):
            values = getattr(self, name)
            values = (values,) if isinstance(values, str) else tuple(str(v) for v in values)
            if not values:
                raise ConfigError(f"ReproduceConfig.{name} is empty; name at least one.")
            if len(set(values)) != len(values):
                raise ConfigError(f"ReproduceConfig.{name}={list(values)} names something twice.")
            object.__setattr__(self, name, values)
        if isinstance(self.runs, bool) or not isinstance(self.runs, (int, np.integer)) or not 1 <= self.runs <= 1000:
            raise ConfigError(f"ReproduceConfig.runs={self.runs!r} must be an integer in [1, 1000].")

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON dict."""
        return {"tasks": list(self.tasks), "shapes": list(self.shapes), "models": list(self.models),
                "runs": int(self.runs), "seed": int(self.seed), "run": self.run.to_dict()}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ReproduceConfig:
        """Inverse of :meth:`to_dict`."""
        check_config_keys(cls, data)
        kwargs = dict(data)
        if "run" in kwargs:
            kwargs["run"] = RunConfig.from_dict(kwargs["run"])
        return cls(**kwargs)


@dataclass(frozen=True)
class RunRecord:
    """One run of one cell (the rows of ``reproduce_runs.csv``); distances in m, angles in rad."""

    task: str
    shape: str
    model: str
    run: int
    seed: int
    success: bool
    reason: str
    steps: int
    refused: int
    collisions: int
    final_distance: float
    final_position_error: float
    final_angle_error: float
    planning_ms_per_step: float
    sim_seconds: float

    @classmethod
    def from_result(cls, result: RunResult, model: str, run: int) -> RunRecord:
        """The record of a :class:`RunResult`."""
        error = result.final_error
        return cls(result.task, result.shape, model, run, result.seed, result.success, result.reason,
                   result.steps, result.refused, result.collisions, error.distance, error.position, error.angle,
                   result.mean_planning_ms, result.sim_seconds)


@dataclass(frozen=True)
class CellSummary:
    """One cell of a table: a task, a shape and a model over its runs (the rows of ``reproduce.csv``).

    Attributes:
        mean_steps: mean steps over the successful runs (NaN if none succeeded), like the paper.
        std_steps: their standard deviation. successes / runs: the success count ``k/N``.
        mean_planning_ms: mean MPPI time per step over all runs (ms).
        paper_steps: the paper's number for this cell (NaN where the paper has none).
    """

    task: str
    shape: str
    model: str
    runs: int
    successes: int
    mean_steps: float
    std_steps: float
    mean_planning_ms: float
    paper_steps: float

    @property
    def success_text(self) -> str:
        """``"k/N"``."""
        return f"{self.successes}/{self.runs}"


@dataclass(frozen=True)
class ReproduceResult:
    """What :func:`reproduce` returns: every run, every cell, the files written and the wall time (s)."""

    config: ReproduceConfig
    records: list[RunRecord]
    cells: list[CellSummary]
    files: dict[str, Path]
    wall_seconds: float

    @property
    def successes(self) -> int:
        """Successful runs in all."""
        return sum(r.success for r in self.records)


def reproduce(
    config: ReproduceConfig | None = None,
    out_dir: str | Path | None = "results",
    *,
    progress: Callable[[RunRecord], None] | None = None,
    load_model: Callable[[str, str], Any] | None = None,
    overwrite: bool = False,
) -> ReproduceResult:
    """Run the grid of ``config`` in the simulator and write the tables (see the module docstring).

    Args:
        config: the grid and the closed-loop settings.
        out_dir: folder for the files (created); ``None`` writes nothing.
        progress: called with each :class:`RunRecord` as soon as its run ends.
        load_model: ``(model, shape) -> dynamics model``; default: :func:`pushmodels.load_pretrained`
            ``("<model>-<shape>")`` on ``config.run.mppi.device``.
        overwrite: replace the result files of an earlier run in ``out_dir`` (else they are refused).

    Returns:
        The :class:`ReproduceResult`.

    Raises:
        TaskError: an unknown task, a task the shape does not fit, or ``out_dir`` holds earlier results (and
            ``overwrite`` is off). CheckpointError: a missing zoo model.
    """
    from pushdata.shapes import get_shape
    from pushdata.sim import PushSim

    config = config if config is not None else ReproduceConfig()
    if out_dir is not None:
        check_results_folder(out_dir, overwrite=overwrite)
    loader = load_model if load_model is not None else _zoo_loader(config.run.mppi.device)
    tasks = [get_task(name) for name in config.tasks]
    shapes = [get_shape(name) for name in config.shapes]
    for shape in shapes:
        for task in tasks:
            task.check_shape(shape)
    models = {(m, s.name): loader(m, s.name) for s in shapes for m in config.models}  # fail early: all exist
    started = time.perf_counter()
    records: list[RunRecord] = []
    for shape in shapes:
        with PushSim(shape) as sim:
            for model_name in config.models:
                for task in tasks:
                    results = run_series(task, models[(model_name, shape.name)], sim, config.run, runs=config.runs,
                                         seed=config.seed)
                    for index, result in enumerate(results):
                        record = RunRecord.from_result(result, model_name, index)
                        records.append(record)
                        if progress is not None:
                            progress(record)
    wall = time.perf_counter() - started
    cells = summarize(records)
    files = write_results(config, records, cells, out_dir, wall_seconds=wall) if out_dir is not None else {}
    return ReproduceResult(config, records, cells, files, wall)


def check_results_folder(out_dir: str | Path, *, overwrite: bool = False) -> Path:
    """Raise :class:`TaskError` unless ``out_dir`` may receive the result files; creates nothing.

    A file in the way, or (without ``overwrite``) any of :data:`RESULT_FILES` already there, is refused.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise TaskError(f"--out {str(out)!r} is a file; give a folder for the result tables.")
    earlier = [name for name in RESULT_FILES.values() if (out / name).exists()]
    if earlier and not overwrite:
        raise TaskError(f"--out {str(out)!r} already holds earlier results ({', '.join(earlier)}); pass "
                        "--overwrite to replace them or choose another folder.")
    return out


def summarize(records: list[RunRecord]) -> list[CellSummary]:
    """One :class:`CellSummary` per (task, shape, model), in the order the cells first appear."""
    groups: dict[tuple[str, str, str], list[RunRecord]] = {}
    for record in records:
        groups.setdefault((record.task, record.shape, record.model), []).append(record)
    cells = []
    for (task, shape, model), runs in groups.items():
        steps = np.array([r.steps for r in runs if r.success], dtype=float)
        planning = np.array([r.planning_ms_per_step for r in runs], dtype=float)
        cells.append(CellSummary(
            task, shape, model, len(runs), int(len(steps)),
            float(steps.mean()) if len(steps) else math.nan, float(steps.std()) if len(steps) else math.nan,
            float(np.nanmean(planning)) if np.isfinite(planning).any() else math.nan,
            PAPER_STEPS.get(task, {}).get(shape, {}).get(model, math.nan),
        ))
    return cells


def markdown_tables(cells: list[CellSummary], *, header: str = "") -> str:
    """The cells as Markdown: one table per task in the paper's layout, then the shortfalls.

    Each table has a row per shape and, per model, the columns: our mean steps (over successful runs),
    the paper's, the success count ``k/N`` and the mean planning time per step (ms).
    """
    lines = [header.rstrip(), ""] if header else []
    tasks = list(dict.fromkeys(c.task for c in cells))
    by_key = {(c.task, c.shape, c.model): c for c in cells}
    for task in tasks:
        shapes = _paper_order([c.shape for c in cells if c.task == task], list(_SHAPE_ROWS))
        models = _paper_order([c.model for c in cells if c.task == task], list(MODEL_COLUMNS))
        lines.append(f"### {PAPER_TITLES.get(task, f'Steps taken to complete the task {task!r}')}")
        lines.append("")
        columns = ["Shape"]
        for model in models:
            name = MODEL_COLUMNS.get(model, model)
            columns += [f"{name}: steps", f"{name}: paper", f"{name}: success", f"{name}: ms/step"]
        lines.append("| " + " | ".join(columns) + " |")
        lines.append("|" + "|".join([":---"] + ["---:"] * (len(columns) - 1)) + "|")
        for shape in shapes:
            row = [_SHAPE_ROWS.get(shape, shape)]
            for model in models:
                cell = by_key.get((task, shape, model))
                if cell is None:
                    row += ["-"] * 4
                    continue
                row += [_number(cell.mean_steps), _number(cell.paper_steps), cell.success_text,
                        _number(cell.mean_planning_ms, 0)]
            lines.append("| " + " | ".join(row) + " |")
        lines.append("")
    lines.append("### Where we fall short")
    lines.append("")
    short = []
    for cell in cells:
        name = f"{cell.task} / {_SHAPE_ROWS.get(cell.shape, cell.shape)} / {MODEL_COLUMNS.get(cell.model, cell.model)}"
        if cell.successes < _MIN_SUCCESS_SHARE * cell.runs:
            short.append(f"- {name}: only {cell.success_text} runs reached the goal.")
        if math.isfinite(cell.paper_steps) and math.isfinite(cell.mean_steps) and cell.mean_steps > cell.paper_steps:
            short.append(f"- {name}: {cell.mean_steps:.2f} steps on average, the paper needs {cell.paper_steps:.2f}.")
    lines += short or ["- nowhere: every cell succeeds in at least 4 of 5 runs and needs no more steps than the paper."]
    return "\n".join(lines) + "\n"


def write_results(
    config: ReproduceConfig,
    records: list[RunRecord],
    cells: list[CellSummary],
    out_dir: str | Path,
    *,
    wall_seconds: float = math.nan,
) -> dict[str, Path]:
    """Write ``reproduce.md``, ``reproduce.csv``, ``reproduce_runs.csv``, ``reproduce.json`` and the figure
    ``reproduce.png`` to ``out_dir`` (replacing earlier ones: :func:`reproduce` checks first).

    Returns:
        ``{"markdown": ..., "cells_csv": ..., "runs_csv": ..., "json": ..., "figure": ...}`` paths.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    import torch

    mppi = config.run.mppi
    successes = sum(r.success for r in records)
    threads = torch.get_num_threads()
    limit = config.run.max_push_length
    push_limit = f"{limit * 100:g} cm" if limit is not None else "the simulator's bound (10 cm by default)"
    header = (
        "## Closed-loop MPPI in the simulator, beside the paper's Tables I-III\n\n"
        f"{len(records)} runs ({config.runs} per cell, seed {config.seed}): {successes}/{len(records)} reached the "
        f"goal in {wall_seconds:.0f} s of wall time. Steps are averaged over the successful runs, as in the "
        f"paper. MPPI: K={mppi.num_samples}, T={mppi.horizon}, lambda={mppi.lambda_}, "
        f"sigma={list(mppi.noise_sigma)}, strategy {mppi.discrete_strategy!r}, device {mppi.device!r}, "
        f"{threads} torch thread(s); pushes up to {push_limit}; obstacle margin "
        f"{config.run.weights.obstacle_margin * 100:g} cm, obstacles "
        f"{'physical' if config.run.physical_obstacles else 'virtual'}. (MPPI's float sums, and so the runs, "
        "can differ with the number of threads.)"
    )
    paths = {role: out / name for role, name in RESULT_FILES.items()}
    paths["markdown"].write_text(markdown_tables(cells, header=header), encoding="utf-8")
    _write_csv(paths["cells_csv"], [asdict(c) | {"success": c.success_text} for c in cells])
    _write_csv(paths["runs_csv"], [asdict(r) for r in records])
    payload = {"config": config.to_dict(), "wall_seconds": wall_seconds, "torch_threads": threads,
               "cells": [_plain(asdict(c)) for c in cells], "runs": [_plain(asdict(r)) for r in records]}
    paths["json"].write_text(json.dumps(payload, indent=2) + "\n", encoding="utf-8")
    plot_bench(cells, model_names=MODEL_COLUMNS).savefig(paths["figure"], dpi=110)
    return paths


def _write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    if not rows:
        raise TaskError(f"nothing to write to {str(path)!r}: no runs.")
    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def _plain(row: dict[str, Any]) -> dict[str, Any]:
    """NaN -> None, so the JSON is standard."""
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in row.items()}


def _paper_order(names: list[str], known: list[str]) -> list[str]:
    """Distinct ``names``: the paper's ones in the paper's order first, then the others as they come."""
    distinct = list(dict.fromkeys(names))
    return [n for n in known if n in distinct] + [n for n in distinct if n not in known]


def _number(value: float, decimals: int = 2) -> str:
    return "-" if not math.isfinite(value) else f"{value:.{decimals}f}"


def load_dynamics(
    model: str = "deep", shape: str | None = None, *, checkpoint: str | Path | None = None, device: str = "cpu"
) -> tuple[Any, str]:
    """The dynamics model for a closed-loop run: the zoo's ``"<model>-<shape>"`` or a checkpoint folder.

    Args:
        model: zoo architecture name (ignored with ``checkpoint``).
        shape: the shape to push (name or file); ``None`` with a checkpoint: the checkpoint's shape.
        checkpoint: a checkpoint folder (or zoo name) to use instead of the zoo model.
        device: torch device.

    Returns:
        ``(model, label)``: the :class:`pushmodels.DynamicsModel` in eval mode and a label such as
        ``"deep-U"`` or the checkpoint folder's name.

    Raises:
        CheckpointError: unknown zoo model, unreadable checkpoint, or a checkpoint trained for another shape.
        ShapeError: unknown shape.
    """
    from pushdata.shapes import get_shape
    from pushmodels import CheckpointError, list_pretrained, load_pretrained, resolve_checkpoint
    from pushmodels.binding import bind_to_shape, is_shape_general
    from pushmodels.checkpoint import shapes_match

    if checkpoint is None:
        wanted = get_shape(shape) if shape is not None else None
        name = f"{model}-{wanted.name if wanted is not None else 'U'}"
        zoo = {record["name"] for record in list_pretrained()}
        if name not in zoo and f"{model}-any" in zoo:  # a shape-general zoo model, bound to this shape
            general = resolve_checkpoint(f"{model}-any", device=device)
            return bind_to_shape(general, wanted or get_shape("U")).model, f"{model}-any"
        if name not in zoo and wanted is not None and any(n.startswith(f"{model}-") for n in zoo):
            raise CheckpointError(
                f"the zoo has no pretrained model for shape {wanted.name!r} ({model}); train one with `pushctl zoo "
                f"train --model {model} --dataset <a dataset of this shape>` and pass its folder with --checkpoint, "
                "or use the shape-general `--model pointnet` (pointnet-any)."
            )
        dynamics = load_pretrained(name, device=device)
        if wanted is not None and not shapes_match(dynamics.shape, wanted):
            raise CheckpointError(f"zoo model {name!r} was trained for another geometry than shape {shape!r}.")
        return dynamics, name
    loaded = resolve_checkpoint(checkpoint, device=device)
    if shape is not None and is_shape_general(loaded):  # one set of weights for any shape: bind it
        loaded = bind_to_shape(loaded, get_shape(shape))
    if shape is not None and not shapes_match(loaded.shape, get_shape(shape)):
        raise CheckpointError(
            f"checkpoint {str(checkpoint)!r} was trained for shape {loaded.shape.name!r}, not for {shape!r}; "
            f"pass --shape {loaded.shape.name} or a checkpoint trained for {shape!r}."
        )
    return loaded.model, loaded.name


def _zoo_loader(device: str) -> Callable[[str, str], Any]:
    def load(model: str, shape: str) -> Any:
        return load_dynamics(model, shape, device=device)[0]

    return load

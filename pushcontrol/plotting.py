"""Top-down pictures of closed-loop runs (matplotlib, imported on first use; no screen needed).

:func:`plot_runs` draws, in the world frame (cm): the workspace box (dashed), the task's obstacle boxes (grey),
the goal footprint (green), the start footprint (outlined), and for every run the object's footprint after
every push (faint, darker towards the end) with the path of its centroid; a run that failed is marked by a
cross at its last pose. With ``field=`` (a :class:`~pushcontrol.field.CostToGo`) the cost-to-go lies under it
all, its smallest value over the headings per cell (blocked cells white). Like every plot function here it
draws on the caller's axes (``ax=``) or a new
pyplot-free figure, returns the figure and leaves matplotlib's backend alone (see :mod:`pushdata.figures`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from pushcontrol.errors import TaskError
from pushcontrol.run import RunResult
from pushcontrol.tasks import WORKSPACE_HIGH, WORKSPACE_LOW, Task
from pushdata.figures import FIGURE_SUFFIXES, new_axes, root_figure, save_figure
from pushdata.planar import body_to_world
from pushdata.shapes import Shape

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from pushcontrol.field import CostToGo

__all__ = ["plot_runs", "check_plot_path", "PLOT_SUFFIXES"]

PLOT_SUFFIXES = FIGURE_SUFFIXES
"""File types :func:`plot_runs` writes."""

_CM = 100.0
_RUN_COLOURS = ("#1f4e9c", "#c0392b", "#8e44ad", "#d35400", "#16a085", "#2c3e50", "#7f8c8d")


def check_plot_path(path: str | Path) -> Path:
    """``path`` as a Path if :func:`plot_runs` can write it (by its suffix), else :class:`TaskError`."""
    path = Path(path)
    if path.suffix.lower() not in PLOT_SUFFIXES:
        raise TaskError(f"cannot write a plot to {str(path)!r}: use a file ending in {', '.join(PLOT_SUFFIXES)}.")
    check_parent_folder(path)
    return path


def check_parent_folder(path: Path) -> None:
    """Raise :class:`TaskError` when no folder above ``path`` could hold it (a file stands in the way)."""
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise TaskError(f"cannot write {str(path)!r}: {str(parent)!r} is a file, not a folder.")
            return


def plot_runs(
    results: RunResult | Sequence[RunResult],
    task: Task,
    shape: Shape,
    out: str | Path | None = None,
    *,
    ax: Axes | None = None,
    workspace: tuple[Any, Any] | None = None,
    title: str | None = None,
    dpi: int = 130,
    field: CostToGo | None = None,
) -> Figure:
    """Draw the runs of ``task`` from above; optionally save the figure to ``out`` (PNG, PDF or SVG by suffix).

    Args:
        results: one run or several runs of the same task and shape.
        task: the task (start, goal, obstacles).
        shape: the pushed shape (its polygon gives the footprints).
        out: also save the figure to this image file (its folder is created); checked before drawing.
        ax: axes to draw on; default: a new figure (6.4 x 7.2 in), laid out tightly.
        workspace: ``(low, high)`` corners (m) of the workspace box; the default simulator's by default.
        title: figure title (default: task, shape and the success count).
        dpi: resolution of the saved file.
        field: draw this cost-to-go under the paths (its minimum over the headings, m).

    Returns:
        The figure drawn on (``ax``'s when given).
    """
    out = check_plot_path(out) if out is not None else None
    runs = [results] if isinstance(results, RunResult) else list(results)
    low, high = (np.asarray(w, dtype=float) for w in (workspace or (WORKSPACE_LOW, WORKSPACE_HIGH)))
    fig, ax = new_axes(ax, (6.4, 7.2))

    def footprint(state: Any) -> np.ndarray:
        return body_to_world(shape.polygon_body, np.asarray(state, dtype=float)) * _CM

    if field is not None:
        _draw_field(ax, field)
    _draw_task(ax, task, footprint, low, high)
    for k, run in enumerate(runs):
        label = f"run {k + 1}" if len(runs) > 1 else None
        _draw_run(ax, run, footprint, _RUN_COLOURS[k % len(_RUN_COLOURS)], label)
    successes = sum(r.success for r in runs)
    _frame(ax, title or f"task {task.name!r}, shape {shape.name}: {successes}/{len(runs)} reached the goal", low, high)
    if fig is not None:
        fig.tight_layout()
    figure = root_figure(ax)
    if out is not None:
        save_figure(figure, out, dpi=dpi)
    return figure


def _draw_task(ax: Axes, task: Task, footprint: Callable[[Any], np.ndarray], low: np.ndarray, high: np.ndarray) -> None:
    """The workspace box (dashed), the obstacles (grey), the goal footprint (green) and the start (dotted)."""
    from matplotlib.patches import Polygon as PolygonPatch
    from matplotlib.patches import Rectangle

    ax.add_patch(Rectangle(tuple(low * _CM), *((high - low) * _CM), fill=False, ls="--", lw=1.0, ec="0.4",
                           label="workspace"))
    for i, obstacle in enumerate(task.obstacles):
        ax.add_patch(PolygonPatch(obstacle.corners() * _CM, closed=True, fc="0.55", ec="0.25",
                                  label="obstacle" if i == 0 else None))
    ax.add_patch(PolygonPatch(footprint(np.array(task.goal)), closed=True, fc="#58d68d", ec="#1e8449", alpha=0.6,
                              label="goal"))
    ax.add_patch(PolygonPatch(footprint(np.array(task.start)), closed=True, fill=False, ec="k", lw=1.2, ls=":",
                              label="start"))


def _draw_field(ax: Axes, field: CostToGo) -> None:
    """The cost-to-go's minimum over headings per cell (m), as an image under everything else."""
    values = np.min(np.where(np.isfinite(field.values), field.values, np.nan), axis=0, initial=np.inf,
                    where=np.isfinite(field.values))
    values = np.where(np.isfinite(values), values, np.nan)
    _, ny, nx = field.values.shape
    half = field.resolution / 2
    extent = (np.array([field.low[0] - half, field.low[0] + (nx - 1) * field.resolution + half,
                        field.low[1] - half, field.low[1] + (ny - 1) * field.resolution + half]) * _CM)
    image = ax.imshow(values, origin="lower", extent=tuple(extent), cmap="viridis", alpha=0.55, zorder=0)
    root_figure(ax).colorbar(image, ax=ax, shrink=0.6, label="cost-to-go [m]")


def _draw_run(ax: Axes, run: RunResult, footprint: Callable[[Any], np.ndarray], colour: str,
              label: str | None) -> None:
    """One run: its footprints after each push (darker towards the end), its centroid path, a cross if it failed."""
    from matplotlib.patches import Polygon as PolygonPatch

    n = len(run.states)
    for j, state in enumerate(run.states[1:], start=1):
        ax.add_patch(PolygonPatch(footprint(state), closed=True, fill=False, ec=colour, lw=0.8,
                                  alpha=0.25 + 0.6 * j / max(n - 1, 1)))
    path = run.states[:, :2] * _CM
    outcome = f"{run.steps} steps" if run.success else run.reason
    ax.plot(path[:, 0], path[:, 1], "-o", color=colour, ms=2.5, lw=1.2,
            label=f"{label}: {outcome}" if label is not None else f"path ({outcome})")
    if not run.success:
        ax.plot(*path[-1], "x", color=colour, ms=9, mew=2)


def _frame(ax: Axes, title: str, low: np.ndarray, high: np.ndarray) -> None:
    """Title, labels in cm, equal aspect, the workspace plus a 3 cm margin, grid and legend below."""
    ax.set_title(title)
    ax.set_xlabel("x world [cm]")
    ax.set_ylabel("y world [cm]")
    ax.set_aspect("equal")
    margin = 3.0
    ax.set_xlim(low[0] * _CM - margin, high[0] * _CM + margin)
    ax.set_ylim(low[1] * _CM - margin, high[1] * _CM + margin)
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=3, fontsize=7)

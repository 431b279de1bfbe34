"""What a dataset covers, in one figure (``pushctl dataset plot FILE --out coverage.png``).

:func:`plot_coverage` draws six panels from an opened dataset (a file or a folder of shards):

1. the shape's outline (body frame, cm) with every perimeter point coloured by how many stored pushes start
   there (unreachable points crossed out, point 0 labelled);
2. the histogram of ``phi`` (deg) against the action bounds;
3. the histogram of ``l`` (cm) against the action bounds;
4. the trajectories' start poses (world frame, cm, an arrow for the heading) in the start box and workspace;
5. the distribution of the distance the object's centroid moved per push (mm);
6. the distribution of the rotation per push (deg, signed, counter-clockwise positive).

It returns a :class:`matplotlib.figure.Figure`, draws into the caller's figure when given one, and touches
no global matplotlib state (no pyplot, no backend change). Only the arrays are read (no clouds).

Example::

    import pushdata
    from pushdata.coverage import plot_coverage

    plot_coverage(pushdata.load("datasets/U.h5")).savefig("coverage.png", dpi=120)
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from pushdata.planar import wrap_angle

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from pushdata.format.protocol import DatasetLike

__all__ = ["plot_coverage"]

_CM = 100.0
_BLUE = "#1f4e9c"


def plot_coverage(dataset: DatasetLike | str | Path, *, fig: Figure | None = None, title: str | None = None) -> Figure:
    """Six panels of what ``dataset`` covers (see the module docstring).

    Args:
        dataset: an opened dataset (:func:`pushdata.load`) or the path of one.
        fig: a figure to draw into (it gets six axes); default: a new 12 x 7.5 in one.
        title: the figure's title (default: the file, the shape and the sizes).

    Returns:
        The figure.

    Raises:
        DatasetError: the dataset cannot be read or holds no transitions.
    """
    from matplotlib.figure import Figure

    from pushdata.errors import DatasetError
    from pushdata.format.loader import load

    ds: Any = load(dataset) if isinstance(dataset, (str, Path)) else dataset
    moved = ds.transitions(clouds=False)
    if len(moved) == 0:
        raise DatasetError(f"{str(ds.path)!r} holds no transitions: nothing to plot.")
    if fig is None:
        fig = Figure(figsize=(12.0, 7.5), layout="constrained")
    outline, phi_ax, length_ax, starts_ax, shift_ax, turn_ax = fig.subplots(2, 3).ravel()
    bounds = dict(ds.sim_config.get("bounds") or {})
    _push_points(outline, ds.shape, moved.action[:, 0])
    _histogram(phi_ax, np.degrees(moved.action[:, 1]), "phi: angle to the inward normal [deg]",
               limits=[math.degrees(bounds["max_phi"]) * s for s in (-1, 1)] if "max_phi" in bounds else None)
    _histogram(length_ax, moved.action[:, 2] * _CM, "l: push length [cm]",
               limits=[bounds[k] * _CM for k in ("min_push_length", "max_push_length") if k in bounds] or None)
    _start_poses(starts_ax, moved.state[moved.step == 0], ds.sim_config)
    shift = np.linalg.norm(moved.next_state[:, :2] - moved.state[:, :2], axis=1) * 1e3
    _histogram(shift_ax, shift, "translation: centroid moved per push [mm]", log=True)
    turn = np.degrees(wrap_angle(moved.next_state[:, 2] - moved.state[:, 2]))
    _histogram(turn_ax, turn, "rotation per push [deg, ccw +]", log=True)
    fig.suptitle(title if title is not None else
                 f"{Path(str(ds.path)).name}: shape {ds.shape.name}, {ds.n_trajectories} trajectories, "
                 f"{len(moved)} pushes", fontsize=11)
    return fig


def _push_points(ax: Any, shape: Any, points: np.ndarray) -> None:
    from matplotlib.patches import Polygon as PolygonPatch

    counts = np.bincount(points.astype(int), minlength=shape.n_perimeter)[: shape.n_perimeter]
    table = shape.perimeter_points_body * _CM
    ax.add_patch(PolygonPatch(shape.polygon_body * _CM, closed=True, fc="0.92", ec="0.3", lw=1.0))
    reachable = np.asarray(shape.reachable, dtype=bool)
    dots = ax.scatter(table[reachable, 0], table[reachable, 1], c=counts[reachable], cmap="viridis", s=36,
                      edgecolors="k", linewidths=0.4, vmin=0, zorder=3)
    if (~reachable).any():
        ax.scatter(table[~reachable, 0], table[~reachable, 1], marker="x", color="#c0392b", s=30, zorder=3,
                   label="unreachable")
        ax.legend(loc="lower right", fontsize=7)
    ax.annotate("p = 0", table[0], xytext=(4, 6), textcoords="offset points", fontsize=7)
    colorbar = ax.figure.colorbar(dots, ax=ax, shrink=0.8)
    colorbar.set_label("pushes at the point", fontsize=8)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.margins(0.12)
    ax.set_title(f"push points p ({int(reachable.sum())} of {shape.n_perimeter} reachable)", fontsize=9)
    ax.set_xlabel("x body [cm]", fontsize=8)
    ax.set_ylabel("y body [cm]", fontsize=8)


def _histogram(ax: Any, values: np.ndarray, label: str, *, limits: list[float] | None = None,
               log: bool = False) -> None:
    ax.hist(values, bins=30, color=_BLUE, alpha=0.85)
    for limit in limits or []:
        ax.axvline(limit, color="0.3", ls="--", lw=0.9)
    if log:
        ax.set_yscale("log")
    ax.set_xlabel(label, fontsize=8)
    ax.set_ylabel("pushes", fontsize=8)
    ax.set_title(label.split(" [")[0].split(":")[0], fontsize=9)
    ax.text(0.98, 0.97, f"median {np.median(values):.3g}\n95% in [{np.percentile(values, 2.5):.3g}, "
            f"{np.percentile(values, 97.5):.3g}]", transform=ax.transAxes, ha="right", va="top", fontsize=7,
            bbox={"fc": "white", "ec": "0.7", "alpha": 0.85})
    ax.grid(True, lw=0.3, alpha=0.5)


def _start_poses(ax: Any, starts: np.ndarray, sim_config: dict[str, Any]) -> None:
    from matplotlib.patches import Rectangle

    for key_low, key_high, style, name in (("start_low", "start_high", "-", "start box"),
                                           ("workspace_low", "workspace_high", "--", "workspace")):
        if key_low in sim_config and key_high in sim_config:
            low, high = np.asarray(sim_config[key_low]) * _CM, np.asarray(sim_config[key_high]) * _CM
            ax.add_patch(Rectangle(tuple(low), *(high - low), fill=False, ls=style, ec="0.4", lw=1.0, label=name))
    xy = starts[:, :2] * _CM
    ax.quiver(xy[:, 0], xy[:, 1], np.cos(starts[:, 2]), np.sin(starts[:, 2]), color=_BLUE, angles="xy",
              scale=30, width=0.004, label="start (heading)")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.margins(0.05)
    ax.set_title(f"{len(starts)} start poses", fontsize=9)
    ax.set_xlabel("x world [cm]", fontsize=8)
    ax.set_ylabel("y world [cm]", fontsize=8)
    ax.legend(loc="upper right", fontsize=7)
    ax.grid(True, lw=0.3, alpha=0.5)

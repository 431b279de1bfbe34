"""A rich progress bar for training, as an epoch callback (opt-in: the library itself never prints)."""

from __future__ import annotations

from types import TracebackType
from typing import Any

__all__ = ["RichProgress"]


class RichProgress:
    """Context manager and training callback showing epochs, losses (mm per point) and the learning rate.

    Example::

        with RichProgress(total=200, description="deep-U") as bar:
            train(config, "u.h5", "out/deep-U", callback=bar)

    Args:
        total: number of epochs.
        description: label in front of the bar.
        console: a ``rich.console.Console``; default one on stderr.
    """

    def __init__(self, total: int, description: str = "training", console: Any = None) -> None:
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        self._progress = Progress(
            TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
            TextColumn("{task.fields[losses]}"), TimeElapsedColumn(),
            console=console or Console(stderr=True), transient=False,
        )
        self._task = self._progress.add_task(description, total=total, losses="")

    def __enter__(self) -> RichProgress:
        self._progress.start()
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 traceback: TracebackType | None) -> None:
        self._progress.stop()

    def __call__(self, stats: Any) -> None:
        """Advance by one epoch; ``stats`` is a :class:`pushmodels.train.EpochStats`."""
        losses = (f"train {stats.train_loss_m * 1e3:.2f} mm  val {stats.val_loss_m * 1e3:.2f} mm  "
                  f"best {stats.best_val_loss_m * 1e3:.2f} mm  lr {stats.lr:.1e}")
        self._progress.update(self._task, completed=stats.epoch, losses=losses)

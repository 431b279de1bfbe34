"""Rich progress bars for long CLI work (kept out of the library, which never prints)."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TaskID,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)


class LazyBar:
    """A bar on stderr that appears only once :meth:`start` is called (after the inputs were checked)."""

    def __init__(self, description: str, total: int | None = None) -> None:
        self.description = description
        self._progress: Progress | None = None
        self._task: TaskID | None = None
        if total is not None:
            self.start(total)

    def start(self, total: int) -> None:
        """Show the bar with ``total`` steps."""
        columns = (TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                   TextColumn("{task.fields[info]}"), TimeElapsedColumn(), TimeRemainingColumn())
        self._progress = Progress(*columns, console=Console(stderr=True), transient=False)
        self._progress.start()
        self._task = self._progress.add_task(self.description, total=total, info="")

    @property
    def started(self) -> bool:
        """Whether the bar is shown."""
        return self._progress is not None

    def advance(self, n: int = 1, info: str = "") -> None:
        """Move the bar on by ``n`` steps and show ``info`` beside it."""
        if self._progress is not None and self._task is not None:
            self._progress.update(self._task, advance=n, info=info)

    def stop(self) -> None:
        """Remove the live display (the last state stays printed)."""
        if self._progress is not None:
            self._progress.stop()


@contextmanager
def progress_bar(description: str, total: int | None = None) -> Iterator[LazyBar]:
    """Yield a :class:`LazyBar`; it is shown at once when ``total`` is given, else on ``bar.start(total)``."""
    bar = LazyBar(description, total)
    try:
        yield bar
    finally:
        bar.stop()

"""Turn pushctl's own errors into one clear line on stderr and exit code 1 (never a traceback).

Besides :class:`PushctlError`, the environment's refusals become one line too: an ``OSError`` (a folder
that cannot be created, a read-only or special output path, a full disk), ``MemoryError``, and SIGTERM,
which ends a command like Ctrl-C does (files already written stay intact, a build resumes).
"""

from __future__ import annotations

import functools
import signal
import threading
import warnings
from collections.abc import Callable
from typing import Any, TypeVar

import typer

from pushdata.errors import PushctlError, PushctlWarning

F = TypeVar("F", bound=Callable[..., Any])

USER_ERROR_EXIT_CODE = 1


class _Terminated(KeyboardInterrupt):
    """Raised in the main thread when SIGTERM arrives (a KeyboardInterrupt, so ``except Exception`` passes it)."""


def _on_sigterm(signum: int, frame: Any) -> None:
    raise _Terminated()


def user_errors(func: F) -> F:
    """Decorator for CLI commands: a :class:`PushctlError` becomes ``Error: <message>`` and exit code 1."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        main = threading.current_thread() is threading.main_thread()
        previous = signal.signal(signal.SIGTERM, _on_sigterm) if main else None
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("always", PushctlWarning)
                warnings.showwarning = _show_warning(warnings.showwarning)
                return func(*args, **kwargs)
        except PushctlError as exc:
            typer.echo(f"Error: {_one_line(str(exc))}", err=True)
            raise typer.Exit(USER_ERROR_EXIT_CODE) from None
        except OSError as exc:
            where = f" {str(exc.filename)!r}" if exc.filename else ""
            typer.echo(f"Error: cannot use{where}: {exc.strerror or exc}.", err=True)
            raise typer.Exit(USER_ERROR_EXIT_CODE) from None
        except MemoryError:
            typer.echo("Error: out of memory; ask for less (fewer samples, trajectories or a smaller batch).",
                       err=True)
            raise typer.Exit(USER_ERROR_EXIT_CODE) from None
        except _Terminated:
            typer.echo("Terminated; files already written are intact.", err=True)
            raise typer.Exit(143) from None
        except KeyboardInterrupt:
            typer.echo("Interrupted; files already written are intact.", err=True)
            raise typer.Exit(130) from None
        finally:
            if main and previous is not None:
                signal.signal(signal.SIGTERM, previous)

    return wrapper  # type: ignore[return-value]


def _show_warning(default: Callable[..., Any]) -> Callable[..., Any]:
    """A ``warnings.showwarning`` that prints our warnings as one ``Warning: ...`` line and passes on others."""

    def show(message: Any, category: type[Warning], *args: Any, **kwargs: Any) -> None:
        if issubclass(category, PushctlWarning):
            typer.echo(f"Warning: {_one_line(str(message))}", err=True)
        else:
            default(message, category, *args, **kwargs)

    return show


def _one_line(text: str) -> str:
    return " ".join(text.split())

"""Turn pushctl's own errors into one clear line on stderr and exit code 1 (never a traceback)."""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, TypeVar

import typer

from pushdata.errors import PushctlError

F = TypeVar("F", bound=Callable[..., Any])

USER_ERROR_EXIT_CODE = 1


def user_errors(func: F) -> F:
    """Decorator for CLI commands: a :class:`PushctlError` becomes ``Error: <message>`` and exit code 1."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except PushctlError as exc:
            typer.echo(f"Error: {exc}", err=True)
            raise typer.Exit(USER_ERROR_EXIT_CODE) from None
        except KeyboardInterrupt:
            typer.echo("Interrupted; files already written are intact.", err=True)
            raise typer.Exit(130) from None

    return wrapper  # type: ignore[return-value]

"""Rendering of result tables for the terminal (rich), kept apart from the commands."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table


def print_table(title: str, columns: Sequence[str], rows: Sequence[Sequence[Any]], *,
                console: Console | None = None) -> None:
    """Print rows under the given column headers; floats get 2-4 significant decimals."""
    table = Table(title=title, header_style="bold")
    for column in columns:
        text_column = column in ("name", "model", "shape", "task", "summary", "split")
        table.add_column(escape(column), justify="left" if text_column else "right")
    for row in rows:
        table.add_row(*(escape(_cell(value)) for value in row))
    (console or Console(width=max(Console().width, 150))).print(table)


def print_fields(fields: Sequence[tuple[str, str]]) -> None:
    """Print ``label: value`` lines with the labels right-aligned (plain text, no markup)."""
    width = max((len(label) for label, _ in fields), default=0)
    for label, value in fields:
        typer.echo(f"{label:>{width}}: {value}")


def _cell(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.2f}" if abs(value) >= 1 else f"{value:.4f}"
    return str(value)

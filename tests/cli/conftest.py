"""Helpers shared by the CLI tests."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest


def _one_error_line(result: Any) -> str:
    """Assert a user error: exit code 1 and exactly one ``Error: ...`` line on stderr; return that line."""
    assert result.exit_code == 1, result.output
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("Error: "), result.stderr
    return lines[0]


@pytest.fixture()
def one_error_line() -> Callable[[Any], str]:
    """The :func:`_one_error_line` check, for tests to call on a ``CliRunner`` result."""
    return _one_error_line

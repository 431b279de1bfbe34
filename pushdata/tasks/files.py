"""Task files: read a :class:`~pushdata.tasks.task.Task` from TOML or JSON, write it back bit for bit."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from pushdata.errors import MissingDependencyError, TaskError
from pushdata.tasks.task import TASK_KEYS, Task

__all__ = ["load_task", "save_task", "TASK_SUFFIXES"]

TASK_SUFFIXES = (".toml", ".json")
"""File types :func:`load_task` reads and :func:`save_task` writes."""
_MAX_TASK_BYTES = 1 << 20  # a task file is a few hundred bytes; refuse anything absurd before reading it


def load_task(path: str | Path) -> Task:
    """Read a task from a ``.toml`` or ``.json`` file (see :mod:`pushdata.tasks` for the format).

    Raises:
        TaskError: a missing, oversized, unreadable or invalid file (the message names it).
    """
    path = Path(path)
    if not path.is_file():
        raise TaskError(f"task file {str(path)!r} does not exist.")
    suffix = path.suffix.lower()
    if suffix not in TASK_SUFFIXES:
        raise TaskError(f"task file {str(path)!r} must end in .toml or .json.")
    if path.stat().st_size > _MAX_TASK_BYTES:
        raise TaskError(f"task file {str(path)!r} is larger than {_MAX_TASK_BYTES} bytes; is it a task file?")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise TaskError(f"task file {str(path)!r} could not be read: {exc}.") from exc
    if suffix == ".toml":
        tomllib = _tomllib()
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise TaskError(f"task file {str(path)!r} is not valid TOML: {exc}.") from exc
    else:
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise TaskError(f"task file {str(path)!r} is not valid JSON: {exc}.") from exc
    return Task.from_dict(data, source=f"task file {str(path)!r}")


def save_task(task: Task, path: str | Path) -> Path:
    """Write ``task`` to ``path`` as TOML (``.toml``) or JSON (``.json``); :func:`load_task` reads it back."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".json":
        path.write_text(json.dumps(task.to_dict(), indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
    elif suffix == ".toml":
        path.write_text(_to_toml(task.to_dict()), encoding="utf-8")
    else:
        raise TaskError(f"task file {str(path)!r} must end in .toml or .json.")
    return path


def _to_toml(data: dict[str, Any]) -> str:
    """The (flat) task dict as TOML; floats use ``repr`` so they read back bit for bit."""
    lines = [f"{key} = {_toml_value(data[key])}" for key in TASK_KEYS if key != "obstacles" and key in data]
    for obstacle in data["obstacles"]:
        lines += ["", "[[obstacles]]"] + [f"{k} = {_toml_value(v)}" for k, v in obstacle.items()]
    return "\n".join(lines) + "\n"


def _toml_value(value: Any) -> str:
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)  # such a JSON string is a valid TOML basic string
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return repr(value)


def _tomllib() -> Any:
    if sys.version_info >= (3, 11):
        import tomllib

        return tomllib
    try:
        import tomli

        return tomli
    except ImportError as exc:  # pragma: no cover - python 3.10 only
        raise MissingDependencyError("reading TOML task files on Python 3.10 needs tomli: pip install tomli") from exc

"""The task registry: the built-in task files (``pushdata/tasks/task_files/*.toml``) and user tasks by name."""

from __future__ import annotations

import fnmatch
from importlib import resources
from pathlib import Path

from pushdata.errors import TaskError, unknown_name_message
from pushdata.tasks.files import TASK_SUFFIXES, load_task
from pushdata.tasks.task import Task

__all__ = ["register_task", "list_tasks", "get_task"]

_REGISTRY: dict[str, Task] = {}
_BUILTINS_LOADED = False


def _load_builtins() -> None:
    global _BUILTINS_LOADED
    if _BUILTINS_LOADED:
        return
    _BUILTINS_LOADED = True
    folder = resources.files("pushdata.tasks") / "task_files"
    for entry in sorted(folder.iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml"):
            with resources.as_file(entry) as file_path:
                register_task(load_task(file_path))


def register_task(task: Task) -> Task:
    """Add ``task`` to the registry under ``task.name``; a name already taken is a :class:`TaskError`."""
    _load_builtins()
    if not isinstance(task, Task):
        raise TaskError(f"register_task expects a Task, got {type(task).__name__}.")
    if task.name in _REGISTRY:
        raise TaskError(f"a task named {task.name!r} is already registered; pick another name.")
    _REGISTRY[task.name] = task
    return task


def list_tasks(pattern: str = "*") -> list[str]:
    """Sorted names of the registered tasks matching the fnmatch ``pattern``."""
    _load_builtins()
    return sorted(name for name in _REGISTRY if fnmatch.fnmatch(name, pattern))


def get_task(spec: str | Path | Task) -> Task:
    """A registered task by name (``"forward"``, ``"rotate"``, ``"obstacle"``), a task file path, or a Task."""
    if isinstance(spec, Task):
        return spec
    _load_builtins()
    text = str(spec)
    if text in _REGISTRY:
        return _REGISTRY[text]
    if Path(text).suffix.lower() in TASK_SUFFIXES:
        return load_task(text)
    raise TaskError(unknown_name_message("task", text, _REGISTRY) + " Or pass a .toml or .json task file.")

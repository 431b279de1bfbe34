"""The exception hierarchy of pushctl.

Every error a user can cause derives from :class:`PushctlError`. Messages say what was wrong (quoting the
value received) and what to do about it. The CLI turns any ``PushctlError`` into one line on stderr and a
non-zero exit code. Higher layers (``pushmodels``) add their own subclasses of these.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable

__all__ = [
    "PushctlWarning",
    "PushctlError",
    "ShapeError",
    "ActionError",
    "ConfigError",
    "SimulationError",
    "DatasetError",
    "SchemaVersionError",
    "MissingDependencyError",
    "TaskError",
    "unknown_name_message",
]


class PushctlWarning(UserWarning):
    """A result that may be poor but is still given (e.g. a shape outside a model's training family).

    The CLI prints each as one ``Warning: ...`` line on stderr.
    """


class PushctlError(Exception):
    """Base class of every error pushctl raises on purpose."""


class ShapeError(PushctlError):
    """A shape definition is malformed (self-intersecting, too small, unreadable file, ...)."""


class ActionError(PushctlError):
    """A push action ``u = [p, phi, l]`` is outside its bounds or names an unreachable point."""


class ConfigError(PushctlError):
    """A configuration value is out of range or of the wrong type."""


class SimulationError(PushctlError):
    """The simulator could not execute a push (IK failure, object off the table, tipped over, ...).

    Attributes:
        reason: a short machine-readable failure code, one of ``pushdata.sim.FAILURE_REASONS``.
    """

    def __init__(self, reason: str, message: str) -> None:
        super().__init__(message)
        self.reason = reason


class DatasetError(PushctlError):
    """A dataset file is missing, truncated, corrupt or fails validation."""


class SchemaVersionError(DatasetError):
    """A dataset file was written with a schema version this code cannot read."""


class MissingDependencyError(PushctlError):
    """An optional dependency is not installed; the message gives the install command."""


class TaskError(PushctlError):
    """A task is unknown, or a task file is unreadable, incomplete or describes an impossible task.

    Defined here because tasks are plain data of :mod:`pushdata.tasks`; ``pushcontrol.TaskError`` is this
    class, and the control layer also raises it for closed-loop problems (a model for another shape, ...).
    """


def unknown_name_message(kind: str, name: str, choices: Iterable[str]) -> str:
    """Return ``"unknown <kind> 'name'; did you mean ...? Choices: ..."`` for registry look-ups."""
    choices = sorted(choices)
    lowered = {c.lower(): c for c in choices}
    close = [lowered[c] for c in difflib.get_close_matches(name.lower(), list(lowered), n=3, cutoff=0.5)]
    hint = f" Did you mean {', '.join(repr(c) for c in close)}?" if close else ""
    return f"unknown {kind} {name!r}.{hint} Choices: {', '.join(choices) or '(none)'}."

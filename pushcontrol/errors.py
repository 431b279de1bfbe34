"""Errors of the control layer; all derive from :class:`pushdata.errors.PushctlError`."""

from __future__ import annotations

from pushdata.errors import PushctlError

__all__ = ["TaskError"]


class TaskError(PushctlError):
    """A task is unknown, or a task file is unreadable, incomplete or describes an impossible task."""

"""Errors of the control layer; all derive from :class:`pushdata.errors.PushctlError`.

:class:`TaskError` lives in :mod:`pushdata.errors` (tasks are plain data of :mod:`pushdata.tasks`) and is
re-exported here, so ``pushcontrol.TaskError is pushdata.errors.TaskError``.
"""

from __future__ import annotations

from pushdata.errors import TaskError

__all__ = ["TaskError"]

"""Errors of the model zoo, added to the pushctl hierarchy (:mod:`pushdata.errors`)."""

from __future__ import annotations

from pushdata.errors import PushctlError

__all__ = ["CheckpointError"]


class CheckpointError(PushctlError):
    """A checkpoint folder is missing, corrupt, of another format version, or made for another shape.

    Also raised for an unknown pretrained model name and for a training output folder that already exists.
    """

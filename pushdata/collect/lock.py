"""One build at a time per output: an advisory lock file that says who holds it.

:func:`build_lock` takes an exclusive ``flock`` on ``<folder>/.build.lock`` and writes the holder's pid, host
and start time into it. The operating system releases the lock when the holder exits in any way (SIGKILL
included), so a lock file left behind by a killed build never blocks the next one; a second build while the
first runs fails at once with a message naming the holder. Where ``fcntl`` does not exist (Windows) the
lock is a no-op.
"""

from __future__ import annotations

import json
import os
import socket
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from pushdata.errors import DatasetError

__all__ = ["LOCK_NAME", "build_lock"]

LOCK_NAME = ".build.lock"

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]


@contextmanager
def build_lock(folder: Path, target: Path) -> Iterator[None]:
    """Hold the build lock of ``folder`` (which must exist) for the ``with`` block.

    Args:
        folder: the folder the build writes its shards to.
        target: what the user asked for (named in the error message).

    Raises:
        DatasetError: another live process holds the lock.
    """
    if fcntl is None:  # pragma: no cover - Windows
        yield
        return
    path = folder / LOCK_NAME
    handle = open(path, "a+")  # noqa: SIM115 - held open for the whole block
    try:
        try:
            fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise DatasetError(f"another build is writing to {str(target)!r} ({_holder(path)}); wait for it to "
                               "finish or stop it, then run this command again.") from None
        handle.seek(0)
        handle.truncate()
        handle.write(json.dumps({"pid": os.getpid(), "host": socket.gethostname(),
                                 "started": time.strftime("%Y-%m-%d %H:%M:%S")}))
        handle.flush()
        try:
            yield
        finally:
            path.unlink(missing_ok=True)  # still held: nobody else can be inside
    finally:
        handle.close()


def _holder(path: Path) -> str:
    try:
        info = json.loads(path.read_text())
        return f"pid {int(info['pid'])} on host {str(info['host'])[:64]}, started {str(info['started'])[:20]}"
    except (OSError, ValueError, KeyError, TypeError):
        return "a process that has not written its pid yet"

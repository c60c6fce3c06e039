"""One lock per run directory, so no two processes ever train the same run at once.

``flock`` locks die with their process (SIGKILL included), so a killed run never leaves a
stale lock behind.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
from collections.abc import Iterator
from pathlib import Path

LOCK_NAME = ".lock"


class RunLock:
    """An exclusive lock on ``<run_dir>/.lock``; holds the owner's pid for diagnostics."""

    def __init__(self, run_dir: Path) -> None:
        self.path = Path(run_dir) / LOCK_NAME
        self._fd: int | None = None

    def acquire(self, wait: bool) -> bool:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX if wait else fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            return False
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self._fd = fd
        return True

    def release(self) -> None:
        if self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None


@contextlib.contextmanager
def locked(run_dirs: list[Path], wait: bool) -> Iterator[list[bool]]:
    """Lock each directory (in the given, sorted order); yields which ones were acquired."""
    locks = [RunLock(d) for d in run_dirs]
    try:
        yield [lock.acquire(wait) for lock in locks]
    finally:
        for lock in locks:
            lock.release()

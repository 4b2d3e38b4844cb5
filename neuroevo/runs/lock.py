"""One writer per run folder: an exclusive ``fcntl.flock`` on ``RUN_DIR/.neuroevo.lock``.

``run``, ``resume`` and ``study`` hold :func:`run_lock` for the whole time they
write into a run folder; a second writer gets :class:`neuroevo.errors.UserError`
``"DIR is in use by pid N"`` (exit status 2 on the command line).  Readers
(``inspect``, ``replay``, ``analyze``) never take it.

The kernel releases a ``flock`` when its process dies, so a SIGKILLed run never
leaves a stale lock; the lock file itself stays in the folder (removing it
would let two processes lock two different files of the same name) and holds
the pid of the last holder, as text, for the message.  A copied run folder
carries a lock file too: harmless, only the ``flock`` counts.

Usage::

    from neuroevo.runs.lock import run_lock
    with run_lock(run_dir):          # creates run_dir (and parents) if needed
        ...write into run_dir...

Linux/macOS only (``fcntl``); on NFS ``flock`` is local to each client on old
kernels (Linux >= 2.6.12 maps it to POSIX locks, which NFS honours).
"""
from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import pathlib
import time
from typing import Iterator

from neuroevo.errors import UserError

__all__ = ["LOCK_NAME", "run_lock", "RunLocked"]

LOCK_NAME = ".neuroevo.lock"


class RunLocked(UserError):
    """The run folder is locked by another writer (``pid``: its pid, or None if unknown)."""

    def __init__(self, run_dir, pid):
        self.run_dir, self.pid = run_dir, pid
        super().__init__(f"{run_dir} is in use by pid {pid if pid is not None else '?'} "
                         f"(another run, resume or study writes into it)")


def _read_pid(fd: int) -> int | None:
    """The pid the holder wrote (it writes right after locking: wait up to 0.5 s for it)."""
    deadline = time.monotonic() + 0.5
    while True:
        try:
            text = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
        except OSError:
            text = ""
        if text.isdigit():
            return int(text)
        if time.monotonic() > deadline:
            return None
        time.sleep(0.01)


@contextlib.contextmanager
def run_lock(run_dir) -> Iterator[pathlib.Path]:
    """Hold the exclusive lock of ``run_dir`` (created if missing) inside the ``with``.

    Yields the folder as a ``Path``.  Raises :class:`RunLocked` (a ``UserError``)
    at once if another process holds it, and ``UserError`` naming the path if the
    folder or the lock file cannot be created (e.g. a read-only folder).
    """
    run_dir = pathlib.Path(run_dir)
    if run_dir.exists() and not run_dir.is_dir():
        raise UserError(f"{run_dir}: exists and is not a folder")
    path = run_dir / LOCK_NAME
    try:
        run_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"{run_dir}: cannot create the run folder ({exc.strerror or exc})") from None
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
    except OSError as exc:
        raise UserError(f"{exc.filename or path}: cannot create the run lock "
                        f"({exc.strerror or exc})") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise RunLocked(run_dir, _read_pid(fd)) from None
            raise UserError(f"{path}: cannot lock ({exc.strerror or exc})") from None
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        except OSError:
            pass        # the pid is only for the message; the flock is what counts
        try:
            yield run_dir
        finally:
            fcntl.flock(fd, fcntl.LOCK_UN)
    finally:
        os.close(fd)

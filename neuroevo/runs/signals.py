"""SIGINT/SIGTERM while a run writes: the first signal stops the run between records,
a second aborts at once (used by :mod:`neuroevo.runs.run`)."""
from __future__ import annotations

import contextlib
import signal
import threading
from typing import Optional

__all__ = ["RunInterrupted"]


class RunInterrupted(BaseException):
    """A run stopped by SIGINT (Ctrl-C) or SIGTERM; ``str()`` is the one line to print.

    ``exit_status``: 128 + signal number (130 for SIGINT, 143 for SIGTERM);
    ``generation``: the last complete generation checkpointed (-1: none).
    A ``BaseException`` (like ``KeyboardInterrupt``): no ``except Exception`` swallows it.
    """

    def __init__(self, signum: int, message: str, generation: int = -1):
        super().__init__(message)
        self.signum = int(signum)
        self.exit_status = 128 + self.signum
        self.generation = generation


class _Stop(BaseException):
    """Raised by the first SIGINT/SIGTERM (a BaseException, like KeyboardInterrupt)."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _signame(signum: int) -> str:
    try:
        return signal.Signals(signum).name
    except ValueError:  # pragma: no cover
        return f"signal {signum}"


class _Signals:
    """SIGINT/SIGTERM handling while a run writes (main thread only; a no-op elsewhere).

    The first signal raises :class:`_Stop` where the run is, unless it is inside
    :meth:`protect` (writing a generation's log record or checkpoint): then it is
    raised when that block ends, so a record or checkpoint is never cut in two.
    A second signal aborts at once (``KeyboardInterrupt`` for SIGINT, else a
    :class:`RunInterrupted`), without writing anything more.
    """

    def __init__(self):
        self.received: Optional[int] = None
        self.pending = False
        self.critical = 0
        self._old: dict = {}

    def __enter__(self) -> "_Signals":
        if threading.current_thread() is threading.main_thread():
            for s in (signal.SIGINT, signal.SIGTERM):
                self._old[s] = signal.signal(s, self._handler)
        return self

    def __exit__(self, et, ev, tb):
        for s, h in self._old.items():
            signal.signal(s, h)
        self._old = {}
        if isinstance(ev, _Stop):
            raise RunInterrupted(ev.signum, f"interrupted by {_signame(ev.signum)} before the "
                                 f"first generation completed: nothing checkpointed") from None
        return False

    def _handler(self, signum, frame):
        if self.received is not None:
            if signum == signal.SIGINT:
                raise KeyboardInterrupt
            raise RunInterrupted(signum, f"aborted by a second {_signame(signum)}: the newest "
                                 "checkpoint on disk is the last one written")
        self.received = signum
        if self.critical:
            self.pending = True
            return
        raise _Stop(signum)

    @contextlib.contextmanager
    def protect(self):
        """A block the first signal does not cut (it is raised when the block ends)."""
        self.critical += 1
        try:
            yield
        finally:
            self.critical -= 1
        if self.pending and not self.critical:
            self.pending = False
            raise _Stop(self.received)

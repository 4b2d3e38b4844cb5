"""Small pieces every part of a study uses: the run lock of a study process, atomic JSON
files, the thread count of the Dask worker a job runs in, the forkserver its local
workers are forked from, and the age of this process.  Light to import (the CLI starts
the forkserver from here before it imports the rest of the study code)."""

from __future__ import annotations

import json
import os
import pathlib
import threading
from typing import Any, Optional

__all__ = []

#: one run at a time per (worker) process
_RUN_LOCK = threading.Lock()


def _atomic_json(path: pathlib.Path, obj: Any) -> None:
    from neuroevo.runs.checkpoint import atomic_write_bytes
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(path, (json.dumps(obj, indent=1, allow_nan=False) + "\n").encode())


def _worker_threads() -> Optional[int]:
    try:
        from distributed import get_worker
        return max(1, int(get_worker().state.nthreads))
    except Exception:  # noqa: BLE001 - not in a worker
        return None


#: the forkserver's preload: the modules every study worker needs, imported once there
#: (``neuroevo.study.worker_preload``) instead of in each worker on its first task
WORKER_PRELOAD = ("neuroevo.study.worker_preload",)


def start_forkserver() -> None:
    """Start the forkserver of ``neuroevo.study.run._local_cluster`` now, if it is not
    running: it imports :data:`WORKER_PRELOAD` in its own process (about 2 s) while this
    one validates the study, instead of after.  Idempotent; the server ends with this
    process."""
    import multiprocessing
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return                                  # (not on Windows: spawned workers there)
    from multiprocessing import forkserver
    multiprocessing.get_context("forkserver").set_forkserver_preload(list(WORKER_PRELOAD))
    forkserver.ensure_running()


def process_age_s() -> float:
    """Seconds since this process started (Linux: ``/proc/self/stat`` against
    ``/proc/uptime``, to the 10 ms of a clock tick); 0.0 where that cannot be read.
    The CLI counts it in a study's set-up: interpreter start and imports are work
    outside the runs too."""
    try:
        with open("/proc/self/stat", encoding="ascii") as fh:
            fields = fh.read().rsplit(")", 1)[1].split()
        with open("/proc/uptime", encoding="ascii") as fh:
            uptime = float(fh.read().split()[0])
        return max(0.0, uptime - int(fields[19]) / os.sysconf("SC_CLK_TCK"))  # field 22
    except (OSError, ValueError, IndexError, AttributeError):
        return 0.0

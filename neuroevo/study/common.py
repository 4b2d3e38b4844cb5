"""Small pieces every part of a study uses: the run lock of a study process, atomic JSON
files, and the thread count of the Dask worker a job runs in."""

from __future__ import annotations

import json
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

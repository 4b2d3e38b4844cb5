"""The one numba configuration every kernel of the project is compiled with.

``law``: ``njit(cache=True, error_model="numpy")``.  Divisions are guarded by
the code itself (inactive units, zero lengths), so numba's Python-style
zero-division checks are dead weight in the inner loop; ``parallel=True``
builds use numpy's model anyway, so serial and parallel builds see the same
arithmetic.

The on-disk cache: numba keys a cached kernel on its own source file only, so
a kernel whose callee (in another file) changed would load stale machine code.
Importing this module therefore points numba's cache at a folder named by a
hash of the kernel sources (``source_hash()``), unless the user set
``NUMBA_CACHE_DIR``.  Import it before
any ``njit(cache=True)`` decoration (each package's ``__init__`` does).
"""

import hashlib
import os
import shutil
from pathlib import Path

import numba
from numba import njit

_ROOT = Path(__file__).resolve().parent.parent
_PACKAGES = ("plant", "genomes", "neuroevo")


def source_hash() -> str:
    """sha256 (hex) of the sources compiled into kernels, in a fixed order.

    Every file of ``plant`` and ``genomes`` (their module constants are frozen
    into the machine code), and the ``neuroevo`` modules that define kernels
    (those whose text contains ``njit``); editing the CLI or the plots does
    not invalidate the cache.
    """
    h = hashlib.sha256()
    for pkg in _PACKAGES:
        for path in sorted((_ROOT / pkg).glob("*.py")):
            text = path.read_bytes()
            if pkg == "neuroevo" and b"njit" not in text:
                continue
            h.update(f"{pkg}/{path.name}\0".encode())
            h.update(text)
            h.update(b"\0")
    return h.hexdigest()


def _configure_cache() -> None:
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "neuroevo" / "numba"
    here = base / source_hash()[:16]
    try:
        here.mkdir(parents=True, exist_ok=True)
        # keep the few most recent code versions, drop older ones
        others = sorted((p for p in base.iterdir() if p.is_dir() and p != here),
                        key=lambda p: p.stat().st_mtime, reverse=True)
        for old in others[3:]:
            shutil.rmtree(old, ignore_errors=True)
        os.utime(here)
    except OSError:
        return  # an unwritable home: numba falls back to __pycache__
    numba.config.CACHE_DIR = str(here)


_configure_cache()

law = njit(cache=True, error_model="numpy")

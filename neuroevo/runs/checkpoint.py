"""Crash-safe checkpoints: one JSON + one ``.npz`` per checkpointed generation.

Layout inside a run folder (every path relative)::

    checkpoints/gen_000012.npz    arrays (np.savez, read with allow_pickle=False)
    checkpoints/gen_000012.json   everything else, and the npz's sha256

The ``.npz`` is written first, then the ``.json``; each through a temporary
file in the same folder that is flushed, fsynced and renamed over the final
name, then the folder is fsynced.  The JSON is the commit record: a checkpoint
exists once its JSON does, and it is valid only if the npz it names has the
sha256 the JSON records.  After a write, all but the newest ``keep``
checkpoints are removed.

JSON keys: ``format`` (= :data:`FORMAT`), ``version`` (= :data:`VERSION`),
``generation``, ``config_hash`` (``config.config_hash``), ``config`` (the
resolved config), ``code_version`` (``neuroevo.version.code_version``, re-exported here), ``npz`` (file name),
``npz_sha256``, ``state`` (``Evolution.get_state()``'s JSON part: logbook,
Python random state, CMA-ES scalars, counters).

No pickle anywhere.  A checkpoint that fails to parse or verify is reported
(one line on stderr) by :func:`load_latest`, which falls back to the previous
good one.
"""
from __future__ import annotations

import hashlib
import io
import json
import os
import pathlib
import re
import sys
from typing import Callable, Optional

import numpy as np

from neuroevo.errors import UserError
from neuroevo.version import RESULT_NEUTRAL, RESULT_PACKAGES, code_version, result_sources  # noqa: F401

__all__ = ["FORMAT", "VERSION", "CKPT_DIR", "write_checkpoint", "list_checkpoints",
           "load_checkpoint", "load_latest", "code_version", "atomic_write_bytes",
           "CheckpointError"]

FORMAT = "neuroevo-checkpoint"
VERSION = 1
CKPT_DIR = "checkpoints"
_NAME = re.compile(r"^gen_(\d{6,})\.json$")

class CheckpointError(Exception):
    """A checkpoint file that cannot be used (reason in the message)."""


def atomic_write_bytes(path: pathlib.Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically: temp file in the folder, fsync, rename, fsync folder.

    On failure the temp file is removed and an ``OSError`` whose ``filename`` is
    ``path`` is raised; ``path`` itself is untouched.
    """
    path = pathlib.Path(path)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror, str(path)) from None
    try:
        try:
            _write_all(fd, data)
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except BaseException as exc:
        # a failed (ENOSPC, EROFS...) or interrupted write leaves no temp file behind
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(exc, OSError):
            raise OSError(exc.errno, exc.strerror, str(path)) from None
        raise
    _fsync_dir(path.parent)


def _write_all(fd: int, data: bytes) -> None:
    """``os.write`` until all of ``data`` is written (the layer tests inject ENOSPC into)."""
    view = memoryview(data)
    while view:
        n = os.write(fd, view)
        view = view[n:]


def _fsync_dir(folder: pathlib.Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # pragma: no cover - platforms without directory fds
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


def _name(generation: int) -> str:
    return f"gen_{generation:06d}"


def write_checkpoint(run_dir, generation: int, meta: dict, arrays: dict, keep: int
                     ) -> pathlib.Path:
    """Write the checkpoint of ``generation``; ``meta`` must be JSON data. Returns the JSON path."""
    folder = pathlib.Path(run_dir) / CKPT_DIR
    folder.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    np.savez(buf, **{k: np.ascontiguousarray(v) for k, v in arrays.items()})
    data = buf.getvalue()
    base = _name(generation)
    atomic_write_bytes(folder / f"{base}.npz", data)
    doc = dict(meta)
    doc.update(format=FORMAT, version=VERSION, generation=int(generation),
               npz=f"{base}.npz", npz_sha256=hashlib.sha256(data).hexdigest())
    text = json.dumps(doc, sort_keys=True, indent=None, separators=(",", ":"))
    atomic_write_bytes(folder / f"{base}.json", text.encode())
    _prune(folder, keep)
    return folder / f"{base}.json"


def _prune(folder: pathlib.Path, keep: int) -> None:
    cks = list_checkpoints(folder.parent)
    for gen, path in cks[:-keep] if keep > 0 else []:
        path.unlink(missing_ok=True)
        (folder / f"{_name(gen)}.npz").unlink(missing_ok=True)
    # an npz whose JSON is gone (a kill between the two unlinks above, or between
    # the npz and the JSON of a write): the JSON is the commit record, so it is dead
    for npz in folder.glob("gen_*.npz"):
        if not npz.with_suffix(".json").exists():
            npz.unlink(missing_ok=True)
    # temp files of a write killed half-way
    for tmp in folder.glob(".gen_*.tmp*"):
        try:
            tmp.unlink()
        except OSError:  # pragma: no cover
            pass


def list_checkpoints(run_dir) -> list[tuple[int, pathlib.Path]]:
    """``[(generation, json_path)]`` oldest first."""
    folder = pathlib.Path(run_dir) / CKPT_DIR
    if not folder.is_dir():
        return []
    out = []
    for p in folder.iterdir():
        m = _NAME.match(p.name)
        if m:
            out.append((int(m.group(1)), p))
    return sorted(out)


def load_checkpoint(json_path) -> tuple[dict, dict]:
    """``(meta, arrays)`` of one checkpoint; raises :class:`CheckpointError` naming the problem."""
    json_path = pathlib.Path(json_path)
    try:
        meta = json.loads(json_path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CheckpointError(f"unreadable JSON ({type(exc).__name__}: {exc})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise CheckpointError(f"not a neuroevo checkpoint (format is {meta.get('format')!r}"
                              if isinstance(meta, dict) else "not a neuroevo checkpoint")
    if meta.get("version") != VERSION:
        raise CheckpointError(f"checkpoint format version {meta.get('version')!r}, "
                              f"this code reads version {VERSION}")
    for key in ("generation", "npz", "npz_sha256", "state", "config", "config_hash",
                "code_version"):
        if key not in meta:
            raise CheckpointError(f"missing key {key!r}")
    npz_name = str(meta["npz"])
    if "/" in npz_name or "\\" in npz_name or npz_name.startswith("."):
        raise CheckpointError(f"npz name {npz_name!r} is not a plain file name")
    npz_path = json_path.parent / npz_name
    try:
        data = npz_path.read_bytes()
    except OSError as exc:
        raise CheckpointError(f"cannot read {npz_name} ({exc.strerror})") from None
    if hashlib.sha256(data).hexdigest() != meta["npz_sha256"]:
        raise CheckpointError(f"{npz_name} does not match its recorded sha256 (truncated or altered)")
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except Exception as exc:  # noqa: BLE001 - any failure to parse the archive
        raise CheckpointError(f"{npz_name} unreadable ({type(exc).__name__})") from None
    return meta, arrays


def load_latest(run_dir, warn: Optional[Callable[[str], None]] = None) -> tuple[dict, dict, pathlib.Path]:
    """The newest valid checkpoint; a bad newer one is reported through ``warn`` (default stderr).

    Raises :class:`UserError` if the run folder holds no valid checkpoint.
    """
    if warn is None:
        def warn(msg):
            print(msg, file=sys.stderr, flush=True)
    cks = list_checkpoints(run_dir)
    if not cks:
        raise UserError(f"{run_dir}: no checkpoints found (not a run folder, or the run "
                        f"was stopped before its first checkpoint)")
    reasons = []
    for gen, path in reversed(cks):
        try:
            meta, arrays = load_checkpoint(path)
        except CheckpointError as exc:
            rel = f"{CKPT_DIR}/{path.name}"
            reasons.append(f"{rel}: {exc}")
            warn(f"warning: {run_dir}/{rel} is corrupt ({exc}); trying the previous checkpoint")
            continue
        if int(meta["generation"]) != gen:
            warn(f"warning: {path.name} says generation {meta['generation']}; skipped")
            reasons.append(f"{path.name}: wrong generation")
            continue
        return meta, arrays, path
    raise UserError(f"{run_dir}: no valid checkpoint ({reasons[0]})")


"""Genome files: one genome or a population, as versioned JSON.

Format (``format: "neuroevo-genome"``, ``version: 1``), one JSON object::

    {
      "format": "neuroevo-genome",
      "version": 1,
      "kind": "single" | "population",
      "encoding": "direct",
      "params": {...},            # the encoding's to_dict()
      "n_genes": 1184,
      "genes": [g0, g1, ...]       # single: (n_genes,); population: [[...], ...] (n, n_genes)
      "fitness": ...,              # optional: single: list of floats; population: list of lists
      "metadata": {...}            # optional JSON object
    }

Genes are finite float64 written by Python's ``json`` (shortest ``repr``), so
reading gives back the same bits.  Fitness values may be non-finite (a
diverged episode scores inf); those are written as the strings ``"inf"``,
``"-inf"``, ``"nan"`` so the file stays strict JSON.  Writes are atomic (temp
file in the same folder, fsync, rename).  Nothing is ever unpickled or
evaluated.

Every refusal is a :class:`GenomeFileError` (a ``ValueError`` and a
:class:`plant.errors.UserError`) with one line naming the file and the
problem: not JSON, not a genome file, unknown format version, unknown
encoding, bad encoding parameters, missing key, wrong gene length, NaN / inf
or non-numeric genes.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from genomes.encodings import ENCODINGS, encoding_from_dict
from plant.errors import UserError

__all__ = [
    "FORMAT", "VERSION", "GenomeFileError", "GenomeRecord", "PopulationRecord",
    "save_genome", "load_genome", "save_population", "load_population",
    "genome_to_dict", "population_to_dict",
]

FORMAT = "neuroevo-genome"
VERSION = 1


class GenomeFileError(UserError, ValueError):
    """A genome file that cannot be read: one line naming the file and the problem."""


class GenomeRecord(NamedTuple):
    """One genome: ``encoding`` (an encoding instance), ``genes`` ``(n_genes,)``
    float64, ``fitness`` ``(n_obj,)`` float64 or None, ``metadata`` dict."""

    encoding: Any
    genes: np.ndarray
    fitness: np.ndarray | None
    metadata: dict


class PopulationRecord(NamedTuple):
    """A population: ``genes`` ``(n, n_genes)`` float64, ``fitness`` ``(n, n_obj)`` or None."""

    encoding: Any
    genes: np.ndarray
    fitness: np.ndarray | None
    metadata: dict


# ---- writing --------------------------------------------------------------------

def _fit_out(x: float):
    x = float(x)
    if math.isfinite(x):
        return x
    return "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf")


def _check_genes_out(encoding, genes: np.ndarray, ndim: int) -> np.ndarray:
    g = np.asarray(genes, dtype=np.float64)
    if g.ndim != ndim or g.shape[-1] != encoding.n_genes:
        want = "(n_genes,)" if ndim == 1 else "(n, n_genes)"
        raise ValueError(f"genes have shape {g.shape}, expected {want} with n_genes = {encoding.n_genes}")
    if not np.isfinite(g).all():
        raise ValueError("genes must be finite to be saved")
    return g


def _header(encoding, kind: str) -> dict:
    return {"format": FORMAT, "version": VERSION, "kind": kind, "encoding": encoding.name,
            "params": encoding.to_dict(), "n_genes": int(encoding.n_genes)}


def genome_to_dict(encoding, genes, fitness=None, metadata=None) -> dict:
    """The JSON object of one genome (see module docstring)."""
    g = _check_genes_out(encoding, genes, 1)
    d = _header(encoding, "single")
    d["genes"] = g.tolist()
    if fitness is not None:
        d["fitness"] = [_fit_out(x) for x in np.atleast_1d(np.asarray(fitness, dtype=np.float64))]
    d["metadata"] = dict(metadata or {})
    return d


def population_to_dict(encoding, genes, fitness=None, metadata=None) -> dict:
    """The JSON object of a population ``genes`` ``(n, n_genes)``; ``fitness`` ``(n,)`` or ``(n, n_obj)``."""
    g = _check_genes_out(encoding, genes, 2)
    d = _header(encoding, "population")
    d["genes"] = g.tolist()
    if fitness is not None:
        f = np.asarray(fitness, dtype=np.float64)
        if f.ndim == 1:
            f = f[:, None]
        if f.ndim != 2 or f.shape[0] != g.shape[0]:
            raise ValueError(f"fitness has shape {np.shape(fitness)}, expected ({g.shape[0]},) or ({g.shape[0]}, n_obj)")
        d["fitness"] = [[_fit_out(x) for x in row] for row in f]
    d["metadata"] = dict(metadata or {})
    return d


def _umask() -> int:
    """The process umask, read from /proc (setting it to read it would race other threads)."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    return 0o022


def _write_atomic(path: Path, text: str) -> None:
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=str(path.parent or "."))
    try:
        os.fchmod(fd, 0o666 & ~_umask())      # mkstemp makes 0600; a plain open would not
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    try:  # make the rename durable
        dfd = os.open(str(path.parent or "."), os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    except OSError:
        pass


def _json_default(x):
    """NumPy scalars and arrays in metadata become plain JSON values."""
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"metadata value of type {type(x).__name__} is not JSON-serialisable")


def _dump(d: dict) -> str:
    return json.dumps(d, allow_nan=False, indent=1, default=_json_default) + "\n"


def save_genome(path, encoding, genes, fitness=None, metadata=None) -> Path:
    """Write one genome ``genes`` ``(n_genes,)`` of ``encoding`` to ``path`` (atomic). Returns the path."""
    path = Path(path)
    _write_atomic(path, _dump(genome_to_dict(encoding, genes, fitness, metadata)))
    return path


def save_population(path, encoding, genes, fitness=None, metadata=None) -> Path:
    """Write a population ``genes`` ``(n, n_genes)`` of ``encoding`` to ``path`` (atomic)."""
    path = Path(path)
    _write_atomic(path, _dump(population_to_dict(encoding, genes, fitness, metadata)))
    return path


# ---- reading -----------------------------------------------------------------------

def _fit_in(x, where: str):
    if isinstance(x, bool) or not isinstance(x, (int, float, str)):
        raise ValueError(f"{where}: expected a number, got {type(x).__name__}")
    if isinstance(x, str):
        if x not in ("inf", "-inf", "nan"):
            raise ValueError(f"{where}: expected a number or 'inf'/'-inf'/'nan', got {x!r}")
        return float(x)
    try:
        return float(x)
    except OverflowError:
        raise ValueError(f"{where}: out of float64 range") from None


def _genes_in(rows, n_genes: int, ndim: int) -> np.ndarray:
    if ndim == 1:
        rows = [rows]
    elif not isinstance(rows, list) or not rows:
        raise ValueError("'genes' must be a non-empty list of gene lists")
    out = np.empty((len(rows), n_genes), dtype=np.float64)
    for r, row in enumerate(rows):
        where = "genes" if ndim == 1 else f"genes[{r}]"
        if not isinstance(row, list):
            raise ValueError(f"{where} must be a list of numbers")
        if len(row) != n_genes:
            raise ValueError(f"{where} has {len(row)} genes, the encoding needs {n_genes}")
        for c, x in enumerate(row):
            if isinstance(x, bool) or not isinstance(x, (int, float)):
                raise ValueError(f"{where}[{c}] is not a number ({x!r})")
            try:
                out[r, c] = float(x)
            except OverflowError:
                raise ValueError(f"{where}[{c}] is out of float64 range") from None
    if not np.isfinite(out).all():
        r, c = np.argwhere(~np.isfinite(out))[0]
        where = f"genes[{c}]" if ndim == 1 else f"genes[{r}][{c}]"
        raise ValueError(f"{where} is not finite ({out[r, c]!r})")
    return out[0] if ndim == 1 else out


def _load(path, kind: str):
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise GenomeFileError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise GenomeFileError(f"{path}: cannot read ({e})") from None
    try:
        d = json.loads(text)  # NaN/Infinity literals parse, and are refused below as non-finite genes
    except (json.JSONDecodeError, RecursionError) as e:
        raise GenomeFileError(f"{path}: not valid JSON ({e})") from None
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        raise GenomeFileError(f"{path}: not a genome file (expected \"format\": \"{FORMAT}\")")
    if d.get("version") != VERSION:
        raise GenomeFileError(f"{path}: unsupported genome file version {d.get('version')!r} (this reader knows {VERSION})")
    for key in ("kind", "encoding", "params", "genes"):
        if key not in d:
            raise GenomeFileError(f"{path}: missing key {key!r}")
    if d["kind"] != kind:
        other = "load_population" if d["kind"] == "population" else "load_genome"
        raise GenomeFileError(f"{path}: holds kind {d['kind']!r}, expected {kind!r} (use {other})")
    name = d["encoding"]
    if not isinstance(name, str) or name not in ENCODINGS:
        raise GenomeFileError(f"{path}: unknown encoding {name!r} (known: {', '.join(sorted(ENCODINGS))})")
    if not isinstance(d["params"], dict):
        raise GenomeFileError(f"{path}: 'params' must be an object")
    try:
        enc = encoding_from_dict(name, d["params"])
    except UserError as e:
        raise GenomeFileError(f"{path}: params: {e}") from None
    if "n_genes" in d and d["n_genes"] != enc.n_genes:
        raise GenomeFileError(f"{path}: n_genes is {d['n_genes']!r} but encoding {name!r} with these params has {enc.n_genes}")
    ndim = 1 if kind == "single" else 2
    try:
        genes = _genes_in(d["genes"], enc.n_genes, ndim)
        fitness = None
        if d.get("fitness") is not None:
            f = d["fitness"]
            if ndim == 1:
                if not isinstance(f, list):
                    raise ValueError("'fitness' must be a list of numbers")
                fitness = np.array([_fit_in(x, f"fitness[{i}]") for i, x in enumerate(f)], dtype=np.float64)
            else:
                if not isinstance(f, list) or len(f) != genes.shape[0] or not all(isinstance(r, list) for r in f):
                    raise ValueError(f"'fitness' must be a list of {genes.shape[0]} lists")
                if len({len(r) for r in f}) > 1:
                    raise ValueError("'fitness' rows have different lengths")
                fitness = np.array([[_fit_in(x, f"fitness[{r}][{c}]") for c, x in enumerate(row)]
                                    for r, row in enumerate(f)], dtype=np.float64).reshape(len(f), -1)
    except ValueError as e:
        raise GenomeFileError(f"{path}: {e}") from None
    meta = d.get("metadata") or {}
    if not isinstance(meta, dict):
        raise GenomeFileError(f"{path}: 'metadata' must be an object")
    return enc, genes, fitness, meta


def load_genome(path) -> GenomeRecord:
    """Read a single-genome file; raises :class:`GenomeFileError` on any problem."""
    return GenomeRecord(*_load(path, "single"))


def load_population(path) -> PopulationRecord:
    """Read a population file; raises :class:`GenomeFileError` on any problem."""
    return PopulationRecord(*_load(path, "population"))

"""The embedded default backend: the numba kernel in this process; the protocol every backend satisfies."""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from neuroevo.errors import UserError
from neuroevo.backends.spec import EvalSpec, Evaluator, built_objects, check_genes, default_evaluator

__all__ = ["Backend", "LocalBackend"]


# --------------------------------------------------------------------------------
# The protocol and the local backend
# --------------------------------------------------------------------------------

@runtime_checkable
class Backend(Protocol):
    """Where a generation is evaluated.

    ``evaluate(genes, generation)``: ``genes`` ``(n_pop, n_genes)`` float64,
    rows are global individual indices ``0..n_pop-1``; returns the metrics
    (named arrays ``(n_pop, n_episodes)``), identical bit for bit whatever the
    backend.  ``close()`` releases what the backend started; backends are
    context managers.
    """

    spec: EvalSpec

    def evaluate(self, genes: np.ndarray, generation: int) -> Any: ...

    def close(self) -> None: ...

    def __enter__(self) -> "Backend": ...

    def __exit__(self, *exc: Any) -> None: ...


class LocalBackend:
    """The embedded default: the numba kernel in this process, on ``threads`` cores.

    Args:
        spec: the evaluation.
        threads: numba threads (None: numba's default, all cores).
        evaluator: see the module docstring (default :func:`default_evaluator`).
    """

    kind = "local"

    def __init__(self, spec: EvalSpec, threads: int | None = None, *, evaluator: Evaluator | None = None):
        if threads is not None and (isinstance(threads, bool) or int(threads) < 1):
            raise UserError(f"backend.threads: expected an integer >= 1, got {threads!r}")
        self.spec = spec
        self.threads = None if threads is None else int(threads)
        self.evaluator = evaluator or default_evaluator
        if self.evaluator is default_evaluator:
            built_objects(spec)  # a bad encoding/task/plant is a UserError now, not mid-run
        self._closed = False

    def evaluate(self, genes: np.ndarray, generation: int) -> Any:
        """Metrics of ``genes`` ``(n_pop, n_genes)`` at ``generation``."""
        if self._closed:
            raise RuntimeError("LocalBackend is closed")
        return self.evaluator(self.spec, check_genes(genes), int(generation), 0, self.threads)

    def close(self) -> None:
        self._closed = True

    def __enter__(self) -> "LocalBackend":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"LocalBackend(threads={self.threads})"

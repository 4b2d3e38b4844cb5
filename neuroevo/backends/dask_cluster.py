"""Evaluation on a Dask cluster (``backend: {name: dask}``), same bits as local.

:class:`DaskBackend` splits a generation's gene matrix ``(n_pop, n_genes)``
into contiguous batches ``i:j`` and submits one Dask task per batch; each task
runs ``evaluator(spec, genes[i:j], generation, index_offset=i, threads)`` on a
worker with the same numba kernel as :class:`neuroevo.backends.LocalBackend`.
Only the batch's genes (a float64 array) go out and its metrics (a dict of
arrays, plus a reference to the metrics class) come back; the results are
concatenated in batch order.  Because every random stream is keyed by the
global individual index, the result is bit-identical to a local run whatever
the worker count or batch split.

Where the workers come from:

- ``scheduler="tcp://HOST:PORT"``: connect to a running cluster (e.g. one a
  SLURM/PBS job started with ``dask-jobqueue``, see ``docs/cluster.md``).  An
  unreachable scheduler raises :class:`neuroevo.errors.UserError` after
  ``connect_timeout`` seconds, naming the address.
- ``workers=N``: start a ``LocalCluster`` of ``N`` worker *processes* with
  ``threads_per_worker`` threads each, closed again by :meth:`DaskBackend.close`.

On a worker, kernel calls are serialised by a process-wide lock and each call
gets all of that worker's threads (``nthreads``) as numba threads, so a worker
with ``--nthreads 4`` runs one batch at a time on 4 cores rather than four
batches fighting for them (numba's threading layers do not like concurrent
parallel launches).  The encoding, task and plant parameters are rebuilt from
the spec once per worker process (:func:`neuroevo.backends.built_objects`),
and the first :meth:`DaskBackend.evaluate` warms every worker once with a
one-individual evaluation, so numba compiles (or loads its on-disk cache)
once per worker before the real batches are sent.  The warm-up also checks
that each worker runs the same result-deciding sources as the client
(``neuroevo.version.code_version``) and refuses a worker that does not.

Start-up: a ``LocalCluster`` whose worker process dies while it starts is
closed and started once more; a second failure is one ``UserError`` line.

Fault tolerance: batches are submitted as futures with ``retries``; a worker
that dies mid-generation loses its running and queued batches, which the
scheduler recomputes on the remaining workers (the genes live in the task, not
in worker memory, so nothing is lost), and the generation completes with the
same result.
"""

from __future__ import annotations

import logging
import os
import threading
import uuid
from typing import Any

import numpy as np

from neuroevo.backends.spec import (
    EvalSpec,
    Evaluator,
    auto_batch_count,
    batch_ranges,
    built_objects,
    check_genes,
    concat_metrics,
    default_evaluator,
    metrics_from_dict,
    metrics_to_dict,
)
from neuroevo.errors import UserError
from neuroevo.version import code_version

__all__ = ["DaskBackend"]

#: Serialises kernel calls inside one worker process (see module docstring).
_KERNEL_LOCK = threading.Lock()


def _worker_threads() -> int:
    """Threads of the Dask worker running this task (1 outside a worker)."""
    try:
        from distributed import get_worker

        n = int(get_worker().state.nthreads)
    except Exception:  # not inside a worker (e.g. a synchronous test call)
        n = 1
    try:
        import numba

        n = min(n, int(numba.config.NUMBA_NUM_THREADS))
    except Exception:
        pass
    return max(1, n)


def _run_batch(evaluator: Evaluator, spec_d: dict, genes: np.ndarray, generation: int,
               index_offset: int, threads: int | None) -> tuple[type, dict[str, np.ndarray]]:
    """Worker task: evaluate one batch; returns ``(metrics class, arrays)``."""
    spec = EvalSpec.from_dict(spec_d)
    with _KERNEL_LOCK:
        n = threads if threads is not None else _worker_threads()
        m = evaluator(spec, genes, generation, index_offset, n)
    d = metrics_to_dict(m)
    for k, v in d.items():
        if v.shape[:1] != (genes.shape[0],):
            raise ValueError(f"evaluator returned metric {k!r} of shape {v.shape} for a batch of {genes.shape[0]}")
    return (dict if isinstance(m, dict) else type(m)), d


def _code_version() -> str:
    """sha256 of the result-deciding sources (``neuroevo.version.code_version``)."""
    return code_version()["sha256"]


def _warm_batch(evaluator: Evaluator, spec_d: dict, genes: np.ndarray, generation: int,
                index_offset: int, threads: int | None) -> str:
    """Worker task of :meth:`DaskBackend.warm`: one small evaluation; returns the code version."""
    _run_batch(evaluator, spec_d, genes, generation, index_offset, threads)
    return _code_version()


def _check_positive_int(value: Any, key: str, allow_none: bool = True) -> int | None:
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or int(value) < 1:
        raise UserError(f"backend.{key}: expected an integer >= 1, got {value!r}")
    return int(value)


class DaskBackend:
    """Evaluate generations on a Dask cluster; bit-identical to :class:`LocalBackend`.

    Args:
        spec: the evaluation (plain data, shipped with every batch).
        scheduler: ``"tcp://HOST:PORT"`` of a running scheduler, or None.
        workers: with no ``scheduler``, start a ``LocalCluster`` of this many
            worker processes (None: ``os.cpu_count() // threads_per_worker``).
        batch_size: individuals per batch (None: automatic,
            ``batches_per_worker`` batches per connected worker).
        threads_per_worker: threads of each worker the backend starts.
        evaluator: the batch function (default: ``neuroevo.sim.evaluate``); must be
            importable on the workers (a module-level function).
        connect_timeout: seconds to reach ``scheduler`` before giving up.
        worker_timeout: seconds to wait for at least one worker to join.
        retries: extra attempts of a batch whose task raised.
        batches_per_worker: automatic batches per worker.
    """

    kind = "dask"

    def __init__(self, spec: EvalSpec, scheduler: str | None = None, workers: int | None = None,
                 batch_size: int | None = None, threads_per_worker: int = 1, *,
                 evaluator: Evaluator | None = None, connect_timeout: float = 5.0,
                 worker_timeout: float = 120.0, retries: int = 2, batches_per_worker: int = 4):
        from distributed import Client

        self.spec = spec
        self._spec_d = spec.to_dict()
        self.evaluator = evaluator or default_evaluator
        self.batch_size = _check_positive_int(batch_size, "batch_size")
        self.threads_per_worker = _check_positive_int(threads_per_worker, "threads_per_worker", allow_none=False)
        self.batches_per_worker = _check_positive_int(batches_per_worker, "batches_per_worker", allow_none=False)
        self.retries = int(retries)
        self.worker_timeout = float(worker_timeout)
        self.scheduler = scheduler
        self._cluster = None
        self._client = None
        self._warmed: set[str] = set()
        self._closed = False
        if self.evaluator is default_evaluator:
            built_objects(spec)  # refuse a bad encoding/task/plant here, before any worker sees it
        if scheduler is not None and workers is not None:
            raise UserError("backend: give either scheduler (connect to a cluster) or workers (start one), not both")
        if scheduler is not None:
            if not isinstance(scheduler, str) or not scheduler.strip():
                raise UserError(f"backend.scheduler: expected an address like tcp://HOST:PORT, got {scheduler!r}")
            try:
                self._client = Client(scheduler, timeout=connect_timeout, set_as_default=False)
            except (OSError, TimeoutError, ValueError) as exc:
                reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
                detail = "no answer" if reason.startswith("Timed out") else reason
                raise UserError(
                    f"backend.scheduler: cannot reach the Dask scheduler at {scheduler} "
                    f"within {connect_timeout:g} s ({detail})") from None
        else:
            if workers is None:
                workers = max(1, (os.cpu_count() or 1) // self.threads_per_worker)
            n = _check_positive_int(workers, "workers", allow_none=False)
            self._cluster, self._client = self._start_cluster(n)

    #: attempts to start a LocalCluster (a worker lost during start-up costs one retry)
    START_ATTEMPTS = 2

    def _start_cluster(self, n: int):
        """``(LocalCluster, Client)`` of ``n`` worker processes, retried once.

        A worker process that dies while the cluster starts (killed, out of
        memory, a crash at import) makes ``LocalCluster`` raise (``RuntimeError:
        Nanny failed to start.``); the half-started cluster is closed and the start
        tried again; a second failure is a one-line ``UserError``.
        """
        from distributed import Client, LocalCluster

        last: Exception | None = None
        for _attempt in range(self.START_ATTEMPTS):
            cluster = None
            try:
                cluster = LocalCluster(n_workers=n, threads_per_worker=self.threads_per_worker,
                                       processes=True, dashboard_address=":0",
                                       silence_logs=logging.CRITICAL)
                return cluster, Client(cluster, set_as_default=False)
            except Exception as exc:  # noqa: BLE001 - whatever start-up raised: retry, then one line
                last = exc
                if cluster is not None:
                    try:
                        cluster.close()
                    except Exception:  # noqa: BLE001
                        pass
        reason = " ".join(str(last).split()) or type(last).__name__
        cause = last.__cause__ or last.__context__
        if cause is not None and str(cause).strip():
            reason += f" ({type(cause).__name__}: {' '.join(str(cause).split())[:200]})"
        raise UserError(f"backend: cannot start a Dask LocalCluster of {n} worker"
                        f"{'s' if n != 1 else ''}: {reason}; tried {self.START_ATTEMPTS} times "
                        "(a worker process died during start-up: check memory and the worker logs)")

    # ---------------------------------------------------------------- helpers
    @property
    def client(self):
        """The ``distributed.Client`` (for tests and diagnostics)."""
        return self._client

    @property
    def cluster(self):
        """The ``LocalCluster`` this backend started, or None."""
        return self._cluster

    def worker_addresses(self) -> list[str]:
        """Addresses of the workers connected now."""
        return sorted(self._client.scheduler_info(n_workers=-1)["workers"])

    def _wait_workers(self) -> list[str]:
        addrs = self.worker_addresses()
        if addrs:
            return addrs
        try:
            self._client.wait_for_workers(1, timeout=self.worker_timeout)
        except TimeoutError:
            where = self.scheduler or "the local cluster"
            raise UserError(f"backend: no Dask worker joined {where} within {self.worker_timeout:g} s") from None
        return self.worker_addresses()

    def _submit(self, genes: np.ndarray, generation: int, i: int, tag: str, fn=_run_batch, **kw):
        return self._client.submit(
            fn, self.evaluator, self._spec_d, genes, int(generation), int(i), None,
            key=f"neuroevo-{tag}-g{int(generation)}-i{int(i)}-{uuid.uuid4().hex[:12]}",
            pure=False, retries=self.retries, **kw)

    def warm(self, genes: np.ndarray, generation: int = 0) -> None:
        """Run a one-individual evaluation on every connected worker not yet warmed.

        Compiles (or loads from numba's on-disk cache) the kernel and builds the
        spec's objects once per worker, so that the batches that follow pay
        neither.  ``genes``: ``(>= 1, n_genes)``, only its first row is used.
        """
        row = check_genes(genes)[:1].copy()
        addrs = [a for a in self._wait_workers() if a not in self._warmed]
        if not addrs:
            return
        futs = [self._submit(row, generation, 0, "warm", fn=_warm_batch, workers=[a], allow_other_workers=True)
                for a in addrs]
        versions = self._client.gather(futs)
        here = _code_version()
        for a, v in zip(addrs, versions):
            if v != here:
                raise UserError(
                    f"backend: the Dask worker at {a} runs other neuroevo sources (code version "
                    f"{v[:12]}, here {here[:12]}): its results would not match a local run; "
                    "install the same code on every worker")
        self._warmed.update(addrs)

    def _checked(self, genes: np.ndarray) -> np.ndarray:
        """``genes`` checked here, so a bad population is one UserError, not retried batches."""
        g = check_genes(genes)
        if self.evaluator is default_evaluator:
            n_genes = int(built_objects(self.spec)[0].n_genes)
            if g.shape[1] != n_genes:
                raise UserError(f"genomes: shape {g.shape}, expected (n_pop, {n_genes}) for "
                                f"encoding {self.spec.encoding!r}")
        bad = ~np.isfinite(g).all(axis=1)
        if bad.any():
            raise UserError(f"genomes: rows {np.nonzero(bad)[0][:5].tolist()} contain NaN or inf genes")
        return g

    # ------------------------------------------------------------------ API
    def batches(self, n_pop: int) -> list[tuple[int, int]]:
        """The ``[(i, j), ...]`` batches a population of ``n_pop`` is split into now."""
        if self.batch_size is not None:
            return batch_ranges(n_pop, batch_size=self.batch_size)
        n_workers = len(self._wait_workers())
        return batch_ranges(n_pop, n_batches=auto_batch_count(n_pop, n_workers, self.batches_per_worker))

    def evaluate(self, genes: np.ndarray, generation: int) -> Any:
        """Metrics of ``genes`` ``(n_pop, n_genes)`` at ``generation``, as a local run gives them."""
        if self._closed:
            raise RuntimeError("DaskBackend is closed")
        from distributed import KilledWorker

        genes = self._checked(genes)
        self.warm(genes, generation)
        ranges = self.batches(genes.shape[0])
        futs = [self._submit(np.ascontiguousarray(genes[i:j]), generation, i, "eval") for i, j in ranges]
        try:
            results = self._client.gather(futs)
        except KilledWorker as exc:
            raise RuntimeError(
                f"generation {generation}: a batch killed every worker it was sent to ({exc}); "
                "see the worker logs") from None
        finally:
            for f in futs:
                f.release()
        classes = {r[0] for r in results}
        if len(classes) != 1:
            raise RuntimeError(f"batches returned different metrics types: {sorted(c.__name__ for c in classes)}")
        merged = concat_metrics([r[1] for r in results])
        return metrics_from_dict(classes.pop(), merged)

    def close(self) -> None:
        """Close the client and, if this backend started it, the cluster (idempotent)."""
        if self._closed:
            return
        self._closed = True
        try:
            if self._client is not None:
                self._client.close()
        finally:
            if self._cluster is not None:
                self._cluster.close()

    def __enter__(self) -> "DaskBackend":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def __repr__(self) -> str:
        where = self.scheduler or f"LocalCluster({len(self._cluster.workers) if self._cluster else 0} workers)"
        return f"DaskBackend({where}, batch_size={self.batch_size})"

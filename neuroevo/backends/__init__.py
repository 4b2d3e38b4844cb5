"""Evaluation backends: where a generation's population is evaluated.

The generation loop (``neuroevo.evolution.loop``) hands a backend the gene matrix of a
generation and gets the metrics back; it never knows where the kernel ran.
Two backends exist:

- :class:`LocalBackend` (the embedded default, ``backend: {name: local}``):
  the numba kernel on this machine's cores, in this process.  Nothing to start.
- :class:`neuroevo.backends.dask_cluster.DaskBackend` (``backend: {name: dask}``): the population is
  split into contiguous batches that Dask workers evaluate with the same
  kernel.  Imported lazily, so a local run never imports ``distributed``.

Both satisfy the :class:`Backend` protocol and give **bit-identical** metrics:
a batch of rows ``i:j`` is evaluated as
``evaluate(genes[i:j], ..., index_offset=i)``, and every random stream of the
kernel is keyed by the *global* individual index (``docs/architecture.md``,
"Determinism rules"), so neither the batch split nor the worker count nor the
thread count can change a bit.

What a backend needs to know about the evaluation is an :class:`EvalSpec`
(plain data, cheap to ship to a worker); the *evaluator* it calls on each
batch, and the helpers every backend shares, are in :mod:`neuroevo.backends.spec`.
"""

from __future__ import annotations

from typing import Any, Mapping

from neuroevo.errors import UserError
from neuroevo.backends.local import Backend, LocalBackend
from neuroevo.backends.spec import (EvalSpec, Evaluator, auto_batch_count, batch_ranges, build_spec,
                                    built_objects, check_genes, concat_metrics, default_evaluator,
                                    metrics_from_dict, metrics_to_dict, spec_from_config)

__all__ = ["Backend", "LocalBackend", "EvalSpec", "Evaluator", "make_backend", "build_spec",
           "spec_from_config", "built_objects", "default_evaluator", "check_genes", "auto_batch_count",
           "batch_ranges", "concat_metrics", "metrics_to_dict", "metrics_from_dict"]


def _get(section: Any, key: str, default: Any = None) -> Any:
    if section is None:
        return default
    if isinstance(section, Mapping):
        return section.get(key, default)
    return getattr(section, key, default)


def make_backend(config_section: Any, spec: EvalSpec, *, evaluator: Evaluator | None = None) -> Backend:
    """The backend a config's ``backend`` section asks for.

    ``config_section`` is a dict or a model (``neuroevo.config.backend``:
    ``LocalBackendConfig``, ``DaskBackendConfig``) with the keys
    ``name``: ``"local"`` (default) or ``"dask"``; for local,
    ``threads`` (numba threads; None: all cores); for dask, ``scheduler``
    (``"tcp://HOST:PORT"`` of a running cluster; when given, ``workers`` is
    ignored), ``workers`` (start a ``LocalCluster`` of that many worker
    processes), ``threads_per_worker`` and ``batch_size`` (individuals per
    batch; None: automatic).  ``None`` gives the local backend.
    """
    kind = _get(config_section, "name") or "local"
    if kind == "local":
        return LocalBackend(spec, threads=_get(config_section, "threads"), evaluator=evaluator)
    if kind == "dask":
        from neuroevo.backends.dask_cluster import DaskBackend

        scheduler = _get(config_section, "scheduler")
        return DaskBackend(
            spec,
            scheduler=scheduler,
            workers=None if scheduler else _get(config_section, "workers"),
            batch_size=_get(config_section, "batch_size"),
            threads_per_worker=_get(config_section, "threads_per_worker") or _get(config_section, "threads") or 1,
            evaluator=evaluator,
        )
    raise UserError(f"backend.name: expected 'local' or 'dask', got {kind!r}")

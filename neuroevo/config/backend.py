"""The ``backend:`` and ``checkpoint:`` sections: where a generation is evaluated and how
often a run is saved.  Both are result-neutral (they may change between a run and its resume).

Example::

    backend: {name: local, threads: 2}
    backend: {name: dask, scheduler: tcp://10.0.0.5:8786, batch_size: 16}
    checkpoint: {interval: 1, keep: 3}

The runtime classes these sections configure are ``neuroevo.backends.LocalBackend``
and ``neuroevo.backends.dask_cluster.DaskBackend``.
"""
from __future__ import annotations

from typing import Annotated, Literal, Optional, Union

from pydantic import Field

from neuroevo.config.base import StrictModel

__all__ = ["CheckpointConfig", "LocalBackendConfig", "DaskBackendConfig", "BackendConfig"]


class CheckpointConfig(StrictModel):
    """A checkpoint after every ``interval`` generations (and the last); the newest ``keep`` are kept."""
    interval: int = Field(1, ge=1)
    keep: int = Field(3, ge=1)


class LocalBackendConfig(StrictModel):
    """``name: local``: the numba kernel in this process; ``threads``: numba threads (null: all cores)."""
    name: Literal["local"]
    threads: Optional[int] = Field(None, ge=1)


class DaskBackendConfig(StrictModel):
    """``name: dask``: dask.distributed; ``scheduler`` address (tcp://HOST:PORT), or
    (null) a LocalCluster of ``workers`` workers with ``threads_per_worker`` each;
    ``batch_size``: genomes per task (null: a few batches per worker)."""
    name: Literal["dask"]
    scheduler: Optional[str] = None
    workers: int = Field(2, ge=1)
    threads_per_worker: int = Field(1, ge=1)
    batch_size: Optional[int] = Field(None, ge=1)


BackendConfig = Annotated[Union[LocalBackendConfig, DaskBackendConfig],
                          Field(discriminator="name")]

"""Batch splits, local and on Dask, with encoder noise on (issue 13): the noise is keyed by
the global individual index, so rows i:j must be evaluated with index_offset=i.  With the
noise off the offset has no effect and a test could not tell; here it is on, and a
negative control (every batch at offset 0) must differ."""
from __future__ import annotations

import logging

import numpy as np
import pytest

from neuroevo.backends import (EvalSpec, LocalBackend, batch_ranges, built_objects, concat_metrics,
                               default_evaluator, metrics_from_dict)

SPEC = EvalSpec(encoding="direct", encoding_params={"n_cmd": 2, "n_inter": 4},
                task={"name": "hold", "episodes": 2, "duration_s": 0.4, "settle_s": 0.1,
                      "encoder_noise_sigma": 0.3},
                plant={}, seed=13)
N_POP, GEN = 7, 2


def offset_zero_evaluator(spec, genes, generation, index_offset, threads):
    """The bug the tests must catch: every batch evaluated as if it started at row 0."""
    return default_evaluator(spec, genes, generation, 0, threads)


def _genes():
    encoding, _, _ = built_objects(SPEC)
    return encoding.random_genomes(np.random.default_rng(21), N_POP)


def _differs(a, b) -> bool:
    da, db = a.as_dict(), b.as_dict()
    return any(np.asarray(da[k]).tobytes() != np.asarray(db[k]).tobytes() for k in da)


@pytest.fixture(scope="module")
def whole():
    return LocalBackend(SPEC, threads=1).evaluate(_genes(), GEN)


def test_noise_is_on_and_matters(whole):
    quiet = EvalSpec(**{**SPEC.to_dict(), "task": {**SPEC.task, "encoder_noise_sigma": 0.0}})
    assert _differs(whole, LocalBackend(quiet, threads=1).evaluate(_genes(), GEN))


@pytest.mark.parametrize("batch_size", [1, 3, 4])
def test_local_batches_with_offsets_equal_one_call(whole, batch_size, assert_same_metrics):
    from neuroevo.sim.evaluate import Metrics
    g = _genes()
    ranges = batch_ranges(N_POP, batch_size=batch_size)
    parts = [default_evaluator(SPEC, g[i:j], GEN, i, 1).as_dict() for i, j in ranges]
    assert_same_metrics(whole, metrics_from_dict(Metrics, concat_metrics(parts)))
    # negative control: the same batches all at offset 0 give other noise, other metrics
    bad = [offset_zero_evaluator(SPEC, g[i:j], GEN, i, 1).as_dict() for i, j in ranges]
    assert _differs(whole, metrics_from_dict(Metrics, concat_metrics(bad)))


@pytest.fixture(scope="module")
def cluster():
    import distributed  # a hard dependency: missing, the test fails
    c = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                 dashboard_address=":0", silence_logs=logging.ERROR)
    try:
        yield c
    finally:
        c.close()


@pytest.mark.parametrize("batch_size", [None, 1, 3])
def test_dask_with_noise_equals_local(cluster, whole, batch_size, assert_same_metrics):
    from neuroevo.backends.dask_cluster import DaskBackend
    with DaskBackend(SPEC, scheduler=cluster.scheduler_address, batch_size=batch_size,
                     batches_per_worker=2) as be:
        assert len(be.batches(N_POP)) > 1
        assert_same_metrics(be.evaluate(_genes(), GEN), whole)


def test_dask_negative_control_offset_zero_differs(cluster, whole):
    from neuroevo.backends.dask_cluster import DaskBackend
    with DaskBackend(SPEC, scheduler=cluster.scheduler_address, batch_size=3,
                     evaluator=offset_zero_evaluator) as be:
        assert _differs(be.evaluate(_genes(), GEN), whole)

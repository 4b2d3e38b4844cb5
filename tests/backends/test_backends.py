"""Tests of neuroevo.backends: spec, batch split, metric concatenation, LocalBackend.

``standin_evaluator`` is a small numba kernel with the evaluator contract of
``neuroevo.backends`` (noise keyed by the *global* individual index, like the
real closed-loop kernel); ``tests/test_dask.py`` imports it too, and Dask
worker processes import it by reference from this module.
"""

from __future__ import annotations

import os
from typing import NamedTuple

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit, prange

from neuroevo.backends import (
    Backend,
    EvalSpec,
    LocalBackend,
    auto_batch_count,
    batch_ranges,
    concat_metrics,
    make_backend,
    metrics_from_dict,
)
from neuroevo.errors import UserError


# ----------------------------------------------------------------------------- stand-in
class StandinMetrics(NamedTuple):
    """Two named arrays ``(n_pop, n_episodes)``, like ``neuroevo.sim.evaluate``'s metrics."""
    error: np.ndarray
    spikes: np.ndarray

    def as_dict(self) -> dict:
        return self._asdict()


@njit(parallel=True, cache=True)
def _standin_kernel(genes, noise, out_err, out_spk):
    n_pop, n_genes = genes.shape
    n_ep, n_steps = noise.shape[1], noise.shape[2]
    for k in prange(n_pop * n_ep):
        i = k // n_ep
        e = k - i * n_ep
        acc = 0.0
        spk = 0.0
        for t in range(n_steps):
            acc = 0.9 * acc + genes[i, t % n_genes] * noise[i, e, t]
            if acc > 0.5:
                spk += 1.0
                acc -= 0.5
        out_err[i, e] = acc
        out_spk[i, e] = spk


def standin_evaluator(spec, genes, generation, index_offset, threads):
    """Evaluator contract of ``neuroevo.backends``; noise keyed by the global index.

    ``spec.task`` may hold ``episodes`` (default 2), ``steps`` (default 50),
    ``sleep_s`` (seconds slept per batch, to make a generation last) and
    ``kill_marker`` (a path: the first batch of more than one individual that
    finds it absent creates it and kills its own worker process).
    """
    task = dict(spec.task)
    marker = task.get("kill_marker")
    if marker and genes.shape[0] > 1:
        try:
            fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            pass
        else:
            os.write(fd, str(os.getpid()).encode())
            os.close(fd)
            os._exit(1)  # a worker lost in the middle of a generation
    if task.get("sleep_s"):
        import time

        time.sleep(float(task["sleep_s"]))
    n_ep, n_steps = int(task.get("episodes", 2)), int(task.get("steps", 50))
    n = genes.shape[0]
    noise = np.empty((n, n_ep, n_steps))
    for i in range(n):
        for e in range(n_ep):
            rng = np.random.default_rng(np.random.SeedSequence([spec.seed, generation, index_offset + i, e]))
            noise[i, e] = rng.standard_normal(n_steps)
    err = np.empty((n, n_ep))
    spk = np.empty((n, n_ep))
    old = numba.get_num_threads()
    numba.set_num_threads(threads if threads else numba.config.NUMBA_NUM_THREADS)
    try:
        _standin_kernel(np.ascontiguousarray(genes), noise, err, spk)
    finally:
        numba.set_num_threads(old)
    return StandinMetrics(err, spk)


def standin_spec(**task) -> EvalSpec:
    return EvalSpec(encoding="standin", encoding_params={"n": 1}, task=task, plant={}, seed=7)


def random_genes(n_pop: int, n_genes: int = 6, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1.0, 1.0, (n_pop, n_genes))


# ----------------------------------------------------------------------------- batches
@given(n_pop=st.integers(1, 500), k=st.integers(1, 40))
@settings(max_examples=60, deadline=None)
def test_batch_ranges_by_count_cover_in_order(n_pop, k):
    r = batch_ranges(n_pop, n_batches=k)
    assert r[0][0] == 0 and r[-1][1] == n_pop
    assert all(a[1] == b[0] for a, b in zip(r, r[1:]))
    sizes = [j - i for i, j in r]
    assert min(sizes) >= 1 and max(sizes) - min(sizes) <= 1
    assert len(r) == min(k, n_pop)


@given(n_pop=st.integers(1, 500), b=st.integers(1, 600))
@settings(max_examples=60, deadline=None)
def test_batch_ranges_by_size(n_pop, b):
    r = batch_ranges(n_pop, batch_size=b)
    assert r[0][0] == 0 and r[-1][1] == n_pop
    assert all(a[1] == c[0] for a, c in zip(r, r[1:]))
    assert all(j - i == b for i, j in r[:-1]) and 1 <= r[-1][1] - r[-1][0] <= b


def test_batch_ranges_refuse_bad_arguments():
    with pytest.raises(ValueError):
        batch_ranges(0, n_batches=1)
    with pytest.raises(ValueError):
        batch_ranges(10)
    with pytest.raises(ValueError):
        batch_ranges(10, n_batches=2, batch_size=3)
    with pytest.raises(ValueError):
        batch_ranges(10, batch_size=0)


def test_auto_batch_count():
    assert auto_batch_count(2000, 2) == 8
    assert auto_batch_count(2000, 2, per_worker=3) == 6
    assert auto_batch_count(3, 4) == 3  # never more batches than individuals
    assert auto_batch_count(2000, 2, per_worker=2) == 4
    assert auto_batch_count(10, 0) == 1


# ----------------------------------------------------------------------------- spec
def test_spec_round_trip_and_digest():
    s = EvalSpec(encoding="direct", encoding_params={"n_inter": 8}, task={"name": "hold", "episodes": 2},
                 plant={"mass_kg": 0.5}, seed=3)
    t = EvalSpec.from_dict(s.to_dict())
    assert t == s and t.digest() == s.digest()
    assert len(s.digest()) == 64
    other = EvalSpec.from_dict({**s.to_dict(), "seed": 4})
    assert other.digest() != s.digest()
    # the digest does not depend on key order
    u = EvalSpec(encoding="direct", encoding_params={"n_inter": 8}, task={"episodes": 2, "name": "hold"},
                 plant={"mass_kg": 0.5}, seed=3)
    assert u.digest() == s.digest()


@pytest.mark.parametrize("bad, what", [
    ({"encoding": ""}, "encoding"),
    ({"encoding": "d", "seed": -1}, "seed"),
    ({"encoding": "d", "seed": 1.5}, "seed"),
    ({"encoding": "d", "task": {"x": float("nan")}}, "task"),
    ({"encoding": "d", "plant": {"x": object()}}, "plant"),
    ({"encoding": "d", "tsak": {}}, "tsak"),
    ({"seed": 1}, "encoding"),
])
def test_spec_refusals(bad, what):
    with pytest.raises(UserError, match=what) as ei:
        EvalSpec.from_dict(bad)
    assert "\n" not in str(ei.value)


# ----------------------------------------------------------------------------- metrics
def test_concat_metrics_keeps_order_and_names():
    a = {"x": np.arange(4.0).reshape(2, 2), "y": np.zeros((2, 2))}
    b = {"x": np.arange(4.0, 6.0).reshape(1, 2), "y": np.ones((1, 2))}
    m = concat_metrics([a, b])
    assert list(m) == ["x", "y"]
    np.testing.assert_array_equal(m["x"], np.arange(6.0).reshape(3, 2))
    with pytest.raises(ValueError):
        concat_metrics([a, {"x": b["x"]}])
    with pytest.raises(ValueError):
        concat_metrics([])
    r = metrics_from_dict(StandinMetrics, {"error": m["x"], "spikes": m["y"]})
    assert isinstance(r, StandinMetrics) and r.error.shape == (3, 2)


# ----------------------------------------------------------------------------- local
def test_standin_depends_on_global_index():
    """The split tests below could not fail if the index offset were ignored."""
    spec = standin_spec()
    g = random_genes(4)
    g2 = np.vstack([g[:2], g[:2]])
    m = standin_evaluator(spec, g2, 0, 0, 1)
    assert m.error[0].tobytes() != m.error[2].tobytes()


def test_local_backend_split_equals_whole(assert_same_metrics):
    spec = standin_spec(episodes=3)
    g = random_genes(9)
    with LocalBackend(spec, threads=2, evaluator=standin_evaluator) as be:
        assert isinstance(be, Backend)
        whole = be.evaluate(g, 5)
    parts = [standin_evaluator(spec, g[i:j], 5, i, 1) for i, j in batch_ranges(9, batch_size=4)]
    joined = StandinMetrics(**concat_metrics([p.as_dict() for p in parts]))
    assert_same_metrics(whole, joined)
    assert whole.error.shape == (9, 3)


def test_local_backend_threads_refused():
    with pytest.raises(UserError, match="backend.threads"):
        LocalBackend(standin_spec(), threads=0)


def test_local_backend_closed():
    be = LocalBackend(standin_spec(), evaluator=standin_evaluator)
    be.close()
    with pytest.raises(RuntimeError):
        be.evaluate(random_genes(2), 0)


def test_make_backend_local_and_unknown():
    be = make_backend({"name": "local", "threads": 1}, standin_spec(), evaluator=standin_evaluator)
    assert isinstance(be, LocalBackend) and be.threads == 1
    assert isinstance(make_backend(None, standin_spec(), evaluator=standin_evaluator), LocalBackend)
    with pytest.raises(UserError, match="backend.name"):
        make_backend({"name": "spark"}, standin_spec())


def test_local_backend_refuses_bad_spec_at_construction():
    with pytest.raises(UserError, match="no-such-encoding"):
        LocalBackend(EvalSpec(encoding="no-such-encoding", task={"name": "hold"}))


def test_spec_from_config_round_trips_the_task():
    from neuroevo.backends import spec_from_config
    from neuroevo.config import ExperimentConfig
    from neuroevo.sim.tasks import make_task

    cfg = ExperimentConfig(seed=11, population=8)
    spec = spec_from_config(cfg)
    assert spec.seed == 11 and spec.encoding == cfg.encoding.name
    assert make_task(dict(spec.task)) == cfg.task
    assert EvalSpec.from_dict(spec.to_dict()).digest() == spec.digest()


def test_make_backend_from_config_section():
    from neuroevo.config import ExperimentConfig

    cfg = ExperimentConfig(backend={"name": "local", "threads": 2})
    be = make_backend(cfg.backend, standin_spec(), evaluator=standin_evaluator)
    assert isinstance(be, LocalBackend) and be.threads == 2


def test_real_evaluate_batches_with_offsets_equal_one_call(assert_same_metrics):
    """The contract DaskBackend rests on, with the real kernel: rows i:j evaluated
    with index_offset=i, concatenated, equal one call bit for bit."""
    from neuroevo.backends import built_objects, default_evaluator
    from neuroevo.sim.evaluate import Metrics

    spec = EvalSpec(encoding="direct", task={"name": "hold", "episodes": 2, "duration_s": 0.3, "settle_s": 0.1},
                    seed=9)
    encoding, _, _ = built_objects(spec)
    g = encoding.random_genomes(np.random.default_rng(4), 7)
    whole = LocalBackend(spec, threads=2).evaluate(g, 1)
    parts = [default_evaluator(spec, g[i:j], 1, i, 1).as_dict() for i, j in batch_ranges(7, batch_size=3)]
    assert_same_metrics(whole, metrics_from_dict(Metrics, concat_metrics(parts)))
    assert isinstance(whole, Metrics) and whole.error_rms.shape == (7, 2)


@pytest.mark.parametrize("spec_kw, what", [
    ({"encoding": "direct", "task": {"name": "hold"}, "plant": {"mass_kg": -1.0}}, "mass_kg"),
    ({"encoding": "direct", "task": {"name": "hold", "episodes": 0}}, "episodes"),
    ({"encoding": "direct", "encoding_params": {"n_inter": "many"}, "task": {"name": "hold"}}, "n_inter"),
])
def test_bad_spec_parts_are_one_line_user_errors(spec_kw, what):
    with pytest.raises(UserError, match=what) as ei:
        LocalBackend(EvalSpec(**spec_kw))
    assert "\n" not in str(ei.value)

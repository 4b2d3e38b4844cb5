"""Fixtures shared by the test packages (tests/<package>/ mirror the source packages).

- ``tiny_experiment``: writes the smallest real experiment (6 individuals, a
  2-command 2-interneuron direct network, one 0.5 s hold episode: a generation
  in well under a second once compiled) with top-level keys replaced; returns its path.
- ``encoding_name``, ``task_name``, ``algorithm_name``: parametrised over the
  registries (``genomes.ENCODINGS``, ``neuroevo.sim.tasks.TASKS``,
  ``neuroevo.evolution.algorithms.ALGORITHMS``), so that a new entry is tested
  without editing a test.
- helpers that several test modules used to copy (session-scoped, so hypothesis
  tests may take them): ``assert_same_metrics`` (two ``Metrics`` equal bit for bit),
  and ``run_kernel`` (one closed-loop kernel on a task's episodes).
"""
import copy
import pathlib

import numpy as np
import pytest
import yaml

#: The tiny experiment (``tiny_experiment`` writes it).
TINY_EXPERIMENT = {
    "name": "tiny",
    "seed": 2,
    "population": 6,
    "generations": 2,
    "encoding": {"name": "direct", "params": {"n_cmd": 2, "n_inter": 2}},
    "task": {"name": "hold", "episodes": 1, "duration_s": 0.5, "settle_s": 0.2},
}


def _registry(name):
    if name == "encodings":
        from genomes import ENCODINGS
        return sorted(ENCODINGS)
    if name == "tasks":
        from neuroevo.sim.tasks import TASKS
        return sorted(TASKS)
    from neuroevo.evolution.algorithms import ALGORITHMS
    return sorted(ALGORITHMS)


@pytest.fixture
def tiny_experiment(tmp_path):
    """``write(file_name="tiny.yaml", **keys) -> path``: the tiny experiment with the
    given top-level keys replaced (a nested section is replaced whole), in ``tmp_path``."""
    def write(file_name: str = "tiny.yaml", **keys) -> pathlib.Path:
        data = copy.deepcopy(TINY_EXPERIMENT)
        data.update(keys)
        path = tmp_path / file_name
        path.write_text(yaml.safe_dump(data, sort_keys=False, default_flow_style=None))
        return path
    return write


@pytest.fixture(params=_registry("encodings"))
def encoding_name(request) -> str:
    """Every name of ``genomes.ENCODINGS``."""
    return request.param


@pytest.fixture(params=_registry("tasks"))
def task_name(request) -> str:
    """Every name of ``neuroevo.sim.tasks.TASKS``."""
    return request.param


@pytest.fixture(params=_registry("algorithms"))
def algorithm_name(request) -> str:
    """Every name of ``neuroevo.evolution.algorithms.ALGORITHMS``."""
    return request.param


def same_metrics(a, b) -> None:
    """Bit-for-bit equality of two metrics objects (``Metrics``: names, shapes, dtypes, bytes)."""
    da, db = a.as_dict(), b.as_dict()
    assert list(da) == list(db)
    for k in da:
        x, y = np.asarray(da[k]), np.asarray(db[k])
        assert x.shape == y.shape and x.dtype == y.dtype, k
        assert x.tobytes() == y.tobytes(), f"metric {k} differs"


def kernel_run(net, params, ep, kernel: str = "pair", **kw):
    """One closed-loop kernel (``neuroevo.sim.evaluate.KERNELS``: ``"pair"`` or
    ``"lockstep"``) on ``net`` (NetworkArrays), the plant ``params`` and a task's episodes
    ``ep``: ``(scalars, spikes_per_mu, diverged, trace)``; ``kw``: ``record=``, ``noise=``,
    ``parallel=``."""
    from neuroevo.sim.evaluate import kernel_function
    pa = params.kernel_arrays()
    return kernel_function(kernel)(net, pa.pj, pa.pmu, pa.pm, ep.theta0, ep.omega0, ep.target,
                                   ep.ext_torque, ep.settle_steps, **kw)


@pytest.fixture(scope="session")
def assert_same_metrics():
    """``check(a, b)``: :func:`same_metrics`."""
    return same_metrics


@pytest.fixture(scope="session")
def run_kernel():
    """``run(net, params, ep, kernel="pair", **kw)``: :func:`kernel_run`."""
    return kernel_run

"""The lockstep kernel's thread pool: how pairs are cut into ranges, and that the cut
never changes a bit (issue 22 §5: the ``prange`` wrapper was replaced by a pool of
Python threads over a ``nogil`` block kernel).

The expected ranges are counted by hand; the expected metrics and traces are those of
the per-pair reference kernel (:mod:`neuroevo.sim.closed_loop`), a separate
implementation.
"""

import numba
import numpy as np
import pytest

import genomes
from neuroevo.sim.closed_loop import METRIC_NAMES, run_closed_loop
from neuroevo.sim.evaluate import numba_threads
from neuroevo.sim.lockstep import _block_ranges, run_lockstep
from neuroevo.sim.tasks import HoldTask
from plant import PlantParams

PLANT = PlantParams()


def assert_same(a, b):
    """Every metric, spike count, divergence flag and trace value, bit for bit."""
    for k in METRIC_NAMES:
        assert np.array_equal(a[0][k], b[0][k]), k
    assert np.array_equal(a[1], b[1]) and np.array_equal(a[2], b[2])
    assert a[3].shape == b[3].shape and np.array_equal(a[3], b[3])


@pytest.mark.parametrize("n_pairs, block, n_tasks, expected", [
    # 3 blocks (8, 8, 4 pairs) for 8 tasks: one range a block, the last one ragged
    (20, 8, 8, [(0, 8), (8, 16), (16, 20)]),
    # 13 blocks in 4 ranges: cuts at blocks 13*t//4 = 0, 3, 6, 9 (pairs 0, 24, 48, 72)
    (100, 8, 4, [(0, 24), (24, 48), (48, 72), (72, 100)]),
    # 10 blocks of 4 (the last of 3 pairs) in 8 ranges: blocks 0, 1, 2, 3, 5, 6, 7, 8
    (39, 4, 8, [(0, 4), (4, 8), (8, 12), (12, 20), (20, 24), (24, 28), (28, 32), (32, 39)]),
    (5, 8, 4, [(0, 5)]),  # one short block
    (1, 1, 1, [(0, 1)]),
])
def test_block_ranges_counted_by_hand(n_pairs, block, n_tasks, expected):
    assert _block_ranges(n_pairs, block, n_tasks) == expected


@pytest.mark.parametrize("n_pairs, block, n_tasks", [(39, 4, 8), (4000, 8, 8), (27, 13, 3),
                                                      (7, 1, 16), (64, 8, 2)])
def test_block_ranges_cover_every_pair_once_in_whole_blocks(n_pairs, block, n_tasks):
    r = _block_ranges(n_pairs, block, n_tasks)
    assert r[0][0] == 0 and r[-1][1] == n_pairs
    assert all(a[1] == b[0] for a, b in zip(r, r[1:]))  # contiguous, no gap, no overlap
    assert all(q0 < q1 for q0, q1 in r)
    assert all(q0 % block == 0 for q0, _ in r)  # every range starts on a block
    assert len(r) <= n_tasks


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 numba threads")
@pytest.mark.parametrize("block", [4, 8])
def test_two_threads_give_the_reference_bits(block):
    """13 individuals x 3 episodes = 39 pairs: 8 ranges on 2 threads, ragged last block."""
    enc = genomes.make_encoding("direct")
    net = enc.decode(enc.random_genomes(np.random.default_rng(11), 13))
    ep = HoldTask(episodes=3, duration_s=0.4, settle_s=0.1).make_episodes(2, 0, PLANT.dt_s)
    pa = PLANT.kernel_arrays()
    args = (net, pa.pj, pa.pmu, pa.pm, ep.theta0, ep.omega0, ep.target, ep.ext_torque,
            ep.settle_steps, None)
    ref = run_closed_loop(*args, record=True)
    with numba_threads(2):
        two = run_lockstep(*args, record=True, parallel=True, block=block)
        again = run_lockstep(*args, record=True, parallel=True, block=block)
    with numba_threads(1):
        one = run_lockstep(*args, record=True, parallel=True, block=block)
    serial = run_lockstep(*args, record=True, parallel=False, block=block)
    assert ref[1].sum() > 0
    for res in (two, again, one, serial):
        assert_same(ref, res)

"""``plant.jit.select``: a branch-free ``a if cond else b`` for kernels (issue 22, session 4).

The lockstep kernel's LIF loop uses it instead of ternaries (numba lowers those to
branches, which LLVM vectorised with slow masked stores).  It must return exactly one
of its operands, bit for bit, for every value a neuron's state can take: the expected
values are Python's own ternary on the same inputs.
"""

import math

import numpy as np
import pytest
from numba import njit

from plant.jit import select


@njit(cache=False)
def _select_f(c, a, b, out):
    for i in range(c.shape[0]):
        out[i] = select(c[i], a[i], b[i])


@njit(cache=False)
def _select_i(c, a, b, out):
    for i in range(c.shape[0]):
        out[i] = select(c[i], np.int64(a[i]), np.int64(b[i]))


@njit(cache=False)
def _nested(held, fire, r, n_ref):
    """The LIF refractory update, as the kernel writes it."""
    return select(held, r - 1, select(fire, n_ref, r))


SPECIAL = np.array([0.0, -0.0, 1.5, -65.0, math.inf, -math.inf, math.nan, 5e-324,
                    np.nextafter(-50.0, 0.0), 1e308])


def test_float_operands_come_back_bit_for_bit():
    a = np.repeat(SPECIAL, SPECIAL.size)
    b = np.tile(SPECIAL[::-1], SPECIAL.size)
    for c in (np.ones(a.size, np.bool_), np.zeros(a.size, np.bool_),
              np.arange(a.size) % 3 == 0):
        out = np.empty_like(a)
        _select_f(c, a, b, out)
        expected = np.array([x if ci else y for ci, x, y in zip(c, a, b)])
        assert out.view(np.int64).tolist() == expected.view(np.int64).tolist()  # -0.0, NaN bits


def test_integer_operands_and_the_refractory_update():
    c = np.array([True, False, True, False])
    a = np.array([3, -7, 2**40, 0])
    b = np.array([-1, 9, 5, -(2**50)])
    out = np.empty(4, np.int64)
    _select_i(c, a, b, out)
    assert out.tolist() == [3, 9, 2**40, -(2**50)]
    # held: count down; fired: n_ref; else unchanged (genomes.neurons.lif_step's rule)
    assert _nested(True, False, 3, 2) == 2
    assert _nested(False, True, 0, 2) == 2
    assert _nested(False, False, 0, 2) == 0


def test_operands_of_different_types_are_refused():
    @njit(cache=False)
    def mixed(c):
        return select(c, 1.0, 2)

    with pytest.raises(Exception, match="select"):
        mixed(True)

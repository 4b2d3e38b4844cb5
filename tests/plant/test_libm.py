"""plant.libm: numpy-shaped exp, expm1, sin, pow with the C library's bits (issue 19).

The reference is Python's ``math`` module, which calls the same C functions:
equality is bit for bit.  numpy's own ufuncs are not the reference: their loops
are chosen per CPU (that is why the module exists).
"""
import math

import numpy as np
import pytest

from plant import libm


@pytest.mark.parametrize("name", ["exp", "expm1", "sin"])
def test_elementwise_equals_math_bit_for_bit(name):
    rng = np.random.default_rng(0)
    x = rng.uniform(-20.0, 3.0, (7, 301))
    got = getattr(libm, name)(x)
    assert got.shape == x.shape and got.dtype == np.float64
    want = np.array([getattr(math, name)(v) for v in x.ravel().tolist()]).reshape(x.shape)
    assert np.array_equal(got, want)


def test_pow_broadcasts_and_equals_math():
    frac = np.linspace(0.0, 1.0, 17)
    got = libm.pow(30.0, frac)
    assert np.array_equal(got, np.array([math.pow(30.0, f) for f in frac.tolist()]))
    assert libm.pow(2.0, 10.0) == 1024.0


def test_by_hand_and_scalars():
    assert libm.exp(0.0) == 1.0 and libm.exp(0.0).shape == ()
    assert libm.expm1(np.array([0.0, -0.0])).tolist() == [0.0, -0.0]
    assert libm.sin(np.zeros(3)).tolist() == [0.0, 0.0, 0.0]
    x = np.arange(6.0).reshape(2, 3)[:, ::2]           # a strided view
    assert np.array_equal(libm.exp(x), np.array([[math.exp(0.0), math.exp(2.0)],
                                                 [math.exp(3.0), math.exp(5.0)]]))

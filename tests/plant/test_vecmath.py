"""plant.vecmath.exp_v: accuracy against math.exp, special values, and that a
numba loop calling it compiles to SIMD code with no call to libm's exp.

The loops whose machine code is inspected are compiled without the on-disk
cache: numba cannot show the assembly of code loaded from it.
"""

import math
import platform
import re

import numpy as np
import pytest
from numba import njit, typeof

from plant.vecmath import exp_v

_flags = dict(error_model="numpy", _nrt=False)  # plant.jit.law, minus the cache


@njit(**_flags)
def exp_v_loop(x, y):
    for i in range(x.size):
        y[i] = exp_v(x[i])


@njit(**_flags)
def exp_v_select_loop(x, y):
    for i in range(x.size):
        y[i] = exp_v(x[i]) if x[i] > 0 else x[i] * 2


@njit(**_flags)
def libm_exp_loop(x, y):
    for i in range(x.size):
        y[i] = math.exp(x[i])


def _exp_v_array(x):
    y = np.empty_like(x)
    exp_v_loop(x, y)
    return y


def _math_exp(x):
    out = np.empty_like(x)
    for i, v in enumerate(x.tolist()):
        try:
            out[i] = math.exp(v)
        except OverflowError:
            out[i] = math.inf
    return out


def _ulps(a, b):
    """Distance in units in the last place; a, b finite or inf, >= 0."""
    return np.abs(a.view(np.int64) - b.view(np.int64))


def _points():
    rng = np.random.default_rng(20240601)
    return np.concatenate([
        rng.uniform(-745.0, 709.78, 500_000),      # the whole finite range
        rng.uniform(-1.0, 1.0, 400_000),           # dense near 0
        rng.uniform(-745.13, -708.4, 50_000),      # subnormal results
        rng.uniform(-1e-6, 1e-6, 50_000),          # tiny arguments
    ])


def test_accuracy_against_math_exp():
    x = _points()
    d = _ulps(_exp_v_array(x), _math_exp(x))
    assert d.max() <= 2, (x[d.argmax()], d.max())
    assert d.mean() < 0.25
    sub = slice(900_000, 950_000)
    assert _ulps(_exp_v_array(x[sub]), _math_exp(x[sub])).max() <= 2  # subnormals not flushed


_X_MAX = 709.782712893384
_X_MIN = -745.1332191019412
SPECIAL = [
    (0.0, 1.0),
    (-0.0, 1.0),
    (math.inf, math.inf),
    (-math.inf, 0.0),
    (_X_MAX, math.exp(_X_MAX)),                     # the largest finite exp
    (np.nextafter(_X_MAX, math.inf), math.inf),
    (710.0, math.inf),
    (1e308, math.inf),
    (_X_MIN, 0.0),
    (np.nextafter(_X_MIN, 0.0), 5e-324),            # the smallest subnormal
    (-745.0, math.exp(-745.0)),
    (-720.0, math.exp(-720.0)),
    (np.nextafter(_X_MIN, -math.inf), 0.0),
    (-1e308, 0.0),
    (5e-324, 1.0),
    (-5e-324, 1.0),
    (-1.0, math.exp(-1.0)),
]


@pytest.mark.parametrize("x, want", SPECIAL)
def test_special_values_scalar(x, want):
    assert exp_v(x) == want


def test_special_values_in_vector_loop():
    # enough copies that the values go through the SIMD body, not only the tail
    x = np.array([v for v, _ in SPECIAL] * 8)
    want = np.array([w for _, w in SPECIAL] * 8)
    np.testing.assert_array_equal(_exp_v_array(x), want)


def test_nan():
    assert math.isnan(exp_v(math.nan))
    assert np.isnan(_exp_v_array(np.full(64, np.nan))).all()


def test_scalar_and_simd_agree_bit_for_bit():
    x = _points()[::500]
    y = _exp_v_array(x)
    assert np.array_equal(np.array([exp_v(v) for v in x.tolist()]), y)


def _asm(dispatcher, *args):
    dispatcher(*args)
    return dispatcher.inspect_asm(tuple(typeof(a) for a in args))


x86_only = pytest.mark.skipif(platform.machine().lower() not in ("x86_64", "amd64"),
                              reason="inspects x86-64 assembly")
_PACKED_MUL = re.compile(r"\bvmulpd\s[^\n]*%[yz]mm\d+")
_EXP_CALL = re.compile(r"movabsq\s+\$exp\b")


@x86_only
@pytest.mark.parametrize("loop", [exp_v_loop, exp_v_select_loop])
def test_loop_is_vectorised_without_exp_calls(loop):
    x = np.linspace(-5.0, 5.0, 1000)
    asm = _asm(loop, x, np.empty_like(x))
    assert _PACKED_MUL.search(asm)
    assert not _EXP_CALL.search(asm)


@x86_only
def test_libm_loop_calls_exp():
    # the control for the check above: math.exp in a loop is a libm call
    x = np.linspace(-5.0, 5.0, 1000)
    assert _EXP_CALL.search(_asm(libm_exp_loop, x, np.empty_like(x)))


def test_no_fast_math_flags():
    # no FMA contraction or reassociation: results do not depend on the CPU.
    # The loop's optimised IR holds exp_v inlined (exp_v's own IR is not
    # inspectable once it comes from the cache).
    x = np.ones(8)
    exp_v_loop(x, np.empty_like(x))
    ir = exp_v_loop.inspect_llvm((typeof(x), typeof(x)))
    fp_ops = [ln for ln in ir.splitlines() if re.search(r"= f(add|sub|mul|div|neg|cmp) ", ln)]
    assert len(fp_ops) > 20  # the polynomial is there, i.e. inlined
    assert not [ln for ln in fp_ops if re.search(r"\b(fast|contract|reassoc|afn|arcp|nnan|ninf|nsz)\b", ln)]
    calls = re.findall(r"call [^\n]*?@([\w.]+)\(", ir)
    assert calls and not [c for c in calls if "exp" in c.replace("exp_v_loop", "")], calls

"""Branch-free scalar math that LLVM's loop vectoriser can vectorise.

``exp_v(x)``: ``exp`` for one float64, written so that a numba loop calling it
compiles to packed SIMD code (``vmulpd``/``vaddpd`` on ymm or zmm registers).

Why it exists: ``math.exp`` in a numba loop is a call to libm's ``exp``.  LLVM
widens it to ``llvm.exp.v8f64`` and then expands that back into eight scalar
calls, and a call inside a conditional block (the motor-unit loop of the plant
has several) stops the loop from being vectorised at all.  The usual escape,
Intel's SVML, is not there: the pip llvmlite is not SVML-patched (``numba -s``
shows "llvmlite Using SVML Patched LLVM: False").  ``exp_v`` is small and
contains no calls; numba inlines it into the caller (``law_inline``: LLVM
alone declines to inline into a caller as large as ``plant_step``) and LLVM
vectorises the caller's loop.
"""


from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from plant.jit import law_inline

__all__ = ["exp_v"]


@intrinsic
def _as_float64(typingctx, bits):
    """The float64 whose IEEE-754 bit pattern is the int64 ``bits``."""
    if bits != types.int64:
        return None

    def codegen(context, builder, sig, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(types.int64), codegen


@intrinsic
def _as_int64(typingctx, value):
    """The int64 holding the IEEE-754 bit pattern of the float64 ``value``."""
    if value != types.float64:
        return None

    def codegen(context, builder, sig, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return types.int64(types.float64), codegen


# ln 2 = _LN2_HI + _LN2_LO (fdlibm's split): _LN2_HI has 21 trailing zero bits
# in its significand, so n * _LN2_HI is exact for |n| < 2**21.
_LN2_HI = 6.93147180369123816490e-01  # 0x3FE62E42FEE00000
_LN2_LO = 1.90821492927058770002e-10  # 0x3DEA39EF35793C76
_LOG2_E = 1.44269504088896338700e+00
_ROUND = 6755399441055744.0       # 1.5 * 2**52: (y + _ROUND) - _ROUND rounds y to an integer
_POW2_BIAS = 4503599627371519.0   # 2**52 + 1023: the low bits of m + _POW2_BIAS are m + 1023
_X_MAX = 709.782712893384         # the largest x whose exp is finite
_X_MIN = -745.1332191019412       # exp(x) rounds to 0.0 at and below this
_INF = float("inf")


@law_inline
def _pow2(m):
    """2.0 ** m for an integral float64 m in [-1022, 1023], from its exponent bits."""
    # m + 2**52 + 1023 is exact and its significand bits are m + 1023, so
    # shifting the bit pattern left by 52 drops the old exponent and leaves
    # (m + 1023) << 52: the bit pattern of 2**m.
    return _as_float64(_as_int64(m + _POW2_BIAS) << 52)


@law_inline
def exp_v(x):
    """exp(x) for a float64 x, branch-free; vectorises inside numba loops.

    Method: Cody-Waite range reduction ``x = n ln2 + r``, ``|r| <= ln2/2``
    (``n = round(x / ln2)``, ln2 split into a high part with 21 trailing zero
    bits and a low part), exp(r) by its Taylor polynomial of degree 13,
    its tail evaluated by Estrin's scheme for a short dependency chain
    (remainder < 1e-17 on ``|r| <= 0.347``), evaluated as
    ``1 + (r + r*r*q)`` to keep the low bits, then times ``2**n`` built from
    its exponent bits.  ``2**n`` is applied in two steps, ``2**n1 * 2**n2``
    with ``n1 + n2 = n`` and both halves normal, so results near the top
    (``n = 1024``) and subnormal results (x in about [-745.13, -708.4]) are
    computed, not flushed to 0: the last product rounds to the subnormal.

    Special values: ``x > 709.782712893384`` (the largest x with a finite
    exp) gives inf, ``x < -745.1332191019412`` gives 0.0, NaN gives NaN,
    ``exp_v(0.0) == 1.0`` exactly, ``exp_v(-inf) == 0.0``,
    ``exp_v(inf) == inf``.

    Accuracy (tests/test_vecmath.py, which asserts <= 2 ulp): measured at
    most 1 ulp from ``math.exp`` over 1e6 random points spread over
    [-745, 709.78], dense in [-1, 1] and in the subnormal range; mean
    0.08 ulp (92% of the results equal to ``math.exp``'s).  Latency, one
    exp_v feeding the next: 17 ns (Horner's form took 28, libm's exp 10).

    Only arithmetic, comparisons, selects (the ternaries, which LLVM
    if-converts) and bit casts: no calls, no branches, so the caller's loop
    vectorises whatever else is in it.  Rounding to an integer is the
    ``(y + 1.5 * 2**52) - 1.5 * 2**52`` trick, so there is no float-to-int
    conversion either: that one is scalarised on AVX2 machines (packed
    ``vcvttpd2qq`` needs AVX-512DQ).

    Deterministic across machines: every operation is an IEEE-754 double
    operation in round-to-nearest; numba does not enable fast-math, so the
    IR carries no ``fast``/``contract`` flags and LLVM may neither fuse
    multiply-adds into FMAs nor reassociate, scalar or SIMD alike.  (Checked:
    the AVX-512, AVX2 and SSE2 builds give bit-identical results.)
    """
    # clamp so that n stays in [-1076, 1025]: beyond, the answer is 0 or inf
    # anyway (the selects at the end); NaN passes through both
    xc = 710.0 if x > 710.0 else x
    xc = -746.0 if xc < -746.0 else xc
    n = (xc * _LOG2_E + _ROUND) - _ROUND           # round(x / ln2), as a float
    r = (xc - n * _LN2_HI) - n * _LN2_LO           # |r| <= ln2/2 (+ a hair)
    # q(r) = sum_k r^k / (k + 2)!, k = 0..11, by Estrin's scheme: depth 7
    # multiply-adds instead of Horner's 12 (the unit update has two exps in
    # one dependency chain, so their latency is the plant step's)
    r2 = r * r
    r4 = r2 * r2
    r8 = r4 * r4
    a0 = 0.5 + r * (1.0 / 6.0)
    a1 = 1.0 / 24.0 + r * (1.0 / 120.0)
    a2 = 1.0 / 720.0 + r * (1.0 / 5040.0)
    a3 = 1.0 / 40320.0 + r * (1.0 / 362880.0)
    a4 = 1.0 / 3628800.0 + r * (1.0 / 39916800.0)
    a5 = 1.0 / 479001600.0 + r * (1.0 / 6227020800.0)
    b0 = a0 + r2 * a1
    b1 = a2 + r2 * a3
    b2 = a4 + r2 * a5
    q = (b0 + r4 * b1) + r8 * b2
    p = 1.0 + (r + r2 * q)                         # exp(r), in [0.70, 1.42]
    # n = n1 + n2 with n1, n2 in [-538, 513]: p * 2**n1 is exact and normal,
    # the second product rounds once (to a subnormal, or to inf, if need be)
    n1 = (n * 0.5 + _ROUND) - _ROUND
    n2 = n - n1
    y = (p * _pow2(n1)) * _pow2(n2)
    y = _INF if x > _X_MAX else y
    y = 0.0 if x < _X_MIN else y
    y = x if x != x else y                         # NaN in, NaN out
    return y


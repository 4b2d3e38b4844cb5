"""``exp``, ``expm1``, ``sin``, ``pow`` of float64 arrays by the C library's functions.

Why not numpy's ufuncs: numpy picks its float64 ``exp``, ``log``, ``sin``, ``cos``
loops per CPU at import (``X86_V3``, ``X86_V4`` targets; ``expm1`` and ``power``
on AVX-512 from Intel's SVML), so the same call may give other bits on another
CPU (issue 19).  The kernels call the C library's functions (numba compiles
``math.exp`` to a call of libm's ``exp``), and so does this module: set-up code
whose results reach a kernel (the LIF propagators, the C0 decay factors, a
task's target) then depends on one maths library, not on which vector unit
numpy found.  Where the C library's own bits end is said in
docs/architecture.md ("The same bits on every CPU").

Each function takes an array (or a scalar) and returns a new float64 array of
its shape; the loops are numba kernels (``plant.jit.law``: njit, no allocation).
"""
from __future__ import annotations

import math

import numpy as np

from plant.jit import law

__all__ = ["exp", "expm1", "sin", "pow"]


@law
def _exp(x, out):
    for i in range(x.shape[0]):
        out[i] = math.exp(x[i])


@law
def _expm1(x, out):
    for i in range(x.shape[0]):
        out[i] = math.expm1(x[i])


@law
def _sin(x, out):
    for i in range(x.shape[0]):
        out[i] = math.sin(x[i])


@law
def _pow(x, y, out):
    for i in range(x.shape[0]):
        out[i] = math.pow(x[i], y[i])


def _apply(kernel, *args) -> np.ndarray:
    arrs = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in args))
    flat = [np.ascontiguousarray(a).reshape(-1) for a in arrs]
    out = np.empty(flat[0].shape[0])
    kernel(*flat, out)
    return out.reshape(arrs[0].shape)


def exp(x) -> np.ndarray:
    """``e ** x`` elementwise (libm's ``exp``)."""
    return _apply(_exp, x)


def expm1(x) -> np.ndarray:
    """``e ** x - 1`` elementwise (libm's ``expm1``)."""
    return _apply(_expm1, x)


def sin(x) -> np.ndarray:
    """``sin(x)`` elementwise, x in radians (libm's ``sin``)."""
    return _apply(_sin, x)


def pow(x, y) -> np.ndarray:  # noqa: A001 - the C library's name
    """``x ** y`` elementwise, broadcast (libm's ``pow``)."""
    return _apply(_pow, x, y)

"""The linear algebra of the Cholesky CMA-ES, in numba loops whose summation order is fixed.

Every kernel here is compiled with the project's one numba configuration
(``plant.jit.law``: ``njit(cache=True, error_model="numpy", _nrt=False)``), so it
allocates nothing: the caller passes the output and work arrays.  The kernels
use only ``+ - * /`` and ``math.sqrt``, which IEEE 754 rounds exactly, and every
sum runs in the order written below (index ascending).  numba enables no
fast-math, so LLVM neither reassociates a sum nor fuses a multiply-add: the
elementwise inner loops may become SIMD code, with the same bits as scalar code,
on any x86-64 CPU and under ``NUMBA_CPU_NAME=generic``.  That is what numpy's
``dot``/``@``/``linalg`` (BLAS and LAPACK kernels chosen per CPU, each summing
in its own order) cannot promise: see docs/architecture.md, "Determinism rules".

Storage: the covariance is ``C = R.T @ R`` with ``R (n, n)`` upper triangular,
row-major; ``R[k, j] = L[j, k]`` for the lower Cholesky factor ``L = R.T``, so the
column ``k`` of ``L`` that the updates sweep is the contiguous row ``k`` of ``R``.
Entries below the diagonal of ``R`` are kept at 0.
"""
from __future__ import annotations

import math

from plant.jit import law

__all__ = ["sample_rows", "weighted_mean", "solve_lower", "sum_of_squares", "scale_upper",
           "rank_one_update", "rank_many_update", "cholesky_upper", "covariance_of"]


@law
def sample_rows(centroid, sigma, R, z, out):
    """``out[i] = centroid + sigma * (R.T @ z[i])`` (a sample ``m + sigma L z``).

    Args: ``centroid (n,)``, ``sigma`` (float), ``R (n, n)`` upper factor,
    ``z (lam, n)`` standard normal draws; ``out (lam, n)`` is written.
    ``(R.T @ z[i])[j] = sum_{k <= j} z[i, k] R[k, j]``, summed over k ascending.
    The loop over k is outermost, so each row of ``R`` is read once for all
    samples while it is in cache; every sum keeps its order.
    """
    lam, n = z.shape
    for i in range(lam):
        for j in range(n):
            out[i, j] = 0.0
    for k in range(n):
        for i in range(lam):
            zk = z[i, k]
            for j in range(k, n):
                out[i, j] += zk * R[k, j]
    for i in range(lam):
        for j in range(n):
            out[i, j] = centroid[j] + sigma * out[i, j]


@law
def weighted_mean(w, X, out):
    """``out[j] = sum_i w[i] X[i, j]`` over ``i`` ascending; ``w (mu,)``, ``X (mu, n)``, ``out (n,)``."""
    mu, n = X.shape
    for j in range(n):
        out[j] = 0.0
    for i in range(mu):
        wi = w[i]
        for j in range(n):
            out[j] += wi * X[i, j]


@law
def solve_lower(R, d, out, work):
    """``out = L^-1 d`` for ``L = R.T`` (forward substitution, column by column).

    ``R (n, n)`` upper with a positive diagonal, ``d (n,)``; ``out``, ``work (n,)``
    are written.  ``out[k] = (d[k] - sum_{i < k} R[i, k] out[i]) / R[k, k]``, the
    subtractions made in ``i`` ascending.
    """
    n = d.shape[0]
    for j in range(n):
        work[j] = d[j]
    for k in range(n):
        yk = work[k] / R[k, k]
        out[k] = yk
        for j in range(k + 1, n):
            work[j] -= yk * R[k, j]


@law
def sum_of_squares(x):
    """``sum_j x[j] ** 2`` over ``j`` ascending (``x (n,)``): the squared norm."""
    s = 0.0
    for j in range(x.shape[0]):
        s += x[j] * x[j]
    return s


@law
def scale_upper(R, a):
    """``R *= a`` on and above the diagonal, in place (``R (n, n)``)."""
    n = R.shape[0]
    for k in range(n):
        for j in range(k, n):
            R[k, j] *= a


@law
def rank_one_update(R, beta, v, x):
    """``R`` becomes the upper Cholesky factor of ``R.T @ R + beta * v v^T``, in place.

    ``beta >= 0``; ``v (n,)`` is read, ``x (n,)`` is a work array.  The LINPACK
    update of the lower factor ``L = R.T`` (``dchud``; Golub & Van Loan,
    *Matrix Computations*, 4th ed., sec. 6.5.4) with ``x = sqrt(beta) v``: for
    each column ``k``, ``r = sqrt(L_kk^2 + x_k^2)``, ``c = r / L_kk``,
    ``s = x_k / L_kk``, ``L_kk = r``, then below the diagonal
    ``L_jk = (L_jk + s x_j) / c`` and ``x_j = c x_j - s L_jk`` (the new ``L_jk``).
    O(n^2); the diagonal stays positive.
    """
    n = v.shape[0]
    sb = math.sqrt(beta)
    for j in range(n):
        x[j] = sb * v[j]
    for k in range(n):
        lkk = R[k, k]
        xk = x[k]
        r = math.sqrt(lkk * lkk + xk * xk)
        c = r / lkk
        s = xk / lkk
        R[k, k] = r
        for j in range(k + 1, n):
            rkj = (R[k, j] + s * x[j]) / c
            R[k, j] = rkj
            x[j] = c * x[j] - s * rkj


@law
def rank_many_update(R, betas, V, X):
    """The rank-one updates by ``(betas[t], V[t])``, ``t = 0, 1, ...``, applied in turn.

    ``betas (m,) >= 0``, ``V (m, n)``; ``X (m, n)`` is a work array.  The same bits
    as ``m`` calls of :func:`rank_one_update` in order of ``t`` (the same steps,
    ``tests/evolution/test_cma_kernels.py`` checks the bits): update ``t`` reads
    row ``k`` of ``R`` only at its step ``k``, after updates ``0..t-1`` have made
    theirs, and its own ``X[t]``, so sweeping ``k`` outermost (all updates of row
    ``k``, in order of ``t``, while that row is in cache) changes no operand of
    any operation.
    """
    m, n = V.shape
    for t in range(m):
        sb = math.sqrt(betas[t])
        for j in range(n):
            X[t, j] = sb * V[t, j]
    for k in range(n):
        for t in range(m):
            lkk = R[k, k]
            xk = X[t, k]
            r = math.sqrt(lkk * lkk + xk * xk)
            c = r / lkk
            s = xk / lkk
            R[k, k] = r
            for j in range(k + 1, n):
                rkj = (R[k, j] + s * X[t, j]) / c
                R[k, j] = rkj
                X[t, j] = c * X[t, j] - s * rkj


@law
def cholesky_upper(C, R):
    """The upper factor ``R`` of a symmetric positive definite ``C = R.T @ R``.

    ``C (n, n)`` (its upper triangle is read), ``R (n, n)`` written (0 below the
    diagonal).  Returns False if ``C`` is not positive definite (a pivot <= 0).
    ``R[i, j] = (C[i, j] - sum_{k < i} R[k, i] R[k, j]) / R[i, i]``, k ascending.
    """
    n = C.shape[0]
    for i in range(n):
        for j in range(n):
            R[i, j] = 0.0
    for i in range(n):
        s = C[i, i]
        for k in range(i):
            s -= R[k, i] * R[k, i]
        if not s > 0.0:
            return False
        rii = math.sqrt(s)
        R[i, i] = rii
        for j in range(i + 1, n):
            t = C[i, j]
            for k in range(i):
                t -= R[k, i] * R[k, j]
            R[i, j] = t / rii
    return True


@law
def covariance_of(R, C):
    """``C = R.T @ R`` (``C[i, j] = sum_{k <= min(i, j)} R[k, i] R[k, j]``, k ascending)."""
    n = R.shape[0]
    for i in range(n):
        for j in range(i, n):
            s = 0.0
            for k in range(i + 1):
                s += R[k, i] * R[k, j]
            C[i, j] = s
            C[j, i] = s

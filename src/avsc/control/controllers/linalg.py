"""Small compiled linear algebra for the model-based laws (no LAPACK needed).

The matrices are tiny (``n <= 20``), symmetric and positive (semi-)definite:
``Je Je^T``, ``J M^-1 J^T`` and the mass matrix ``M``.  Three tools suffice:

* :func:`sym_eig_into` - cyclic Jacobi eigen-decomposition of a symmetric matrix;
* :func:`damped_inverse_into` - the damped inverse ``(A + lambda^2 I)^-1`` of a
  positive semi-definite ``A = B B^T`` with the singularity-robust damping of
  Chiaverini, Siciliano & Egeland, "Review of the damped least-squares inverse
  kinematics with experiments on an industrial robot manipulator", IEEE Trans.
  Control Systems Technology 2(2), 1994::

      lambda^2 = lambda_max^2 (1 - (sigma_min / eps)^2)   if sigma_min < eps,
      lambda^2 = 0                                          otherwise,

  with ``sigma_min^2`` the smallest eigenvalue of ``A`` (``sigma_min`` is the
  smallest singular value of ``B``).  Away from singularities the inverse is
  exact; near them the damping grows smoothly and bounds the gain by
  ``1 / (2 lambda_max)``.  No explicit inverse of a singular matrix is ever
  formed;
* :func:`spd_inverse_into` - the inverse of a positive-definite matrix (the
  estimated mass matrix) by Cholesky factorisation (:func:`cholesky_into`,
  :func:`cholesky_solve`, which the QP solver :mod:`avsc.control.qp_solver` uses too).
"""
from __future__ import annotations

import numpy as np
from numba import njit
from ..._glossary import ARM

_MAX_SWEEPS = 60


@njit(cache=True)
@ARM
def sym_eig_into(A, w, V):
    """Eigen-decomposition ``A = V diag(w) V^T`` of a symmetric matrix (cyclic Jacobi).

    Parameters
    ----------
    A : (n, n) float array
        Symmetric; not modified.
    """
    sym_eig_ws(A.copy(), w, V)


@njit(cache=True, inline="always")
def _rotate_columns(A, p, q, c, s):
    """Columns ``p, q`` of ``A`` turned by the plane rotation ``[[c, s], [-s, c]]``, in place."""
    for k in range(A.shape[0]):
        akp = A[k, p]
        akq = A[k, q]
        A[k, p] = c * akp - s * akq
        A[k, q] = s * akp + c * akq


@njit(cache=True)
@ARM
def sym_eig_ws(B, w, V):
    """:func:`sym_eig_into` in place: ``B`` is overwritten (its diagonal ends as ``w``); allocates nothing.

    Parameters
    ----------
    B : (n, n) float array, in/out
        Symmetric; destroyed.
    """
    n = B.shape[0]
    for i in range(n):
        for j in range(n):
            V[i, j] = 1.0 if i == j else 0.0
    scale = 0.0
    for i in range(n):
        for j in range(n):
            scale += B[i, j] * B[i, j]
    tol = 1e-30 * scale
    for _ in range(_MAX_SWEEPS):
        off = 0.0
        for i in range(n):
            for j in range(i + 1, n):
                off += B[i, j] * B[i, j]
        if off <= tol:
            break
        for p in range(n):
            for q in range(p + 1, n):
                apq = B[p, q]
                if apq == 0.0:
                    continue
                theta = (B[q, q] - B[p, p]) / (2.0 * apq)
                sg = 1.0 if theta >= 0.0 else -1.0
                t = sg / (abs(theta) + np.sqrt(theta * theta + 1.0))
                c = 1.0 / np.sqrt(t * t + 1.0)
                s = t * c
                _rotate_columns(B, p, q, c, s)
                for k in range(n):
                    bpk = B[p, k]
                    bqk = B[q, k]
                    B[p, k] = c * bpk - s * bqk
                    B[q, k] = s * bpk + c * bqk
                _rotate_columns(V, p, q, c, s)
    for i in range(n):
        w[i] = B[i, i]


@njit(cache=True)
@ARM
def damped_inverse_into(A, eps, lam_max, Ainv):
    """Singularity-robust inverse ``(A + lambda^2 I)^-1`` of ``A = B B^T`` (module docstring).

    Parameters
    ----------
    eps : float
        Singular-value threshold below which damping starts (> 0), in the units of ``B``.
    lam_max : float
        Damping at an exact singularity (> 0), same units.
    Ainv : (k, k) float array, out

    Returns
    -------
    float
        The damping ``lambda^2`` used.

    Allocates its scratch; see :func:`damped_inverse_ws` for the allocation-free form.
    """
    k = A.shape[0]
    return damped_inverse_ws(A, eps, lam_max, Ainv, np.empty(k), np.empty((k, k)), np.empty((k, k)))


@njit(cache=True)
@ARM
def damped_inverse_ws(A, eps, lam_max, Ainv, w, V, S):
    """:func:`damped_inverse_into` on given scratch arrays; allocates nothing.

    Parameters
    ----------
    eps : float
        Singular-value threshold below which damping starts (> 0).
    lam_max : float
        Damping at an exact singularity (> 0).
    Ainv : (k, k) float array, out
    w : (k,) float array
        Scratch: the eigenvalues of ``A``.
    V : (k, k) float array
        Scratch: its eigenvectors.
    S : (k, k) float array
        Scratch: a copy of ``A`` for :func:`sym_eig_ws`.

    Returns
    -------
    float
        The damping ``lambda^2`` used.
    """
    k = A.shape[0]
    for i in range(k):
        for j in range(k):
            S[i, j] = A[i, j]
    sym_eig_ws(S, w, V)
    wmin = w[0]
    for i in range(1, k):
        if w[i] < wmin:
            wmin = w[i]
    if wmin < 0.0:
        wmin = 0.0
    lam2 = 0.0
    if wmin < eps * eps:
        lam2 = lam_max * lam_max * (1.0 - wmin / (eps * eps))
    for i in range(k):
        for j in range(k):
            acc = 0.0
            for a in range(k):
                acc += V[i, a] * V[j, a] / (w[a] + lam2)
            Ainv[i, j] = acc
    return lam2


@njit(cache=True, _nrt=False)
def cholesky_into(A, q, L):
    """Lower Cholesky factor ``L L^T = A[:q, :q]`` into ``L[:q, :q]``, its upper triangle zeroed.

    ``L`` may be ``A`` itself (factored in place: column ``j`` reads only the lower triangle of
    ``A`` from column ``j`` on).  Allocates nothing.

    Parameters
    ----------
    A : (>= q, >= q) float array
        Symmetric; its lower triangle is read.
    q : int
        Size of the block factored.
    L : (>= q, >= q) float array, out
        The factor (only ``L[:q, :q]`` is written).

    Returns
    -------
    bool
        False (and ``L`` partly written) if ``A[:q, :q]`` is not positive definite (or holds NaN).
    """
    for j in range(q):
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return False
        ljj = np.sqrt(s)
        L[j, j] = ljj
        for i in range(j + 1, q):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / ljj
        for i in range(j):
            L[i, j] = 0.0
    return True


@njit(cache=True, _nrt=False)
def cholesky_solve(L, q, y):
    """Solve ``L L^T x = y`` in place (``y[:q]`` becomes ``x``), ``L`` from :func:`cholesky_into`.

    Forward then backward substitution; allocates nothing.

    Parameters
    ----------
    L : (>= q, >= q) float array
        Lower Cholesky factor (its lower triangle is read).
    q : int
        Size of the system.
    y : (>= q,) float array, in/out
        The right-hand side, replaced by the solution.
    """
    for i in range(q):
        s = y[i]
        for k in range(i):
            s -= L[i, k] * y[k]
        y[i] = s / L[i, i]
    for i in range(q - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, q):
            s -= L[k, i] * y[k]
        y[i] = s / L[i, i]


@njit(cache=True)
def spd_inverse_into(M, Minv):
    """Inverse of a symmetric positive-definite matrix by Cholesky factorisation.

    Used for the estimated mass matrix, which is positive definite for any
    positive masses (so no damping is needed).  Allocates its scratch; see
    :func:`spd_inverse_ws` for the allocation-free form.

    Parameters
    ----------
    M : (n, n) float array
    Minv : (n, n) float array, out
        ``M^-1``; all NaN if ``M`` is not positive definite.

    Returns
    -------
    bool
        Whether ``M`` is positive definite.
    """
    n = M.shape[0]
    return spd_inverse_ws(M, Minv, np.zeros((n, n)), np.empty(n))


@njit(cache=True, _nrt=False)
def spd_inverse_ws(M, Minv, Lc, col):
    """:func:`spd_inverse_into` on given scratch arrays; allocates nothing.

    ``M = Lc Lc^T`` (:func:`cholesky_into`), then ``M^-1`` column by column
    (:func:`cholesky_solve` of the unit vectors).

    Parameters
    ----------
    M : (n, n) float array
    Minv : (n, n) float array, out
        ``M^-1``; all NaN if ``M`` is not positive definite.
    Lc : (n, n) float array
        Scratch: the Cholesky factor (its lower triangle).
    col : (n,) float array
        Scratch: one column of the inverse.

    Returns
    -------
    bool
        Whether ``M`` is positive definite.
    """
    n = M.shape[0]
    if not cholesky_into(M, n, Lc):
        for i in range(n):
            for j in range(n):
                Minv[i, j] = np.nan
        return False
    for c in range(n):
        for i in range(n):
            col[i] = 1.0 if i == c else 0.0
        cholesky_solve(Lc, n, col)
        for i in range(n):
            Minv[i, c] = col[i]
    return True

"""A small dense QP solver callable from compiled code: the dual active-set method of Goldfarb and Idnani.

Solves ::

    minimise    1/2 x^T H x + g^T x          x (n,), H (n, n) symmetric positive definite
    subject to  A[i] . x >= b[i]            i < mc

by the dual method of Goldfarb & Idnani ("A numerically stable dual method for solving strictly
convex quadratic programs", Math. Programming 27, 1983), the method of the well-kept ``quadprog``
library: start from the unconstrained minimum ``x = -H^-1 g``, add the most violated constraint,
and take primal and dual steps (dropping an active constraint whose multiplier would turn
negative) until every constraint holds.  Every iterate is the optimum of the problem restricted
to its active set, so the method ends in at most a few passes over the constraints for the
problems of a control law (``n <= 7`` variables, tens of constraints).

The active set (at most ``n`` linearly independent normals) is small, so the reduced matrices
``S = N^T H^-1 N`` are refactored at every step instead of being updated: simpler, and as cheap at
these sizes.  :func:`solve_qp_ws` allocates nothing (the scratch is :class:`QpWork`) and is
compiled without numba's runtime, so that the spatial control step (compiled the same way) can
call it.

Returned status: :data:`QP_OK`, :data:`QP_INFEASIBLE` (the constraints have no common point;
``x`` is then the last iterate, which satisfies the active ones) or :data:`QP_MAXITER`.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from .._scratch import scratch
from .._paramdoc import Glossary
from .controllers.linalg import cholesky_into, cholesky_solve, spd_inverse_ws

QP_OK, QP_INFEASIBLE, QP_MAXITER = 0, 1, 2
"""Status codes of :func:`solve_qp_ws`."""

QP_TOL = 1e-10
"""Relative tolerance of a violated constraint and of a zero step."""

_QP = Glossary("""
A : (mc, n) float array
    Constraint normals, one per row.
b : (mc,) float array
    Lower bounds of ``A x``.
g : (n,) float array
    Linear term.
H : (n, n) float array
    Symmetric positive definite Hessian.
""")


class QpWork(NamedTuple):
    """Scratch of :func:`solve_qp_ws` for ``n`` variables (:func:`new_qp_work`).

    Attributes
    ----------
    L : (n, n) float array
        Cholesky factor of ``H``.
    Hinv : (n, n) float array
        ``H^-1``.
    HN : (n, n) float array
        ``H^-1 N`` for the active normals ``N`` (columns ``< q``).
    S : (n, n) float array
        ``N^T H^-1 N`` and, after factoring, its Cholesky factor.
    v, z, tmp : (n,) float arrays
        ``H^-1 a_p``, the primal step direction and scratch.
    r, u : (n,) float arrays
        The dual step direction and the multipliers of the active constraints.
    act : (n,) int64 array
        Indices of the active constraints.
    """

    L: np.ndarray
    Hinv: np.ndarray
    HN: np.ndarray
    S: np.ndarray
    v: np.ndarray
    z: np.ndarray
    tmp: np.ndarray
    r: np.ndarray
    u: np.ndarray
    act: np.ndarray


@scratch
def new_qp_work(n):
    """A zero-filled :class:`QpWork` for ``n`` variables.

    Parameters
    ----------
    n : int
        Number of variables.

    Returns
    -------
    QpWork
        The arrays of the shapes listed there.
    """
    e = np.zeros
    return QpWork(e((n, n)), e((n, n)), e((n, n)), e((n, n)), e(n), e(n), e(n), e(n), e(n), np.zeros(n, np.int64))


@njit(cache=True, _nrt=False)
@_QP
def solve_qp_ws(H, g, A, b, mc, x, ws, max_iter):
    """Minimise ``1/2 x^T H x + g^T x`` subject to ``A[i] . x >= b[i]`` (``i < mc``); allocates nothing.

    Parameters
    ----------
    A : (>= mc, n) float array
        Constraint normals, one per row (rows past ``mc`` are ignored).
    b : (>= mc,) float array
        Lower bounds of ``A x``.
    mc : int
        Number of constraints used.
    x : (n,) float array, out
        The minimiser (the last iterate unless the status is :data:`QP_OK`).
    ws : QpWork
        Scratch (:func:`new_qp_work`).
    max_iter : int
        Most primal or dual steps.

    Returns
    -------
    status : int
        :data:`QP_OK`, :data:`QP_INFEASIBLE` (also for an ``H`` that is not positive definite)
        or :data:`QP_MAXITER`.
    n_active : int
        Number of active constraints at the end (their indices are ``ws.act[:n_active]``).
    """
    n = x.shape[0]
    L, Hinv, HN, S, v, z, tmp, r, u, act = ws.L, ws.Hinv, ws.HN, ws.S, ws.v, ws.z, ws.tmp, ws.r, ws.u, ws.act
    if not spd_inverse_ws(H, Hinv, L, tmp):
        return QP_INFEASIBLE, 0
    for i in range(n):
        s = 0.0
        for k in range(n):
            s -= Hinv[i, k] * g[k]
        x[i] = s
    q = 0
    it = 0
    while True:
        p = -1                                   # the most violated constraint, scaled by |a_i|
        worst = 0.0
        for i in range(mc):
            s = -b[i]
            nrm = 0.0
            for k in range(n):
                s += A[i, k] * x[k]
                nrm += A[i, k] * A[i, k]
            nrm = np.sqrt(nrm)
            if nrm == 0.0:
                if b[i] > QP_TOL:
                    return QP_INFEASIBLE, q
                continue
            viol = s / nrm
            if viol < -QP_TOL * (1.0 + abs(b[i]) / nrm) and viol < worst:
                already = False
                for jj in range(q):
                    already = already or act[jj] == i
                if not already:
                    worst = viol
                    p = i
        if p < 0:
            return QP_OK, q
        up = 0.0
        while True:                              # primal and dual steps for constraint p
            it += 1
            if it > max_iter:
                return QP_MAXITER, q
            for i in range(n):                   # v = H^-1 a_p
                s = 0.0
                for k in range(n):
                    s += Hinv[i, k] * A[p, k]
                v[i] = s
            for c in range(q):                   # HN = H^-1 N, S = N^T H^-1 N
                ac = act[c]
                for i in range(n):
                    s = 0.0
                    for k in range(n):
                        s += Hinv[i, k] * A[ac, k]
                    HN[i, c] = s
            for c1 in range(q):
                for c2 in range(q):
                    s = 0.0
                    for k in range(n):
                        s += A[act[c1], k] * HN[k, c2]
                    S[c1, c2] = s
            for c in range(q):                   # r = S^-1 N^T H^-1 a_p
                s = 0.0
                for k in range(n):
                    s += A[act[c], k] * v[k]
                r[c] = s
            if q > 0:
                if not cholesky_into(S, q, S):
                    return QP_INFEASIBLE, q
                cholesky_solve(S, q, r)
            for i in range(n):                   # z = H^-1 a_p - H^-1 N r
                s = v[i]
                for c in range(q):
                    s -= HN[i, c] * r[c]
                z[i] = s
            t1 = np.inf                          # the dual (partial) step: the first multiplier to reach 0
            kdrop = -1
            for c in range(q):
                if r[c] > QP_TOL and u[c] / r[c] < t1:
                    t1 = u[c] / r[c]
                    kdrop = c
            za = 0.0
            zz = 0.0
            vv = 0.0
            sp = -b[p]
            for k in range(n):
                za += z[k] * A[p, k]
                zz += z[k] * z[k]
                vv += v[k] * v[k]
                sp += A[p, k] * x[k]
            t2 = np.inf                          # the full step: constraint p becomes active
            # z = 0 (round-off aside): a_p depends on the active normals, always so once n are active
            # (q < n also keeps act, u, HN and S within their n slots)
            if q < n and zz > 1e-20 * vv and za > 0.0:
                t2 = -sp / za
            t = min(t1, t2)
            if t == np.inf:
                return QP_INFEASIBLE, q
            if t2 < np.inf:
                for k in range(n):
                    x[k] += t * z[k]
            for c in range(q):
                u[c] -= t * r[c]
            up += t
            if t == t2:                          # add p
                act[q] = p
                u[q] = up
                q += 1
                break
            for c in range(kdrop, q - 1):        # drop the blocking constraint, keep going with p
                act[c] = act[c + 1]
                u[c] = u[c + 1]
            q -= 1


@njit(cache=True)
@_QP
def solve_qp(H, g, A, b):
    """:func:`solve_qp_ws` on every row of ``A``, allocating its scratch (convenient from Python).

    Returns
    -------
    x : (n,) float array
        The minimiser.
    status : int
        :data:`QP_OK`, :data:`QP_INFEASIBLE` or :data:`QP_MAXITER`.
    """
    n = g.shape[0]
    x = np.zeros(n)
    ws = new_qp_work(n)
    status, _ = solve_qp_ws(H, g, A, b, A.shape[0], x, ws, 10 * (A.shape[0] + n) + 10)
    return x, status

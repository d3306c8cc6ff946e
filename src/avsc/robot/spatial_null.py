"""The null-space basis of a 6 x 7 task Jacobian: the generalized cross product (k = n - 6 = 1).

``N[i, 0] = c_i = (-1)^i det(J without column i)`` (i = 0..6).  Expanding the
7 x 7 determinant of ``J`` with one of its rows repeated on top shows
``J c = 0``; Cauchy-Binet gives ``|c|^2 = det(J J^T)``, so ``c`` vanishes only
where ``J`` loses rank.  ``c`` is a polynomial in the entries of ``J``, hence
smooth in ``q``: the paper's single coordinate ``h = N^T dOmega/dq`` carried
to a spatial arm.  (The planar code's cofactor basis ``[-adj(Ja) Jb; det(Ja)]``
with ``Ja`` a fixed column block does not carry over: on the Panda and the
iiwa, a block of three shoulder columns is singular for every ``q``.)

Computing ``c``: one Gaussian elimination of ``J`` with complete pivoting,
``J[:, perm] = P L U``; the null vector ``y`` of ``U`` (``y_6 = 1``) scaled by
``c_j = (-1)^j det(J without column j)`` for the column ``j = perm[6]`` left
last, where ``det(J[:, perm[:6]]) = sgn(P) prod(U_kk)``.  Complete pivoting
leaves last the column whose removal keeps the rest best conditioned, so the
back substitution never divides by a small pivot unless ``J`` itself is
near rank 5 (where ``c`` tends to 0 anyway).

Derivative: with ``J^+ = J^T (J J^T)^{-1}``,
``dc = -J^+ dJ c + tr(J^+ dJ) c``, from ``J dc = -dJ c`` (the row-space part)
and ``c^T dc = |c|^2 tr(J^+ dJ)`` (from ``|c|^2 = det(J J^T)``).  It needs ``J``
of full rank, i.e. ``c != 0``.  Any right inverse ``G`` of ``J`` may replace
``J^+`` (the difference has its columns along ``c`` and cancels); the control
step takes the one the elimination above leaves (:func:`null_space_rinv_ws`)
and, for a chain of hinges, the structure of ``dJ/dq`` that turns the sums
into prefix sums (:func:`null_space_dq_chain_ws`), without ``dJ/dq`` itself.
"""
from __future__ import annotations

import numpy as np
from numba import njit
from .._glossary import SPATIAL


@njit(cache=True, inline="always")
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True)
def null_space_into(J, N):
    """Null-space vector of ``J`` (n-1, n): the generalized cross product of its rows.

    ``N[i, 0] = (-1)^i det(J without column i)``.

    ``J N = 0`` and ``|N|^2 = det(J J^T)``, so ``N`` vanishes only where ``J``
    loses rank (then ``N = 0``).  Allocates its scratch (:func:`null_space_ws` does not).

    Parameters
    ----------
    J : (m, n) float64 array, m = n - 1
        The Jacobian (for the arm, the geometric Jacobian ``Jg`` (6, 7)).
    N : (n, 1) float64 array
        Output: the null-space vector, a degree-``m`` polynomial in the entries of
        ``J`` (for ``Jg``: [m^3], three linear-velocity rows [m] and three angular ones).
    """
    m, n = J.shape
    null_space_ws(J, N, np.empty((m, n)), np.empty(n), np.empty(n, dtype=np.int64))


@njit(cache=True, inline="always", _nrt=False)
def _pivot(M, k):
    """Row, column and magnitude of the largest ``|M[a, b]|`` with ``a, b >= k`` (complete pivoting)."""
    m, n = M.shape
    pa, pb, big = k, k, 0.0
    for a in range(k, m):
        for b in range(k, n):
            v = abs(M[a, b])
            if v > big:
                pa, pb, big = a, b, v
    return pa, pb, big


@njit(cache=True, inline="always", _nrt=False)
def _null_vector(M, perm, sign, y, N):
    """``N`` (n, 1) from the eliminated ``M`` (``U`` in its upper triangle), its column order
    ``perm`` and the sign of its row swaps: the null vector of ``U`` with last entry 1 (in
    ``y``), scaled by the cofactor of the column left last."""
    m, n = M.shape
    det = sign
    for k in range(m):
        det *= M[k, k]
    # det(J[:, perm[:m]]) -> det(J without column perm[m]): sort the kept columns
    inversions = 0
    for a in range(m):
        for b in range(a + 1, m):
            if perm[a] > perm[b]:
                inversions += 1
    j = perm[m]
    cj = det * (-1.0 if (inversions + j) % 2 else 1.0)
    y[m] = 1.0
    for k in range(m - 1, -1, -1):
        s = M[k, m]
        for b in range(k + 1, m):
            s += M[k, b] * y[b]
        y[k] = -s / M[k, k]
    for b in range(n):
        N[perm[b], 0] = cj * y[b]


@njit(cache=True, _nrt=False)
@SPATIAL
def null_space_ws(J, N, M, y, perm):
    """:func:`null_space_into` with caller-provided scratch, allocating nothing.

    One Gaussian elimination with complete pivoting, ``J[:, perm] = P L U``; the
    null vector of ``U`` with its last entry 1, scaled by the cofactor of the
    column left last (module docstring).

    Parameters
    ----------
    M : (m, n) float64 array
        Scratch: the eliminated, column-permuted copy of ``J`` (``U`` in its upper triangle).
    """
    m, n = J.shape
    for a in range(m):
        for b in range(n):
            M[a, b] = J[a, b]
    for b in range(n):
        perm[b] = b
    sign = 1.0
    for k in range(m):
        pa, pb, big = _pivot(M, k)
        if big == 0.0:
            for b in range(n):
                N[b, 0] = 0.0
            return
        if pa != k:
            sign = -sign
            for b in range(n):
                M[k, b], M[pa, b] = M[pa, b], M[k, b]
        if pb != k:
            perm[k], perm[pb] = perm[pb], perm[k]
            for a in range(m):
                M[a, k], M[a, pb] = M[a, pb], M[a, k]
        inv = 1.0 / M[k, k]
        for a in range(k + 1, m):
            f = M[a, k] * inv
            M[a, k] = 0.0
            if f != 0.0:
                for b in range(k + 1, n):
                    M[a, b] -= f * M[k, b]
    _null_vector(M, perm, sign, y, N)


@njit(cache=True)
@SPATIAL
def null_space_dq_into(J, dJ, N, dN):
    """Derivative of :func:`null_space_into` in ``q``: ``dN[k] = d N / d q_k``.

    ``dN_k = tr(J^+ dJ_k) N - J^+ dJ_k N`` with ``J^+ = J^T (J J^T)^{-1}`` and
    ``dJ_k = dJ[k]``; needs ``J`` of full rank (``N != 0``).  Allocates its
    scratch (:func:`null_space_dq_ws` does not).

    Parameters
    ----------
    N : (n, 1) float64 array
        The null-space vector of ``J`` (:func:`null_space_into`).
    dN : (n, n, 1) float64 array
        Output: ``dN[k, i, 0] = d N[i, 0] / d q_k`` (for ``Jg``: [m^3/rad]).
    """
    m, n = J.shape
    null_space_dq_ws(J, dJ, N, dN, np.empty((m, 2 * m)), np.empty((n, m)), np.empty(m))


@njit(cache=True, _nrt=False)
@SPATIAL
def null_space_dq_ws(J, dJ, N, dN, G, Jp, u):
    """:func:`null_space_dq_into` with caller-provided scratch, allocating nothing.

    Parameters
    ----------
    J : (m, n) float64 array, m = n - 1
        The Jacobian (full rank).
    N : (n, 1) float64 array
        The null-space vector of ``J``.
    dN : (n, n, 1) float64 array
        Output: ``dN[k] = d N / d q_k``.
    G : (m, 2 m) float64 array
        Scratch: ``[J J^T | I]``, reduced by Gauss-Jordan to ``[I | (J J^T)^{-1}]``.
    Jp : (n, m) float64 array
        Scratch: the pseudo-inverse ``J^+ = J^T (J J^T)^{-1}``.
    u : (m,) float64 array
        Scratch: ``dJ[k] N``.
    """
    m, n = J.shape
    # G = [J J^T | I] -> [I | (J J^T)^{-1}] by Gauss-Jordan with partial pivoting
    for a in range(m):
        for b in range(a, m):
            s = 0.0
            for j in range(n):
                s += J[a, j] * J[b, j]
            G[a, b] = s
            G[b, a] = s
        for b in range(m):
            G[a, m + b] = 1.0 if a == b else 0.0
    for k in range(m):
        piv, big = k, abs(G[k, k])
        for a in range(k + 1, m):
            if abs(G[a, k]) > big:
                piv, big = a, abs(G[a, k])
        if piv != k:
            for b in range(2 * m):
                G[k, b], G[piv, b] = G[piv, b], G[k, b]
        inv = 1.0 / G[k, k]
        for b in range(2 * m):
            G[k, b] *= inv
        for a in range(m):
            if a != k and G[a, k] != 0.0:
                f = G[a, k]
                for b in range(2 * m):
                    G[a, b] -= f * G[k, b]
    for j in range(n):
        for b in range(m):
            s = 0.0
            for a in range(m):
                s += J[a, j] * G[a, m + b]
            Jp[j, b] = s
    for k in range(n):
        tr = 0.0
        for a in range(m):
            s = 0.0
            for j in range(n):
                s += dJ[k, a, j] * N[j, 0]
                tr += Jp[j, a] * dJ[k, a, j]
            u[a] = s
        for j in range(n):
            s = 0.0
            for a in range(m):
                s += Jp[j, a] * u[a]
            dN[k, j, 0] = tr * N[j, 0] - s



@njit(cache=True, _nrt=False)
@SPATIAL
def null_space_rinv_ws(J, N, G, M, E, y, perm):
    """:func:`null_space_ws` (the same ``N``, bit for bit) and a right inverse ``G`` of ``J``.

    The elimination ``E J[:, perm] = U`` (``E`` the row operations, ``U = [Ua | u]``
    upper trapezoidal, ``Ua`` the leading (m, m) block) gives the right inverse
    ``G = Pi [Ua^{-1} E; 0]`` (``Pi`` the column permutation; row ``perm[m]`` of
    ``G`` is zero): ``J G = I``.  :func:`null_space_dq_chain_ws` takes it in place
    of the pseudo-inverse.  Where ``J`` is rank-deficient, ``N = 0`` and ``G = 0``.
    Allocates nothing.

    Parameters
    ----------
    G : (n, m) float64 array
        Output: a right inverse of ``J`` (``J G = I``) [1/units of ``J``].
    M : (m, n) float64 array
        Scratch: the eliminated, column-permuted copy of ``J``.
    E : (m, m) float64 array
        Scratch: the row operations of the elimination, then ``Ua^{-1} E``.
    """
    m, n = J.shape
    for a in range(m):
        for b in range(n):
            M[a, b] = J[a, b]
        for b in range(m):
            E[a, b] = 1.0 if a == b else 0.0
    for b in range(n):
        perm[b] = b
    sign = 1.0
    for k in range(m):
        pa, pb, big = _pivot(M, k)
        if big == 0.0:
            for b in range(n):
                N[b, 0] = 0.0
                for a in range(m):
                    G[b, a] = 0.0
            return
        if pa != k:
            sign = -sign
            for b in range(n):
                M[k, b], M[pa, b] = M[pa, b], M[k, b]
            for b in range(m):
                E[k, b], E[pa, b] = E[pa, b], E[k, b]
        if pb != k:
            perm[k], perm[pb] = perm[pb], perm[k]
            for a in range(m):
                M[a, k], M[a, pb] = M[a, pb], M[a, k]
        inv = 1.0 / M[k, k]
        for a in range(k + 1, m):
            f = M[a, k] * inv
            M[a, k] = 0.0
            if f != 0.0:
                for b in range(k + 1, n):
                    M[a, b] -= f * M[k, b]
                for b in range(m):
                    E[a, b] -= f * E[k, b]
    _null_vector(M, perm, sign, y, N)
    # Ua^{-1} E by back substitution, in place in E
    for k in range(m - 1, -1, -1):
        inv = 1.0 / M[k, k]
        for c in range(m):
            s = E[k, c]
            for b in range(k + 1, m):
                s -= M[k, b] * E[b, c]
            E[k, c] = s * inv
    for b in range(m):
        for c in range(m):
            G[perm[b], c] = E[b, c]
    for c in range(m):
        G[perm[m], c] = 0.0


@njit(cache=True, _nrt=False)
def null_space_dq_chain_ws(Jg, N, G, dN, ts):
    """``dN[k] = d N / d q_k`` of a chain of hinges from its geometric Jacobian alone; allocates nothing.

    The formula of :func:`null_space_dq_ws`, ``dN_k = tr(G dJ_k) N - G dJ_k N``, holds
    for any right inverse ``G`` of ``J`` (``G - J^+`` has its columns along ``N``,
    and the two extra terms cancel), so the ``G`` of :func:`null_space_rinv_ws` serves.
    For a chain of hinges with ``Jg = [v_j; w_j]`` (columns ``j``), joint ``k`` turns the
    columns after it, ``d Jg_j / dq_k = [w_k x v_j; w_k x w_j]`` (``j > k``), and moves
    the point only for the others, ``[w_j x v_k; 0]`` (``j <= k``;
    :func:`avsc.robot.spatial.geometric_jacobian_dq_into`).  With ``Jg N = 0`` and the
    prefix sum ``P_k = sum_{j <= k} Jg_j N_j = (Pv, Pw)``::

        dJ_k N     = [-w_k x Pv - v_k x Pw;  -w_k x Pw]
        tr(G dJ_k) = w_k . sum_{j > k} (v_j x gv_j + w_j x gw_j) + v_k . sum_{j <= k} gv_j x w_j

    (``G[j] = (gv_j, gw_j)``): ``O(n)`` cross products and one ``G u`` product per joint,
    without ``dJg``.  Needs ``J`` of full rank (``N != 0``).

    Parameters
    ----------
    Jg : (6, n) float64 array, n = 7
        Geometric Jacobian ``[J_v; J_w]`` of a point on the last body of a chain of hinges
        (:func:`avsc.robot.spatial.geometric_jacobian_into`).
    N : (n, 1) float64 array
        Its null-space vector (:func:`null_space_rinv_ws`) [m^3].
    G : (n, 6) float64 array
        A right inverse of ``Jg`` (:func:`null_space_rinv_ws`).
    dN : (n, n, 1) float64 array
        Output: ``dN[k, i, 0] = d N[i, 0] / d q_k`` [m^3/rad].
    ts : (n, 3) float64 array
        Scratch: suffix sums ``sum_{j >= k} (v_j x gv_j + w_j x gw_j)``.
    """
    n = Jg.shape[1]
    t0 = t1 = t2 = 0.0
    for j in range(n - 1, -1, -1):
        a0, a1, a2 = _cross(Jg[0, j], Jg[1, j], Jg[2, j], G[j, 0], G[j, 1], G[j, 2])
        b0, b1, b2 = _cross(Jg[3, j], Jg[4, j], Jg[5, j], G[j, 3], G[j, 4], G[j, 5])
        t0 += a0 + b0
        t1 += a1 + b1
        t2 += a2 + b2
        ts[j, 0], ts[j, 1], ts[j, 2] = t0, t1, t2
    p0 = p1 = p2 = p3 = p4 = p5 = 0.0
    s0 = s1 = s2 = 0.0
    for k in range(n):
        vx, vy, vz = Jg[0, k], Jg[1, k], Jg[2, k]
        wx, wy, wz = Jg[3, k], Jg[4, k], Jg[5, k]
        c = N[k, 0]
        p0 += vx * c
        p1 += vy * c
        p2 += vz * c
        p3 += wx * c
        p4 += wy * c
        p5 += wz * c
        a0, a1, a2 = _cross(G[k, 0], G[k, 1], G[k, 2], wx, wy, wz)
        s0 += a0
        s1 += a1
        s2 += a2
        tr = vx * s0 + vy * s1 + vz * s2
        if k + 1 < n:
            tr += wx * ts[k + 1, 0] + wy * ts[k + 1, 1] + wz * ts[k + 1, 2]
        a0, a1, a2 = _cross(wx, wy, wz, p0, p1, p2)
        b0, b1, b2 = _cross(vx, vy, vz, p3, p4, p5)
        u0, u1, u2 = -a0 - b0, -a1 - b1, -a2 - b2
        u3, u4, u5 = _cross(wx, wy, wz, p3, p4, p5)
        u3, u4, u5 = -u3, -u4, -u5
        for j in range(n):
            dN[k, j, 0] = tr * N[j, 0] - (G[j, 0] * u0 + G[j, 1] * u1 + G[j, 2] * u2
                                          + G[j, 3] * u3 + G[j, 4] * u4 + G[j, 5] * u5)



def null_space(J: np.ndarray, dJ: np.ndarray | None = None):
    """Null-space vector of :func:`null_space_into`, with its ``q``-derivative when ``dJ`` is given.

    Parameters
    ----------
    J : (n-1, n) array_like
        The Jacobian.
    dJ : (n, n-1, n) array_like, optional
        ``dJ[k, :, j] = d J[:, j] / d q_k``; needs ``J`` of full rank.

    Returns
    -------
    N : (n, 1) ndarray
        ``N[i, 0] = (-1)^i det(J without column i)``.
    dN : (n, n, 1) ndarray
        ``dN[k] = d N / d q_k``; returned, as ``(N, dN)``, only when ``dJ`` is given.
    """
    J = np.ascontiguousarray(J, dtype=np.float64)
    m, n = J.shape
    N = np.empty((n, 1))
    null_space_into(J, N)
    if dJ is None:
        return N
    dN = np.empty((n, n, 1))
    null_space_dq_into(J, np.ascontiguousarray(dJ, dtype=np.float64), N, dN)
    return N, dN

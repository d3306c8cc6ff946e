"""A null-space basis of an m x n task Jacobian for any k = n - m >= 1: the block basis.

With the columns of ``J`` split once and for all into an invertible block ``A`` (m, m) and the
rest ``B`` (m, k), ``J[:, cols] = [A B]``, the basis is::

    N[cols] = [-A^{-1} B; I_k]              (n, k)

``J N = -B + B = 0`` and the identity block makes its k columns independent wherever ``A`` is
invertible; ``N`` is a rational function of ``J``'s entries, hence smooth in ``q``, as long as
``A`` stays invertible.  The split is fixed (chosen at the start posture by
:func:`choose_columns`, the columns a complete-pivoting elimination keeps first, so that ``A``
is the best-conditioned block there): a split that changed along the motion would make ``N``
jump.  Unlike the generalized cross product of :mod:`avsc.robot.spatial_null` (the k = 1
basis of the pose task, kept for it), the block basis has dimensionless entries ([rad/rad])
and an identity block of unit scale: ``h = N^T dOmega/dq`` is in the units of ``dOmega/dq``
[J/rad], not scaled by the cross product's length ``det(J J^T)^(1/2)`` [m^3] (0.08 at the
Panda's home pose).

Derivative: with ``X = -A^{-1} B``, ``dX = -A^{-1} (dA X + dB)``, i.e. ``dN = -G dJ N`` with the
right inverse ``G[cols] = [A^{-1}; 0]`` (``J G = I``); the identity block does not move.  For a
chain of hinges ``dJ_k N`` needs no ``dJ/dq``: :func:`null_space_block_dq_ws` takes it from
prefix sums of ``Jg N`` as :func:`avsc.robot.spatial_null.null_space_dq_chain_ws` does.

The kernels allocate nothing and are compiled without numba's runtime (``_nrt=False``;
:mod:`avsc.robot.spatial_step`).
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


def choose_columns(J: np.ndarray) -> np.ndarray:
    """The column split of the block basis: ``m`` columns for ``A`` first, then the other ``k``.

    Gaussian elimination of ``J`` with complete pivoting; the columns in the order the pivots
    took them, so that ``A = J[:, cols[:m]]`` is the block with the largest pivots.

    Parameters
    ----------
    J : (m, n) array_like
        The task Jacobian (rows of the geometric Jacobian) at the start posture, of rank ``m``.

    Returns
    -------
    cols : (n,) int64 ndarray
        A permutation of ``0..n-1``: ``A``'s columns, then ``B``'s in increasing order.

    Raises
    ------
    ValueError
        If ``J`` does not have rank ``m`` (a singular start posture for the task).
    """
    M = np.array(J, dtype=float)
    m, n = M.shape
    perm = np.arange(n)
    scale = max(float(np.abs(M).max()), 1e-300)
    for k in range(m):
        sub = np.abs(M[k:, k:])
        a, b = np.unravel_index(int(np.argmax(sub)), sub.shape)
        if sub[a, b] <= 1e-9 * scale:
            raise ValueError(f"the task Jacobian has rank {k} < {m} at the start posture")
        a, b = a + k, b + k
        M[[k, a]] = M[[a, k]]
        M[:, [k, b]] = M[:, [b, k]]
        perm[[k, b]] = perm[[b, k]]
        M[k + 1:, k:] -= np.outer(M[k + 1:, k] / M[k, k], M[k, k:])
    return np.concatenate([perm[:m], np.sort(perm[m:])]).astype(np.int64)


@njit(cache=True, _nrt=False)
def null_space_block_ws(J, m, cols, N, G, LU, piv):
    """The block basis ``N`` (n, k) of the first ``m`` rows of ``J`` and its right inverse ``G``.

    Allocates nothing.  Where ``A`` is singular (an exact zero pivot) ``N`` and ``G`` are zero.

    Parameters
    ----------
    J : (r, n) float64 array, r >= m
        A Jacobian whose first ``m`` rows are the task's (the geometric Jacobian ``Jg``: its
        position rows for the position task, all six for the pose task).
    m : int
        Task rows; ``k = n - m`` (``N.shape[1]``).
    cols : (n,) int64 array
        The split (:func:`choose_columns`): ``A = J[:m, cols[:m]]``.
    N : (n, k) float64 array
        Output: ``N[cols[:m]] = -A^{-1} B``, ``N[cols[m + c], c] = 1`` (dimensionless).
    G : (n, m) float64 array
        Output: the right inverse ``G[cols[:m]] = A^{-1}``, zero on ``B``'s rows (``J G = I``).
    LU : (m, m) float64 array
        Scratch: the LU factors of ``A`` (partial pivoting).
    piv : (m,) int64 array
        Scratch: the row order of the factorisation.
    """
    n, k = N.shape[0], N.shape[1]
    for a in range(m):
        piv[a] = a
        for b in range(m):
            LU[a, b] = J[a, cols[b]]
    for c in range(m):
        p, big = c, abs(LU[c, c])
        for a in range(c + 1, m):
            if abs(LU[a, c]) > big:
                p, big = a, abs(LU[a, c])
        if big == 0.0:
            for i in range(n):
                for j in range(k):
                    N[i, j] = 0.0
                for j in range(m):
                    G[i, j] = 0.0
            return
        if p != c:
            piv[c], piv[p] = piv[p], piv[c]
            for b in range(m):
                LU[c, b], LU[p, b] = LU[p, b], LU[c, b]
        inv = 1.0 / LU[c, c]
        for a in range(c + 1, m):
            f = LU[a, c] * inv
            LU[a, c] = f
            for b in range(c + 1, m):
                LU[a, b] -= f * LU[c, b]
    # solve A z = rhs for each column: rhs_j = -B[:, j] (into N) and e_j (into G)
    for j in range(k + m):
        for a in range(m):                       # forward: L y = P rhs
            r = piv[a]
            s = -J[r, cols[m + j]] if j < k else (1.0 if r == j - k else 0.0)
            for b in range(a):
                s -= LU[a, b] * (N[cols[b], j] if j < k else G[cols[b], j - k])
            if j < k:
                N[cols[a], j] = s
            else:
                G[cols[a], j - k] = s
        for a in range(m - 1, -1, -1):           # back: U z = y
            s = N[cols[a], j] if j < k else G[cols[a], j - k]
            for b in range(a + 1, m):
                s -= LU[a, b] * (N[cols[b], j] if j < k else G[cols[b], j - k])
            if j < k:
                N[cols[a], j] = s / LU[a, a]
            else:
                G[cols[a], j - k] = s / LU[a, a]
    for c in range(k):
        for j in range(k):
            N[cols[m + j], c] = 1.0 if j == c else 0.0
        for a in range(m):
            G[cols[m + c], a] = 0.0


@njit(cache=True, _nrt=False)
def null_space_block_dq_ws(Jg, m, N, G, dN):
    """``dN[q] = d N / d q_q = -G dJ_q N`` of the block basis on a chain of hinges; allocates nothing.

    For columns ``Jg_j = [v_j; w_j]``, ``d Jg_j / dq_q = [w_q x v_j; w_q x w_j]`` for ``j > q`` and
    ``[w_j x v_q; 0]`` for ``j <= q`` (:func:`avsc.robot.spatial.geometric_jacobian_dq_into`), so
    with the prefix sums ``P_q = sum_{j <= q} Jg_j N_j = (Pv, Pw)`` and the total ``S = Jg N``::

        dJg_q N = [w_q x (Sv - Pv) + Pw x v_q;  w_q x (Sw - Pw)]

    of which the first ``m`` rows are ``dJ_q N``.  ``O(n k)`` cross products per joint.

    Parameters
    ----------
    Jg : (6, n) float64 array
        Geometric Jacobian of the end effector (:func:`avsc.robot.spatial.geometric_jacobian_into`).
    m : int
        Task rows: 3 (position) or 6 (pose).
    N : (n, k) float64 array
        The block basis of ``Jg[:m]`` (:func:`null_space_block_ws`).
    G : (n, m) float64 array
        Its right inverse (:func:`null_space_block_ws`).
    dN : (n, n, k) float64 array
        Output: ``dN[q, i, c] = d N[i, c] / d q_q`` [1/rad].
    """
    n, k = N.shape[0], N.shape[1]
    for c in range(k):
        s0 = s1 = s2 = s3 = s4 = s5 = 0.0
        for j in range(n):
            v = N[j, c]
            s0 += Jg[0, j] * v
            s1 += Jg[1, j] * v
            s2 += Jg[2, j] * v
            s3 += Jg[3, j] * v
            s4 += Jg[4, j] * v
            s5 += Jg[5, j] * v
        p0 = p1 = p2 = p3 = p4 = p5 = 0.0
        for q in range(n):
            vx, vy, vz = Jg[0, q], Jg[1, q], Jg[2, q]
            wx, wy, wz = Jg[3, q], Jg[4, q], Jg[5, q]
            v = N[q, c]
            p0 += vx * v
            p1 += vy * v
            p2 += vz * v
            p3 += wx * v
            p4 += wy * v
            p5 += wz * v
            a0, a1, a2 = _cross(wx, wy, wz, s0 - p0, s1 - p1, s2 - p2)
            b0, b1, b2 = _cross(p3, p4, p5, vx, vy, vz)
            u0, u1, u2 = a0 + b0, a1 + b1, a2 + b2
            u3, u4, u5 = _cross(wx, wy, wz, s3 - p3, s4 - p4, s5 - p5)
            for i in range(n):
                g = G[i, 0] * u0 + G[i, 1] * u1 + G[i, 2] * u2
                if m == 6:
                    g += G[i, 3] * u3 + G[i, 4] * u4 + G[i, 5] * u5
                dN[q, i, c] = -g

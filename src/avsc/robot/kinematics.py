"""Kinematics of a planar serial arm of revolute joints.

This module is shared by the controller and the simulator: it holds only
geometry (link lengths), never masses or inertias.

Conventions
-----------
* ``n`` joints, joint ``i`` (0-based) sits at point ``P[i]``; ``P[0]`` is the
  base at the origin and ``P[n]`` is the end effector ``x``.
* Joint angles are relative; link ``i`` points along ``theta_i = q_0 + ... + q_i``.
* All lengths are in metres, angles in radians.

Every function here is compiled with numba and writes into caller-provided
arrays, so that the closed loop allocates nothing per step.  Thin Python
wrappers that allocate are given for interactive use and tests.
"""
# Over 400 lines only with its numpydoc docstrings (every parameter documented, with units and
# shapes); its code is about 200 lines, which read as one piece.
from __future__ import annotations

import numpy as np
from numba import njit
from .._glossary import ARM


@njit(cache=True)
@ARM
def link_points_into(L, q, P):
    """Joint and end-effector positions.

    Parameters
    ----------
    P : (n+1, 2) float array, out
        ``P[i]`` is the position of joint ``i`` [m]; ``P[n]`` is the end effector.
    """
    n = L.shape[0]
    th = 0.0
    P[0, 0] = 0.0
    P[0, 1] = 0.0
    for i in range(n):
        th += q[i]
        P[i + 1, 0] = P[i, 0] + L[i] * np.cos(th)
        P[i + 1, 1] = P[i, 1] + L[i] * np.sin(th)


@njit(cache=True)
def jacobian_into(P, J):
    """End-effector Jacobian ``J = dx/dq``.

    Column ``j`` is ``z x (x - P[j])`` for a revolute joint about the plane's normal.

    Parameters
    ----------
    P : (n+1, 2) float array
        Output of :func:`link_points_into`.
    J : (2, n) float array, out
        Jacobian [m/rad].
    """
    n = P.shape[0] - 1
    xe = P[n, 0]
    ye = P[n, 1]
    for j in range(n):
        J[0, j] = -(ye - P[j, 1])
        J[1, j] = xe - P[j, 0]


@njit(cache=True)
def jacobian_dq_into(P, dJ):
    """Derivative of the Jacobian in q: ``dJ[i, :, j] = d J[:, j] / d q_i``.

    For a planar chain ``d^2 x / dq_i dq_j = -(x - P[max(i, j)])``.

    Parameters
    ----------
    P : (n+1, 2) float array
    dJ : (n, 2, n) float array, out
        [m/rad^2].
    """
    n = P.shape[0] - 1
    for i in range(n):
        for j in range(n):
            k = i if i > j else j
            dJ[i, 0, j] = -(P[n, 0] - P[k, 0])
            dJ[i, 1, j] = -(P[n, 1] - P[k, 1])


@njit(cache=True)
def null_space_into(J, N):
    """A smooth basis ``N`` of the null space of ``J`` (no inversion).

    With ``J = [Ja | Jb]``, ``Ja`` the first two columns (2x2) and ``Jb`` the
    remaining ``k = n - 2`` columns::

        N = [ -adj(Ja) Jb ]
            [ det(Ja) I_k ]

    Then ``J N = -Ja adj(Ja) Jb + det(Ja) Jb = 0`` identically.  ``N`` is a
    polynomial in the entries of ``J``, hence as smooth as the kinematics, and
    it never flips sign.  For ``n = 3`` it equals the cross product of the two
    rows of ``J`` (the choice of the reading notes): it vanishes only where
    ``J`` loses rank.  For ``n > 3`` its columns become dependent where the
    first two columns of ``J`` are parallel (base, joint 1 and the end effector
    collinear), which is where ``det(Ja) = 0``; this is documented in the README.

    Parameters
    ----------
    J : (2, n) float array
    N : (n, n-2) float array, out
    """
    n = J.shape[1]
    k = n - 2
    (a, b), (c, d) = (J[0, 0], J[0, 1]), (J[1, 0], J[1, 1])  # Ja, the first two columns
    det = a * d - b * c
    for col in range(k):
        j0 = J[0, 2 + col]
        j1 = J[1, 2 + col]
        # adj(Ja) = [[d, -b], [-c, a]]
        N[0, col] = -(d * j0 - b * j1)
        N[1, col] = -(-c * j0 + a * j1)
        for r in range(k):
            N[2 + r, col] = det if r == col else 0.0


@njit(cache=True)
def null_space_dq_into(J, dJ, dN):
    """Derivative of :func:`null_space_into`: ``dN[i] = dN / dq_i``.

    Parameters
    ----------
    J : (2, n) float array
    dJ : (n, 2, n) float array
        Output of :func:`jacobian_dq_into`.
    dN : (n, n, n-2) float array, out
    """
    n = J.shape[1]
    k = n - 2
    dN01 = np.empty((n, 2, k))
    ddet = np.empty(n)
    null_space_dq_compact_into(J, dJ, dN01, ddet)
    for i in range(n):
        for col in range(k):
            dN[i, 0, col] = dN01[i, 0, col]
            dN[i, 1, col] = dN01[i, 1, col]
            for r in range(k):
                dN[i, 2 + r, col] = ddet[i] if r == col else 0.0


@njit(cache=True)
def null_space_dq_compact_into(J, dJ, dN01, ddet):
    """The non-zero part of :func:`null_space_dq_into`, in O(n^2) instead of O(n^3).

    ``dN[i]`` has non-zero entries only in its first two rows and on the
    diagonal of its lower ``k x k`` block, where it equals ``d det(Ja) / dq_i``.

    Parameters
    ----------
    J : (2, n) float array
    dJ : (n, 2, n) float array
        Output of :func:`jacobian_dq_into`.
    dN01 : (n, 2, n-2) float array, out
        ``dN01[i, r, col] = dN[i, r, col]`` for ``r = 0, 1``.
    ddet : (n,) float array, out
        ``d det(Ja) / dq_i`` (= ``dN[i, 2 + col, col]``).
    """
    n = J.shape[1]
    k = n - 2
    (a, b), (c, d) = (J[0, 0], J[0, 1]), (J[1, 0], J[1, 1])  # Ja, the first two columns
    for i in range(n):
        da = dJ[i, 0, 0]
        db = dJ[i, 0, 1]
        dc = dJ[i, 1, 0]
        dd = dJ[i, 1, 1]
        ddet[i] = da * d + a * dd - db * c - b * dc
        for col in range(k):
            j0 = J[0, 2 + col]
            j1 = J[1, 2 + col]
            dj0 = dJ[i, 0, 2 + col]
            dj1 = dJ[i, 1, 2 + col]
            dN01[i, 0, col] = -(dd * j0 + d * dj0 - db * j1 - b * dj1)
            dN01[i, 1, col] = -(-dc * j0 - c * dj0 + da * j1 + a * dj1)


@njit(cache=True, inline="always")
def _along(P, link, o):
    """Link ``link``'s vector ``u``, ``|u|^2``, the centre ``o`` from the link's start ``w``, and
    ``t = w.u / |u|^2`` (where the nearest point of the line lies, 0 and 1 at the joints)."""
    ax = P[link, 0]
    ay = P[link, 1]
    ux = P[link + 1, 0] - ax
    uy = P[link + 1, 1] - ay
    uu = ux * ux + uy * uy
    wx = o[0] - ax
    wy = o[1] - ay
    t = (wx * ux + wy * uy) / uu
    return ux, uy, uu, wx, wy, t


@njit(cache=True, inline="always")
def _across(ux, uy, uu, wx, wy):
    """The link's unit tangent ``e_t`` and normal ``e_n``, the signed distance ``rho = e_n . w`` of
    the centre from the link's line and its sign (from :func:`_along`)."""
    Ll = np.sqrt(uu)
    etx = ux / Ll
    ety = uy / Ll
    enx = -ety
    eny = etx
    rho = enx * wx + eny * wy
    sg = 1.0 if rho >= 0.0 else -1.0
    return etx, ety, enx, eny, rho, sg


@njit(cache=True)
@ARM
def segment_distance(P, link, o, R):
    """The clearance of :func:`segment_clearance` alone, in O(1) (no derivatives).

    Evaluates the same expressions, so the value is bit-identical.
    """
    ux, uy, uu, wx, wy, t = _along(P, link, o)
    if 0.0 < t < 1.0:
        etx, ety, enx, eny, rho, sg = _across(ux, uy, uu, wx, wy)
        return sg * rho - R
    jp = link if t <= 0.0 else link + 1
    vx = o[0] - P[jp, 0]
    vy = o[1] - P[jp, 1]
    return np.sqrt(vx * vx + vy * vy) - R


@njit(cache=True, inline="always")
def segment_clearance(P, link, o, R, grad_q, grad_o, hess_qq, hess_qo, want_hess):
    """Signed clearance between a circle and a link segment, with derivatives.

    The clearance is ``d = |o - c| - R`` where ``c`` is the point of link
    ``link`` (segment ``P[link] -> P[link+1]``) nearest to the circle's centre
    ``o``.  It is negative when the circle overlaps the link.

    Where the nearest point is inside the segment, ``d = |rho| - R`` with
    ``rho = e_n . (o - P[link])`` the distance to the link's line (``e_n`` the
    link's unit normal); otherwise it is the distance to the nearer end point.
    ``d`` is C1 everywhere away from ``|o - c| = 0``; its Hessian jumps where
    the nearest point moves onto an end point.

    Parameters
    ----------
    P : (n+1, 2) float array
        Joint positions [m].
    link : int
        0-based link index.
    o : (2,) float array
        Circle centre [m].
    R : float
        Circle radius [m].
    grad_q : (n,) float array, out
        ``dd/dq`` [m/rad].
    grad_o : (2,) float array, out
        ``dd/do`` [-].
    hess_qq : (n, n) float array, out
        ``d2d/dq2`` [m/rad^2]; written only if ``want_hess``.
    hess_qo : (n, 2) float array, out
        ``d2d/dq do`` [1/rad]; written only if ``want_hess``.
    want_hess : bool

    Returns
    -------
    float
        The clearance ``d`` [m].
    """
    n = P.shape[0] - 1
    ux, uy, uu, wx, wy, t = _along(P, link, o)
    for i in range(n):
        grad_q[i] = 0.0
    if want_hess:
        for i in range(n):
            hess_qo[i, 0] = 0.0
            hess_qo[i, 1] = 0.0
            for j in range(n):
                hess_qq[i, j] = 0.0
    if 0.0 < t < 1.0:
        etx, ety, enx, eny, rho, sg = _across(ux, uy, uu, wx, wy)
        grad_o[0] = sg * enx
        grad_o[1] = sg * eny
        for i in range(link + 1):
            grad_q[i] = -sg * (etx * (o[0] - P[i, 0]) + ety * (o[1] - P[i, 1]))
        if want_hess:
            for i in range(link + 1):
                hess_qo[i, 0] = -sg * etx
                hess_qo[i, 1] = -sg * ety
                for j in range(link + 1):
                    m = i if i < j else j
                    hess_qq[i, j] = -sg * (enx * (o[0] - P[m, 0]) + eny * (o[1] - P[m, 1]))
        return sg * rho - R
    # nearest point is an end point P[jp]
    jp = link if t <= 0.0 else link + 1
    px = P[jp, 0]
    py = P[jp, 1]
    vx = o[0] - px
    vy = o[1] - py
    r = np.sqrt(vx * vx + vy * vy)
    nx = vx / r
    ny = vy / r
    grad_o[0] = nx
    grad_o[1] = ny
    # dp/dq_i = z x (p - P[i]) = (-(py - P[i,1]), px - P[i,0]) for i < jp
    for i in range(jp):
        jx = -(py - P[i, 1])
        jy = px - P[i, 0]
        grad_q[i] = -(nx * jx + ny * jy)
    if want_hess:
        for i in range(jp):
            jix = -(py - P[i, 1])
            jiy = px - P[i, 0]
            # tangential part (I - n n^T) Jp_i
            tix = jix - nx * (nx * jix + ny * jiy)
            tiy = jiy - ny * (nx * jix + ny * jiy)
            hess_qo[i, 0] = -tix / r
            hess_qo[i, 1] = -tiy / r
            for j in range(jp):
                jjx = -(py - P[j, 1])
                jjy = px - P[j, 0]
                m = i if i > j else j
                hess_qq[i, j] = (tix * jjx + tiy * jjy) / r + (
                    nx * (px - P[m, 0]) + ny * (py - P[m, 1])
                )
        return r - R
    return r - R


# --- allocating wrappers, for interactive use and tests -------------------


@ARM
def link_points(L: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Joint positions ``(n+1, 2)`` [m] for link lengths ``L`` (n,) and angles ``q`` (n,)."""
    L = np.ascontiguousarray(L, dtype=float)
    P = np.empty((L.shape[0] + 1, 2))
    link_points_into(L, np.ascontiguousarray(q, dtype=float), P)
    return P


@ARM
def end_effector(L: np.ndarray, q: np.ndarray) -> np.ndarray:
    """End-effector position ``x`` (2,) [m]."""
    return link_points(L, q)[-1].copy()


@ARM
def jacobian(L: np.ndarray, q: np.ndarray) -> np.ndarray:
    """End-effector Jacobian ``J`` (2, n) [m/rad]."""
    P = link_points(L, q)
    J = np.empty((2, P.shape[0] - 1))
    jacobian_into(P, J)
    return J


@ARM
def null_space(L: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Smooth null-space basis ``N`` (n, n-2) of ``J`` (see :func:`null_space_into`)."""
    J = jacobian(L, q)
    N = np.empty((J.shape[1], J.shape[1] - 2))
    null_space_into(J, N)
    return N


@ARM
def clearance(L: np.ndarray, q: np.ndarray, link: int, o: np.ndarray, R: float):
    """Clearance of circle ``(o, R)`` from link ``link`` and its derivatives.

    Returns
    -------
    d : float
        Clearance [m].
    grad_q : (n,) array
    grad_o : (2,) array
    hess_qq : (n, n) array
    hess_qo : (n, 2) array
    """
    P = link_points(L, q)
    n = P.shape[0] - 1
    gq = np.empty(n)
    go = np.empty(2)
    hqq = np.empty((n, n))
    hqo = np.empty((n, 2))
    d = segment_clearance(P, link, np.ascontiguousarray(o, dtype=float), float(R), gq, go, hqq, hqo, True)
    return d, gq, go, hqq, hqo

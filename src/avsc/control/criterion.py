"""The null-space criterion and the extended task space (eqs. 1-3).

The criterion (our choice; the paper leaves Omega open) is::

    Omega(q, xo) = 1/2 k_q |q|^2 + sum_{j, l in links(j)} B(d_jl(q, xo_j))
    B(d)         = k_obs ((d0 - d)_+ / d0)^3

with ``d_jl`` the clearance between obstacle ``j`` and link ``l``
(:func:`avsc.robot.kinematics.segment_clearance`).  ``B`` is C2, vanishes
with its first two derivatives at ``d = d0``, and its curvature
``B'' = 6 k_obs (d0 - d) / d0^3`` stays bounded, which keeps the h-row of
``Je`` well scaled (a ``1/d^2`` barrier does not).  This cubic is the paper
scenes' choice (``criterion.barrier_power = 3``).  The default is ``p = 4``,
``B = k_obs ((d0 - d)_+ / d0)^4``, continued inside the obstacle by
:func:`avsc.control.hnorm.barrier_in`, with ``h`` scaled by the state-dependent
``c(q, xo)`` of :mod:`avsc.control.hnorm` (``criterion.h_normalize``) and the obstacle's
part of the h-rate bounded (``criterion.h_feed_limit``, :func:`avsc.control.hnorm.limit_feed_ws`);
the packed ``crit`` is ``[k_q, k_obs, d0]``, ``[k_q, k_obs, d0, p, nu]`` or
``[k_q, k_obs, d0, p, nu, omega_f, exact]``.  The joint-energy term
keeps ``dOmega/dq`` from vanishing when no obstacle is in range: without it
the self-motion is undamped.

The extended task space is (eqs. 1-3)::

    h  = N^T dOmega/dq                        (n-2,)
    X  = [x; h]                                (n,)
    Je = [J; dh/dq]                            (n, n)
    Xdot = [J dq; dh/dq dq + sum_j dh/dxo_j dxo_j]

Units: ``h`` is in [J/rad * m^2] (``N`` is a product of Jacobian entries);
it is a coordinate to regulate to zero, not a physical quantity.
"""
# Over 400 lines only with its numpydoc docstrings (every parameter documented, with units and
# shapes); its code is about 230 lines, which read as one piece.
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from .._scratch import scratch
from .hnorm import barrier_in, limit_feed_ws, normalize_h_ws
from .safety import safety_weights, weight_rows
from ..robot.kinematics import (
    jacobian_dq_into,
    jacobian_into,
    link_points_into,
    null_space_dq_compact_into,
    null_space_into,
    segment_clearance,
    segment_distance,
)


@njit(cache=True)
def barrier(d, k_obs, d0):
    """The clearance barrier ``B(d)`` and its first two derivatives in ``d``.

    Parameters
    ----------
    d : float
        Clearance [m].
    k_obs : float
        Barrier height at contact [J].
    d0 : float
        Range of the barrier [m].
    """
    if d >= d0:
        return 0.0, 0.0, 0.0
    z = (d0 - d) / d0
    return k_obs * z * z * z, -3.0 * k_obs * z * z / d0, 6.0 * k_obs * z / (d0 * d0)


@njit(cache=True)
def criterion_into(P, q, opos, orad, omask, crit, grad, hess, mixed, clear):
    """Omega, its gradient and Hessian in q, and its mixed derivative in (q, xo).

    Parameters
    ----------
    P : (n+1, 2) float array
        Joint positions [m].
    q : (n,) float array
        Joint angles [rad].
    opos : (m, 2) float array
        Obstacle centres [m].
    orad : (m,) float array
        Obstacle radii [m].
    omask : (m, n) float array
        1 where obstacle ``j`` constrains link ``l``, else 0.
    crit : (3,) float array
        ``[k_q, k_obs, d0]``.
    grad : (n,) float array, out
        ``dOmega/dq``.
    hess : (n, n) float array, out
        ``d2 Omega / dq2``.
    mixed : (m, n, 2) float array, out
        ``d2 Omega / dq dxo_j``.
    clear : (m, n) float array, out
        Clearance of every obstacle from every link [m] (constrained or not).

    Returns
    -------
    float
        ``Omega``.
    """
    n = q.shape[0]
    m = opos.shape[0]
    return criterion_ws(
        P,
        q,
        opos,
        orad,
        omask,
        crit,
        grad,
        hess,
        mixed,
        clear,
        np.empty(m),
        np.empty(n),
        np.empty(2),
        np.empty((n, n)),
        np.empty((n, 2)),
        True,
    )


@njit(cache=True, inline="always")
def criterion_ws(P, q, opos, orad, omask, crit, grad, hess, mixed, clear, touched, gq, go, hqq, hqo, all_clear):
    """:func:`criterion_into` with scratch arrays; allocates nothing.

    Only the constrained obstacle-link pairs within ``d0`` are differentiated
    (the others contribute exact zeros), and only the first ``link + 1``
    joints, on which a link's clearance depends.

    Parameters
    ----------
    touched : (m,) float array, out
        1 where obstacle ``j`` has a pair within ``d0`` (``mixed[j]`` non-zero), else 0.
    gq, go, hqq, hqo : scratch of shapes (n,), (2,), (n, n), (n, 2)
    all_clear : bool
        Fill ``clear`` for every pair; when False, only the constrained pairs
        (the others are set to NaN).
    P : (n+1, 2) float array
        Joint positions [m] (:func:`avsc.robot.kinematics.link_points`); row n is the
        end effector.
    q : (n,) float array
        Joint angles [rad].
    opos : (m, 2) float array
        Obstacle centres [m].
    orad : (m,) float array
        Obstacle radii [m].
    omask : (m, n) float array
        1 where the criterion keeps link l clear of obstacle j, else 0.
    crit : (3,) float array
        ``[c k_q, c k_obstacle, d0]`` (:func:`avsc.sim.models.criterion_row`).
    grad : (n,) float array
        Output: dOmega/dq.
    hess : (n, n) float array
        Output: d2Omega/dq2.
    mixed : (m, n, 2) float array
        Output: d2Omega/dq dxo.
    clear : (m, n) float array
        Output: clearance of every obstacle from every link [m].
    """
    n = q.shape[0]
    m = opos.shape[0]
    kq = crit[0]
    kobs = crit[1]
    d0 = crit[2]
    power = crit[3] if crit.shape[0] > 3 else 3.0
    val = 0.0
    for i in range(n):
        val += 0.5 * kq * q[i] * q[i]
        grad[i] = kq * q[i]
        for j in range(n):
            hess[i, j] = kq if i == j else 0.0
    for j in range(m):
        touched[j] = 0.0
        for i in range(n):
            mixed[j, i, 0] = 0.0
            mixed[j, i, 1] = 0.0
        for link in range(n):
            active = omask[j, link] != 0.0
            if not (active or all_clear):
                clear[j, link] = np.nan
                continue
            d = segment_distance(P, link, opos[j], orad[j])
            clear[j, link] = d
            if not active or d >= d0:
                continue
            touched[j] = 1.0
            segment_clearance(P, link, opos[j], orad[j], gq, go, hqq, hqo, True)
            if power == 3.0:
                b, b1, b2 = barrier(d, kobs, d0)
            else:
                b, b1, b2 = barrier_in(d, kobs, d0, power, orad[j])
            val += b
            # d depends on q_0..q_link only
            for i in range(link + 1):
                grad[i] += b1 * gq[i]
                for k in range(link + 1):
                    hess[i, k] += b2 * gq[i] * gq[k] + b1 * hqq[i, k]
                mixed[j, i, 0] += b2 * gq[i] * go[0] + b1 * hqo[i, 0]
                mixed[j, i, 1] += b2 * gq[i] * go[1] + b1 * hqo[i, 1]
    return val


class ExtendedWork(NamedTuple):
    """Scratch arrays of :func:`extended_state_ws` (see :func:`extended_workspace`).

    Attributes
    ----------
    P : ndarray
        (n+1, 2) joint positions.
    J : ndarray
        (2, n) end-effector Jacobian.
    dJ : ndarray
        (n, 2, n) dJ/dq_i.
    N : ndarray
        (n, k) null-space basis.
    dN01 : ndarray
        (n, 2, k), see null_space_dq_compact_into.
    ddet : ndarray
        (n,) scratch of the null-space derivative.
    g : ndarray
        (n,) dOmega/dq.
    H : ndarray
        (n, n) d2Omega/dq2.
    G : ndarray
        (m, n, 2) d2Omega/dq dxo.
    touched : ndarray
        (m,) whether obstacle j is within range of a constrained link.
    gq : ndarray
        (n,) scratch: clearance derivative in q.
    go : ndarray
        (2,) scratch: clearance derivative in the obstacle centre.
    hqq : ndarray
        (n, n) scratch: clearance second derivative in q.
    hqo : ndarray
        (n, 2) scratch: clearance mixed derivative.
    sq : ndarray
        (n,) ``dS/dq`` of the barrier stiffness ``S`` of :mod:`avsc.control.hnorm` [J/rad^3].
    so : ndarray
        (m, 2) ``dS/dxo`` of ``S`` in each obstacle centre [J/(rad^2 m)].
    """

    P: np.ndarray  # (n+1, 2) joint positions
    J: np.ndarray  # (2, n)
    dJ: np.ndarray  # (n, 2, n)
    N: np.ndarray  # (n, k)
    dN01: np.ndarray  # (n, 2, k), see null_space_dq_compact_into
    ddet: np.ndarray  # (n,)
    g: np.ndarray  # (n,) dOmega/dq
    H: np.ndarray  # (n, n) d2Omega/dq2
    G: np.ndarray  # (m, n, 2) d2Omega/dq dxo
    touched: np.ndarray  # (m,)
    gq: np.ndarray  # (n,)
    go: np.ndarray  # (2,)
    hqq: np.ndarray  # (n, n)
    hqo: np.ndarray  # (n, 2)
    sq: np.ndarray  # (n,) dS/dq of avsc.control.hnorm
    so: np.ndarray  # (m, 2) dS/dxo of avsc.control.hnorm


@scratch
def extended_workspace(n, m):
    """Allocate the scratch arrays of :func:`extended_state_ws` for ``n`` joints, ``m`` obstacles.

    Parameters
    ----------
    n : int
        Number of joints.
    m : int
        Number of obstacles.
    """
    k = n - 2
    return ExtendedWork(
        np.empty((n + 1, 2)),
        np.empty((2, n)),
        np.empty((n, 2, n)),
        np.empty((n, k)),
        np.empty((n, 2, k)),
        np.empty(n),
        np.empty(n),
        np.empty((n, n)),
        np.empty((m, n, 2)),
        np.empty(m),
        np.empty(n),
        np.empty(2),
        np.empty((n, n)),
        np.empty((n, 2)),
        np.empty(n),
        np.empty((m, 2)),
    )


@njit(cache=True)
def extended_state_into(L, q, dq, opos, ovel, orad, omask, crit, X, Xdot, Je, clear):
    """Extended task-space state and Jacobian (eqs. 1-3).

    Parameters
    ----------
    L : (n,) float array
        Link lengths [m].
    q, dq : (n,) float arrays
        Joint angles [rad] and rates [rad/s].
    opos, ovel : (m, 2) float arrays
        Obstacle centres [m] and velocities [m/s].
    orad : (m,) float array
    omask : (m, n) float array
    crit : (3,) float array
        ``[k_q, k_obs, d0]``.
    X : (n,) float array, out
        ``[x; h]``.
    Xdot : (n,) float array, out
        ``[J dq; hdot]``.
    Je : (n, n) float array, out
        ``[J; dh/dq]``.
    clear : (m, n) float array, out
        Clearances [m].
    """
    ws = extended_workspace(q.shape[0], opos.shape[0])
    extended_state_ws(L, q, dq, opos, ovel, orad, omask, crit, X, Xdot, Je, clear, ws, True)


@njit(cache=True, inline="always")
def extended_state_ws(L, q, dq, opos, ovel, orad, omask, crit, X, Xdot, Je, clear, ws, all_clear):
    """:func:`extended_state_into` with scratch arrays ``ws`` (:func:`extended_workspace`).

    Allocates nothing and costs O(n^2 + m n) plus O(n^2) per constrained pair
    within ``d0``: the sums below skip the entries of ``N`` and ``dN/dq``
    that are zero by construction (:func:`~avsc.robot.kinematics.null_space_into`).
    With ``all_clear`` False only the constrained pairs of ``clear`` are filled.

    Parameters
    ----------
    L : (n,) float array
        Link lengths [m].
    q : (n,) float array
        Joint angles [rad].
    dq : (n,) float array
        Joint rates [rad/s].
    opos : (m, 2) float array
        Obstacle centres [m].
    ovel : (m, 2) float array
        Obstacle velocities [m/s].
    orad : (m,) float array
        Obstacle radii [m].
    omask : (m, n) float array
        1 where the criterion keeps link l clear of obstacle j, else 0.
    crit : (3,) float array
        ``[c k_q, c k_obstacle, d0]`` (:func:`avsc.sim.models.criterion_row`).
    X : (n,) float array
        Output: ``[x; h]``.
    Xdot : (n,) float array
        Output: its time derivative.
    Je : (n, n) float array
        Output: ``[J; dh/dq]``.
    clear : (m, n) float array
        Output: clearances [m].
    ws : ExtendedWork
        Scratch arrays (:func:`extended_workspace`).
    all_clear : bool
        Compute the clearance of every obstacle-link pair (for the log), not only the
        constrained ones.
    """
    n = q.shape[0]
    k = n - 2
    m = opos.shape[0]
    P = ws.P
    J = ws.J
    dJ = ws.dJ
    N = ws.N
    dN01 = ws.dN01
    ddet = ws.ddet
    g = ws.g
    H = ws.H
    G = ws.G
    touched = ws.touched
    link_points_into(L, q, P)
    jacobian_into(P, J)
    jacobian_dq_into(P, dJ)
    null_space_into(J, N)
    null_space_dq_compact_into(J, dJ, dN01, ddet)
    criterion_ws(P, q, opos, orad, omask, crit, g, H, G, clear, touched, ws.gq, ws.go, ws.hqq, ws.hqo, all_clear)
    X[0] = P[n, 0]
    X[1] = P[n, 1]
    for r in range(2):
        acc = 0.0
        for i in range(n):
            Je[r, i] = J[r, i]
            acc += J[r, i] * dq[i]
        Xdot[r] = acc
    for a in range(k):
        # N[:, a] is non-zero in rows 0, 1 and 2 + a only (eq. 3 with the cofactor basis)
        ra = 2 + a
        ha = 0.0
        ha += N[0, a] * g[0]
        ha += N[1, a] * g[1]
        ha += N[ra, a] * g[ra]
        X[2 + a] = ha
        hd = 0.0
        for i in range(n):
            # dh_a/dq_i = sum_r dN[i, r, a] g_r + sum_r N[r, a] H[r, i]
            acc = 0.0
            acc += dN01[i, 0, a] * g[0] + N[0, a] * H[0, i]
            acc += dN01[i, 1, a] * g[1] + N[1, a] * H[1, i]
            acc += ddet[i] * g[ra] + N[ra, a] * H[ra, i]
            Je[2 + a, i] = acc
            hd += acc * dq[i]
        for j in range(m):
            if touched[j] == 0.0:
                continue
            for c in range(2):
                acc = 0.0
                acc += N[0, a] * G[j, 0, c]
                acc += N[1, a] * G[j, 1, c]
                acc += N[ra, a] * G[j, ra, c]
                hd += acc * ovel[j, c]
        Xdot[2 + a] = hd
    cn = 1.0
    if crit.shape[0] > 4 and crit[4] > 0.0:
        # h -> c(q, xo) h (avsc.control.hnorm), criterion.h_normalize > 0
        cn = normalize_h_ws(P, dq, opos, ovel, orad, omask, crit, X, Xdot, Je, touched, ws.gq, ws.go, ws.hqq, ws.hqo, ws.sq, ws.so)
    if crit.shape[0] > 5 and crit[5] > 0.0:
        # the obstacle's part of the h-rate bounded (avsc.control.hnorm.limit_feed_ws), criterion.h_feed_limit > 0;
        # ddet is free once the rows of Je are built
        limit_feed_ws(N, G, touched, ovel, crit, cn, X, Xdot, Je, ddet, ws.so)
    if crit.shape[0] > 9 and crit[7] > 0.0:
        # safety first (avsc.control.safety): the torque rows of the task weakened, those of h
        # strengthened near contact; X and Xdot are formed by now and stay
        dmin = np.inf
        for j in range(m):
            for link in range(n):
                if omask[j, link] != 0.0 and clear[j, link] < dmin:
                    dmin = clear[j, link]
        sig, bet = safety_weights(dmin, crit[7], crit[8], crit[9])
        weight_rows(Je, 2, sig, bet)


def extended_state(L, q, dq, opos, ovel, orad, omask, crit):
    """Allocating wrapper of :func:`extended_state_into`.

    Parameters
    ----------
    L : (n,) float array
        Link lengths [m].
    q : (n,) float array
        Joint angles [rad].
    dq : (n,) float array
        Joint rates [rad/s].
    opos : (m, 2) float array
        Obstacle centres [m].
    ovel : (m, 2) float array
        Obstacle velocities [m/s].
    orad : (m,) float array
        Obstacle radii [m].
    omask : (m, n) float array
        1 where the criterion keeps link l clear of obstacle j, else 0.
    crit : (3,) float array
        ``[c k_q, c k_obstacle, d0]`` (:func:`avsc.sim.models.criterion_row`).

    Returns
    -------
    X : (n,) array
    Xdot : (n,) array
    Je : (n, n) array
    clear : (m, n) array
    """
    L = np.ascontiguousarray(L, dtype=float)
    n = L.shape[0]
    opos = np.ascontiguousarray(np.reshape(opos, (-1, 2)), dtype=float)
    m = opos.shape[0]
    X = np.empty(n)
    Xdot = np.empty(n)
    Je = np.empty((n, n))
    clear = np.empty((m, n))
    extended_state_into(
        L,
        np.ascontiguousarray(q, dtype=float),
        np.ascontiguousarray(dq, dtype=float),
        opos,
        np.ascontiguousarray(np.reshape(ovel, (-1, 2)), dtype=float),
        np.ascontiguousarray(orad, dtype=float).reshape(-1),
        np.ascontiguousarray(omask, dtype=float).reshape(m, n),
        np.ascontiguousarray(crit, dtype=float),
        X,
        Xdot,
        Je,
        clear,
    )
    return X, Xdot, Je, clear


def omega(L, q, opos, orad, omask, crit):
    """The criterion ``Omega`` and its gradient (n,) and Hessian (n, n) in q, and mixed (m, n, 2).

    Parameters
    ----------
    L : (n,) float array
        Link lengths [m].
    q : (n,) float array
        Joint angles [rad].
    opos : (m, 2) float array
        Obstacle centres [m].
    orad : (m,) float array
        Obstacle radii [m].
    omask : (m, n) float array
        1 where the criterion keeps link l clear of obstacle j, else 0.
    crit : (3,) float array
        ``[c k_q, c k_obstacle, d0]`` (:func:`avsc.sim.models.criterion_row`).
    """
    L = np.ascontiguousarray(L, dtype=float)
    n = L.shape[0]
    q = np.ascontiguousarray(q, dtype=float)
    opos = np.ascontiguousarray(np.reshape(opos, (-1, 2)), dtype=float)
    m = opos.shape[0]
    P = np.empty((n + 1, 2))
    link_points_into(L, q, P)
    g = np.empty(n)
    H = np.empty((n, n))
    G = np.empty((m, n, 2))
    clear = np.empty((m, n))
    val = criterion_into(
        P,
        q,
        opos,
        np.ascontiguousarray(orad, dtype=float).reshape(-1),
        np.ascontiguousarray(omask, dtype=float).reshape(m, n),
        np.ascontiguousarray(crit, dtype=float),
        g,
        H,
        G,
        clear,
    )
    return val, g, H, G

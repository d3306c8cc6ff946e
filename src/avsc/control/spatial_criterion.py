"""The null-space criterion of a spatial arm: posture term plus capsule-sphere barriers.

::

    Omega(q, xo) = 1/2 k_q sum_i w_i (q_i - c_i)^2 + sum_{j, l: mask[j, l]} B(d_jl(q, xo_j))
    B(d)         = k_obs ((d0 - d)_+ / d0)^3          (as the planar criterion)
    d_jl         = |xo_j - s_l*| - r_l - rho_j        (clearance of sphere j from capsule l)

``s_l*`` is the point of capsule ``l``'s axis segment closest to the centre
``xo_j``.  The posture term pulls each joint to the middle ``c_i`` of its range
with weight ``w_i = (2 / range_i)^2`` (:func:`posture_from_limits`), so that it
doubles as a joint-limit term; ``k_q`` [J] sets its strength.

The extended coordinates (``k = n - m`` of them, ``N`` (n, k) from
:mod:`avsc.robot.spatial_step`), one per column ``N_c`` of the basis::

    h0_c = N_c^T dOmega/dq,   dh0_c/dq = dN_c/dq^T dOmega/dq + N_c^T d2Omega/dq2,
    dh0_c/dxo_j = N_c^T d2Omega/dq dxo_j

A state-dependent scale ``s(q, xo) > 0`` of ``h`` (``h = s h0``, the same zero set)
is applied with :func:`scale_h`, which adds the product-rule terms; ``s = 1`` is
the unscaled criterion.

Clearance derivatives: ``d = min_t phi(q, t)``, ``phi = |xo - s(t)| - r - rho`` on
``s(t) = A + t (B - A)``.  With ``n = (xo - s*) / |xo - s*|`` and the point
Jacobian ``Js[:, i] = w_i x (s* - o_i)`` (joints up to the capsule's body):
``dd/dq = -Js^T n`` and ``dd/dxo = n`` (envelope theorem); the second
derivatives are those of ``phi`` at ``t*``, minus ``phi_qt phi_tt^-1 phi_tq``
when ``t*`` is inside (0, 1).  ``d2 s / dq_i dq_j = w_a x (w_b x (s - o_b))``,
``a = min(i, j)``, ``b = max(i, j)``.

The kernels allocate nothing and are compiled without numba's runtime (``_nrt=False``,
no reference counting; :mod:`avsc.robot.spatial_step`).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from .dampers import add_damper


class CriterionWork(NamedTuple):
    """Outputs and scratch of :func:`criterion_into`, allocated by :func:`new_criterion_work`.

    Sizes: ``n`` joints, ``m`` obstacles (spheres), ``c`` capsules.  The scratch
    block holds the derivatives of one sphere-capsule clearance ``d`` at a time.

    Attributes
    ----------
    omega : (2,) float64 array
        The criterion ``Omega(q, xo)`` [J], and the barrier stiffness ``S`` [J/rad^2] of the
        state-dependent scale of h (:mod:`avsc.control.hnorm`; computed when ``params[4] > 0``).
    grad : (n,) float64 array
        ``dOmega/dq`` [J/rad].
    hess : (n, n) float64 array
        ``d2Omega/dq2`` [J/rad^2].
    mixed : (m, n, 3) float64 array
        ``mixed[j, i, a] = d2Omega / dq_i dxo_{j,a}`` [J/(rad m)].
    clear : (m, c) float64 array
        Clearance ``d_jl`` [m] of sphere ``j`` from capsule ``l``, for every pair
        (masked or not); negative when they overlap.
    h0 : (k,) float64 array
        The unscaled extended coordinates ``h0 = N^T dOmega/dq`` (eq. 3) ([J m^3/rad] for the
        pose task's ``k = 1`` basis, [J/rad] for the block basis).
    dh0 : (k, n) float64 array
        ``dh0_c/dq = dN_c/dq^T dOmega/dq + N_c^T d2Omega/dq2``.
    dh0_dxo : (k, m, 3) float64 array
        ``dh0_c/dxo_j = N_c^T d2Omega/dq dxo_j``.
    Js : (3, n) float64 array
        Scratch: Jacobian [m/rad] of the capsule-axis point ``s*`` closest to the sphere.
    Ju : (3, n) float64 array
        Scratch: Jacobian [m/rad] of the capsule axis ``B - A``.
    gd : (n,) float64 array
        Scratch: ``dd/dq = -Js^T n`` [m/rad].
    dqq : (n, n) float64 array
        Scratch: ``d2d/dq2`` [m/rad^2].
    dqo : (n, 3) float64 array
        Scratch: ``d2d/dq dxo`` [1/rad].
    phi_qt : (n,) float64 array
        Scratch: ``d2phi/dq dt`` [m/rad] at the closest segment parameter ``t*``.
    """

    omega: np.ndarray
    grad: np.ndarray
    hess: np.ndarray
    mixed: np.ndarray
    clear: np.ndarray
    h0: np.ndarray
    dh0: np.ndarray
    dh0_dxo: np.ndarray
    Js: np.ndarray
    Ju: np.ndarray
    gd: np.ndarray
    dqq: np.ndarray
    dqo: np.ndarray
    phi_qt: np.ndarray


def new_criterion_work(n: int, m: int, c: int, k: int = 1) -> CriterionWork:
    """A zero-filled :class:`CriterionWork`.

    Parameters
    ----------
    n : int
        Number of joints.
    m : int
        Number of obstacles (spheres).
    c : int
        Number of capsules.
    k : int, default 1
        Number of extended coordinates (columns of ``N``).

    Returns
    -------
    CriterionWork
        Arrays sized for ``n``, ``m``, ``c`` and ``k``.
    """
    e = np.zeros
    return CriterionWork(e(2), e(n), e((n, n)), e((m, n, 3)), e((m, c)), e(k), e((k, n)), e((k, m, 3)),
                         e((3, n)), e((3, n)), e(n), e((n, n)), e((n, 3)), e(n))


def posture_from_limits(q_min: np.ndarray, q_max: np.ndarray):
    """Centres and weights of the posture term ``1/2 k_q sum_i w_i (q_i - c_i)^2``.

    ``c`` is the middle of each joint's range and ``w = (2 / range)^2``, so that
    the term is ``k_q / 2`` at either limit; a joint without finite limits gets
    ``c = 0``, ``w = 1 / pi^2``.

    Parameters
    ----------
    q_min : (n,) array_like
        Lower joint limits [rad] (``-inf`` for none).
    q_max : (n,) array_like
        Upper joint limits [rad] (``inf`` for none).

    Returns
    -------
    c : (n,) ndarray
        Posture centres [rad].
    w : (n,) ndarray
        Posture weights [1/rad^2].
    """
    lo, hi = np.asarray(q_min, float), np.asarray(q_max, float)
    finite = np.isfinite(lo) & np.isfinite(hi)
    c = np.where(finite, 0.5 * (lo + hi), 0.0)
    w = np.where(finite, (2.0 / np.where(finite, hi - lo, 1.0)) ** 2, 1.0 / np.pi ** 2)
    return c, w


@njit(cache=True, inline="always")
def _barrier(d, k_obs, d0):
    if d >= d0:
        return 0.0, 0.0, 0.0
    z = (d0 - d) / d0
    return k_obs * z * z * z, -3.0 * k_obs * z * z / d0, 6.0 * k_obs * z / (d0 * d0)


@njit(cache=True, inline="always")
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True, _nrt=False)
def _pair(L, A, B, rad, xo, rho, w, o, Js, Ju, gd, dqq, dqo, pqt, want, d0):
    """Clearance of a sphere from a capsule; with ``want`` and ``d < d0`` its derivatives.

    The derivatives go into ``gd``, ``dqq``, ``dqo`` (scratch of :class:`CriterionWork`,
    as ``Js``, ``Ju`` and ``pqt``) over the joints ``0..L`` only (entries ``[:L + 1]``, ``[:L + 1, :L + 1]``): the joints after the capsule's body
    ``L`` do not move it, and their entries would be exact zeros.  Returns
    ``(d, n0, n1, n2, nl)``: the clearance [m], the unit normal ``n`` (= dd/dxo) and the
    number ``nl`` of joints with derivatives written (0 when none were computed).
    """
    n = w.shape[0]
    u0, u1, u2 = B[0] - A[0], B[1] - A[1], B[2] - A[2]
    uu = u0 * u0 + u1 * u1 + u2 * u2
    t = 0.0
    if uu > 1e-24:
        t = ((xo[0] - A[0]) * u0 + (xo[1] - A[1]) * u1 + (xo[2] - A[2]) * u2) / uu
        t = min(1.0, max(0.0, t))
    s0, s1, s2 = A[0] + t * u0, A[1] + t * u1, A[2] + t * u2
    e0, e1, e2 = xo[0] - s0, xo[1] - s1, xo[2] - s2
    dist = np.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    d = dist - rad - rho
    if dist < 1e-12:
        return d, 0.0, 0.0, 0.0, 0
    n0, n1, n2 = e0 / dist, e1 / dist, e2 / dist
    if not want or d >= d0:
        return d, n0, n1, n2, 0
    nl = min(n, L + 1)
    for j in range(nl):
        Js[0, j], Js[1, j], Js[2, j] = _cross(w[j, 0], w[j, 1], w[j, 2],
                                              s0 - o[j, 0], s1 - o[j, 1], s2 - o[j, 2])
        Ju[0, j], Ju[1, j], Ju[2, j] = _cross(w[j, 0], w[j, 1], w[j, 2], u0, u1, u2)
        gd[j] = -(Js[0, j] * n0 + Js[1, j] * n1 + Js[2, j] * n2)
    # P = I - n n^T ; phi_qq = Js^T P Js / dist - sum_a n_a d2 s_a / dq dq
    for i in range(nl):
        pi0 = Js[0, i] - n0 * (-gd[i])
        pi1 = Js[1, i] - n1 * (-gd[i])
        pi2 = Js[2, i] - n2 * (-gd[i])           # P Js[:, i]
        for j in range(i, nl):
            v = (Js[0, j] * pi0 + Js[1, j] * pi1 + Js[2, j] * pi2) / dist
            # d2 s / dq_i dq_j = w_i x (w_j x (s - o_j)) = w_i x Js[:, j]   (i <= j <= L)
            c0, c1, c2 = _cross(w[i, 0], w[i, 1], w[i, 2], Js[0, j], Js[1, j], Js[2, j])
            v -= n0 * c0 + n1 * c1 + n2 * c2
            dqq[i, j] = v
            dqq[j, i] = v
        # phi_qo = -Js^T P / dist
        dqo[i, 0] = -pi0 / dist
        dqo[i, 1] = -pi1 / dist
        dqo[i, 2] = -pi2 / dist
    if uu > 1e-24 and 0.0 < t < 1.0:
        nu = n0 * u0 + n1 * u1 + n2 * u2
        pu0, pu1, pu2 = u0 - n0 * nu, u1 - n1 * nu, u2 - n2 * nu          # P u
        ptt = (u0 * pu0 + u1 * pu1 + u2 * pu2) / dist
        if ptt > 1e-18:
            for i in range(nl):
                pqt[i] = (-(Ju[0, i] * n0 + Ju[1, i] * n1 + Ju[2, i] * n2)
                          + (Js[0, i] * pu0 + Js[1, i] * pu1 + Js[2, i] * pu2) / dist)
            for i in range(nl):
                for j in range(nl):
                    dqq[i, j] -= pqt[i] * pqt[j] / ptt
                # phi_to = -(P u)^T / dist
                dqo[i, 0] += pqt[i] * pu0 / (dist * ptt)
                dqo[i, 1] += pqt[i] * pu1 / (dist * ptt)
                dqo[i, 2] += pqt[i] * pu2 / (dist * ptt)
    return d, n0, n1, n2, nl


@njit(cache=True, _nrt=False)
def criterion_into(kin, sw, q, opos, orad, omask, params, q_c, q_w, cw):
    """Omega, the clearances and ``h0 = N^T dOmega/dq`` (eq. 3), each with its derivatives.

    The posture term plus a barrier ``B(d) = k_obs ((d0 - d)_+ / d0)^3`` for every
    masked sphere-capsule pair (module docstring).  Clearances are computed for
    every pair; the derivatives of a pair only when it is masked and ``d < d0``,
    and only over the joints up to the capsule's body (the others do not move it).
    Allocates nothing.

    Parameters
    ----------
    kin : SpatialKin
        Capsule bodies and radii (``cap_link``, ``cap_r``); ``n`` joints, ``c`` capsules.
    sw : SpatialWork
        Filled by :func:`avsc.robot.spatial_step.pose_kinematics_into` at ``q``
        (uses ``w, o, N, dN, cap_A, cap_B``).
    q : (n,) float64 array
        Joint angles [rad].
    opos : (m, 3) float64 array
        Obstacle (sphere) centres ``xo_j`` [m] in the world.
    orad : (m,) float64 array
        Obstacle radii ``rho_j`` [m].
    omask : (m, c) float64 array
        Nonzero where obstacle ``j`` constrains capsule ``l``.
    params : (3,) float64 array
        ``[k_q, k_obs, d0]``: posture gain [J], barrier gain [J], barrier range [m].
    q_c : (n,) float64 array
        Posture centres [rad] (:func:`posture_from_limits`).
    q_w : (n,) float64 array
        Posture weights [1/rad^2] (:func:`posture_from_limits`).
    cw : CriterionWork
        Output (:func:`new_criterion_work` for ``n``, ``m``, ``c``, ``k``): ``omega``,
        ``grad``, ``hess``, ``mixed``, ``clear``, ``h0``, ``dh0``, ``dh0_dxo``.
    """
    # the tuples' arrays once, outside the loops
    omega, grad, hess, mixed, clear = cw.omega, cw.grad, cw.hess, cw.mixed, cw.clear
    h0, dh0, dh0_dxo = cw.h0, cw.dh0, cw.dh0_dxo
    Js, Ju, gd, dqq, dqo, pqt = cw.Js, cw.Ju, cw.gd, cw.dqq, cw.dqo, cw.phi_qt
    N, dN, w, o, cap_A, cap_B = sw.N, sw.dN, sw.w, sw.o, sw.cap_A, sw.cap_B
    cap_link, cap_r = kin.cap_link, kin.cap_r
    n, m, c = q.shape[0], opos.shape[0], cap_link.shape[0]
    k_q, k_obs, d0 = params[0], params[1], params[2]
    stiff = params.shape[0] > 4 and params[4] > 0.0
    S = 0.0
    om = 0.0
    for i in range(n):
        dq = q[i] - q_c[i]
        om += 0.5 * k_q * q_w[i] * dq * dq
        grad[i] = k_q * q_w[i] * dq
        for j in range(n):
            hess[i, j] = k_q * q_w[i] if i == j else 0.0
    for jo in range(m):
        for i in range(n):
            for a in range(3):
                mixed[jo, i, a] = 0.0
        for l in range(c):
            want = omask[jo, l] != 0.0
            d, n0, n1, n2, nl = _pair(cap_link[l], cap_A[l], cap_B[l], cap_r[l], opos[jo], orad[jo],
                                      w, o, Js, Ju, gd, dqq, dqo, pqt, want, d0)
            clear[jo, l] = d
            if not (want and d < d0):
                continue
            b0, b1, b2 = _barrier(d, k_obs, d0)
            om += b0
            if stiff:
                # S of the state-dependent scale of h (avsc.control.hnorm, gain form): a bound of the
                # stiffness B'' dd/dq dd/dq^T + B' d2d/dq2 the pair adds along any unit joint direction
                g2 = 0.0
                hf = 0.0
                for i in range(nl):
                    g2 += gd[i] * gd[i]
                    for j in range(nl):
                        hf += dqq[i, j] * dqq[i, j]
                S += abs(b2) * g2 + abs(b1) * np.sqrt(hf)
            for i in range(nl):     # the joints after the capsule's body add exact zeros
                gi = gd[i]
                grad[i] += b1 * gi
                for j in range(nl):
                    hess[i, j] += b2 * gi * gd[j] + b1 * dqq[i, j]
                mixed[jo, i, 0] += b2 * gi * n0 + b1 * dqo[i, 0]
                mixed[jo, i, 1] += b2 * gi * n1 + b1 * dqo[i, 1]
                mixed[jo, i, 2] += b2 * gi * n2 + b1 * dqo[i, 2]
    omega[0] = om
    if omega.shape[0] > 1:
        omega[1] = S
    for cc in range(N.shape[1]):
        h = 0.0
        for i in range(n):
            h += N[i, cc] * grad[i]
        h0[cc] = h
        for k in range(n):
            s = 0.0
            for i in range(n):
                s += dN[k, i, cc] * grad[i] + N[i, cc] * hess[i, k]
            dh0[cc, k] = s
        for jo in range(m):
            for a in range(3):
                s = 0.0
                for i in range(n):
                    s += N[i, cc] * mixed[jo, i, a]
                dh0_dxo[cc, jo, a] = s


@njit(cache=True, _nrt=False)
def scale_h(h0, dh0, dh0_dxo, s, ds_dq, ds_dxo, dh, dh_dxo):
    """Scaled coordinate ``h = s h0`` and its derivatives by the product rule.

    ``dh = s dh0 + h0 ds_dq`` and ``dh_dxo = s dh0_dxo + h0 ds_dxo``; ``s = 1``
    with zero derivatives gives back ``h0``.  Allocates nothing.

    Parameters
    ----------
    h0 : float
        Unscaled coordinate ``N^T dOmega/dq`` (``CriterionWork.h0[0]``).
    dh0 : (n,) float64 array
        ``dh0/dq``.
    dh0_dxo : (m, 3) float64 array
        ``dh0/dxo_j``.
    s : float
        Scale, > 0 (so that ``h`` and ``h0`` have the same zero set); may depend on ``(q, xo)``.
    ds_dq : (n,) float64 array
        ``ds/dq``.
    ds_dxo : (m, 3) float64 array
        ``ds/dxo_j``.
    dh : (n,) float64 array
        Output: ``dh/dq``.
    dh_dxo : (m, 3) float64 array
        Output: ``dh/dxo_j``.

    Returns
    -------
    float
        ``h = s h0``.
    """
    for k in range(dh0.shape[0]):
        dh[k] = s * dh0[k] + h0 * ds_dq[k]
    for j in range(dh0_dxo.shape[0]):
        for a in range(3):
            dh_dxo[j, a] = s * dh0_dxo[j, a] + h0 * ds_dxo[j, a]
    return s * h0


@njit(cache=True, _nrt=False)
def dampers_into(kin, sw, crit, dq, opos, ovel, orad, omask, cw, u):
    """Add the clearance dampers' torques (:mod:`avsc.control.dampers`) to ``u`` (n,) [N m].

    For every masked sphere-capsule pair closer than ``d_r = crit[12]``: its clearance
    gradient ``dd/dq`` (:func:`_pair`), its rate ``dd/dq . dq + n . dxo`` and the force of
    :func:`~avsc.control.dampers.add_damper` along ``dd/dq``.  After
    :func:`criterion_into` at the same state (``cw.clear`` is read; ``cw``'s pair scratch
    is reused).  Allocates nothing.

    Parameters
    ----------
    kin : SpatialKin
        Capsule bodies and radii.
    sw : SpatialWork
        The kinematics at the measured ``q``.
    crit : (13,) float64 array
        Packed criterion; ``[F_c, b, d_r]`` at entries 10-12.
    dq : (n,) float64 array
        Measured joint rates [rad/s].
    opos, ovel : (m, 3) float64 arrays
        Sphere centres [m] and velocities [m/s].
    orad : (m,) float64 array
        Sphere radii [m].
    omask : (m, c) float64 array
        Nonzero where sphere ``j`` constrains capsule ``l``.
    cw : CriterionWork
        After :func:`criterion_into`.
    u : (n,) float64 array, in/out
        Joint torques [N m].
    """
    rng = crit[12]
    for jo in range(opos.shape[0]):
        for l in range(kin.cap_link.shape[0]):
            if omask[jo, l] == 0.0 or not cw.clear[jo, l] < rng:
                continue
            d, n0, n1, n2, nl = _pair(kin.cap_link[l], sw.cap_A[l], sw.cap_B[l], kin.cap_r[l], opos[jo], orad[jo],
                                      sw.w, sw.o, cw.Js, cw.Ju, cw.gd, cw.dqq, cw.dqo, cw.phi_qt, True, rng)
            add_damper(d, n0 * ovel[jo, 0] + n1 * ovel[jo, 1] + n2 * ovel[jo, 2], cw.gd, nl, dq, crit, u)

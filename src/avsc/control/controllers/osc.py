"""Operational-space control with obstacle avoidance in the null space (Khatib).

The end-effector task follows the reference model's first two coordinates
with the dynamically decoupled operational-space law (Khatib, "A unified
approach for motion and force control of robot manipulators: the operational
space formulation", IEEE J. Robotics and Automation 3(1), 1987: task-space
inertia, dynamically consistent inverse and null space), and the redundancy
is used for obstacle avoidance with Khatib's FIRAS potential on the links'
closest points (Khatib, "Real-time obstacle avoidance for manipulators and
mobile robots", Int. J. Robotics Research 5(1), 1986), projected into the
dynamically consistent null space::

    a*   = xm'' + Kv (xm' - x') + Kp (xm - x),    xm'' = a1 xm + a2 xm' + b r   (eq. 8)
    Lam  = (J M^-1 J^T)^-1                         task-space inertia (2, 2)
    Jbar = M^-1 J^T Lam                            dynamically consistent inverse (n, 2)
    F    = Lam (a* - J' q') + Jbar^T b             b = C q' + G + F^v q'
    tau0 = sum_{j, l} eta (1/d_jl - 1/d0) / d_jl^2 grad_q d_jl  - k_post q - D q'
    u    = J^T F + (I - J^T Jbar^T) tau0

``d_jl`` is the clearance of obstacle ``j`` from link ``l`` (for the links
the obstacle constrains, ``obstacles.links``), taken only where
``d_jl < d0`` and floored at :data:`MIN_CLEARANCE`.  The projector satisfies
``J M^-1 (I - J^T Jbar^T) = 0``, so with an exact model the null-space torque
does not change the end-effector acceleration ``x'' = a*``.  The posture term
``-k_post q`` mirrors the joint-energy term of the paper's criterion.

``Lam`` is the singularity-robust damped inverse of
:func:`avsc.control.controllers.linalg.damped_inverse_into` (``controller.dls_sigma``,
``controller.dls_damping``): ``J`` has rank 1 at the stretched start
``q0 = 0``.  Where the damping is active the projection is no longer exact.

``M^, C^, G^, F^v`` are the controller's *estimated* model (``est_dyn``,
``est_aux``) through the model-agnostic :mod:`avsc.robot.rigid_body`; the
plant is never seen.

Packed parameters: ``[osc_Kp, osc_Kv, dls_sigma, dls_damping, osc_eta, osc_d0,
osc_posture, osc_null_damping]``.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ...robot.kinematics import jacobian_into, link_points_into, segment_clearance
from ...robot.rigid_body import mass_matrix_into, rnea
from .linalg import damped_inverse_into, spd_inverse_into
from ..reference import planar_task_acceleration_into
from ..._glossary import ARM

MIN_CLEARANCE = 1e-3
"""Clearance [m] below which the FIRAS force stops growing (keeps it finite in contact)."""


@njit(cache=True)
@ARM
def avoidance_torque_into(P, q, dq, opos, orad, omask, eta, d0, k_post, damp, tau0):
    """Null-space torque before projection: FIRAS repulsion, posture and damping.

    Parameters
    ----------
    P : (n+1, 2) float array
        Joint positions [m].
    q, dq : (n,) float arrays
    orad : (m,) float array
        Radii [m].
    omask : (m, n) float array
        1 where obstacle ``j`` constrains link ``l``.
    eta : float
        FIRAS gain [J m^2]: ``U = eta/2 (1/d - 1/d0)^2``.
    d0 : float
        Range of the potential [m].
    k_post : float
        Posture stiffness [N m/rad].
    damp : float
        Joint damping [N m s/rad].
    tau0 : (n,) float array, out
        ``-dU/dq - k_post q - D q'`` [N m].
    """
    n = q.shape[0]
    m = opos.shape[0]
    for i in range(n):
        tau0[i] = -k_post * q[i] - damp * dq[i]
    gq = np.empty(n)
    go = np.empty(2)
    hqq = np.empty((n, n))
    hqo = np.empty((n, 2))
    for j in range(m):
        for link in range(n):
            if omask[j, link] == 0.0:
                continue
            d = segment_clearance(P, link, opos[j], orad[j], gq, go, hqq, hqo, False)
            if d >= d0:
                continue
            if d < MIN_CLEARANCE:
                d = MIN_CLEARANCE
            f = eta * (1.0 / d - 1.0 / d0) / (d * d)
            for i in range(n):
                tau0[i] += f * gq[i]


@njit(cache=True)
def null_space_torque_into(J, Jbar, tau0, out):
    """Dynamically consistent projection ``(I - J^T Jbar^T) tau0`` (n,), into ``out``.

    Parameters
    ----------
    J : (2, n) float array
        End-effector Jacobian [m/rad].
    Jbar : (n, 2) float array
        Its dynamically consistent generalized inverse.
    tau0 : (n,) float array
        The null-space torque to project [N m].
    out : (n,) float array
        Output, written in place.
    """
    n = tau0.shape[0]
    k = J.shape[0]
    f = np.empty(k)
    for r in range(k):
        acc = 0.0
        for i in range(n):
            acc += Jbar[i, r] * tau0[i]
        f[r] = acc
    for i in range(n):
        acc = tau0[i]
        for r in range(k):
            acc -= J[r, i] * f[r]
        out[i] = acc


@njit(cache=True)
def task_inertia_into(J, Minv, eps, lam, Lam, Jbar):
    """``Lam = (J M^-1 J^T)^-1`` (damped near singularities) and ``Jbar = M^-1 J^T Lam``.

    Parameters
    ----------
    J : (k, n) float array
    Minv : (n, n) float array
    eps, lam : float
        Damping threshold and maximum (:func:`avsc.control.controllers.linalg.damped_inverse_into`).
    Lam : (k, k) float array, out
    Jbar : (n, k) float array, out
    """
    k, n = J.shape
    MJt = np.empty((n, k))
    for i in range(n):
        for r in range(k):
            acc = 0.0
            for j in range(n):
                acc += Minv[i, j] * J[r, j]
            MJt[i, r] = acc
    A = np.empty((k, k))
    for r in range(k):
        for c in range(k):
            acc = 0.0
            for i in range(n):
                acc += J[r, i] * MJt[i, c]
            A[r, c] = acc
    damped_inverse_into(A, eps, lam, Lam)
    for i in range(n):
        for c in range(k):
            acc = 0.0
            for r in range(k):
                acc += MJt[i, r] * Lam[r, c]
            Jbar[i, c] = acc


@njit(cache=True)
@ARM
def osc_law(cp, est_dyn, est_aux, L, opos, orad, omask, ref_model, xs, xm, r, q, dq, u):
    """Operational-space control with null-space obstacle avoidance (module docstring).

    Parameters
    ----------
    cp : (8,) float array
        Packed parameters (module docstring).
    opos : (m, 2) float array
        Measured obstacle centres [m].
    orad, omask : float arrays
        Obstacle radii and link masks.
    xs, xm : (2n,) float arrays
        Measured extended state and reference-model state (only the end-effector
        coordinates 0, 1 and ``n``, ``n + 1`` are used).
    q, dq : (n,) float arrays
        Measured joint angles [rad] and rates [rad/s].
    """
    Kp = cp[0]
    Kv = cp[1]
    eps = cp[2]
    lam = cp[3]
    n = q.shape[0]
    P = np.empty((n + 1, 2))
    J = np.empty((2, n))
    link_points_into(L, q, P)
    jacobian_into(P, J)
    M = np.empty((n, n))
    Minv = np.empty((n, n))
    mass_matrix_into(est_dyn, q, M)
    spd_inverse_into(M, Minv)
    b = np.empty(n)
    zero = np.zeros(n)
    rnea(est_dyn, est_aux[0], q, dq, zero, b)
    for i in range(n):
        b[i] += est_aux[1 + i] * dq[i]
    Lam = np.empty((2, 2))
    Jbar = np.empty((n, 2))
    task_inertia_into(J, Minv, eps, lam, Lam, Jbar)
    v = np.empty(2)
    planar_task_acceleration_into(ref_model, Kp, Kv, xs, xm, r, P, dq, v)
    F = np.empty(2)
    for a in range(2):
        acc = Lam[a, 0] * v[0] + Lam[a, 1] * v[1]
        for i in range(n):
            acc += Jbar[i, a] * b[i]
        F[a] = acc
    tau0 = np.empty(n)
    avoidance_torque_into(P, q, dq, opos, orad, omask, cp[4], cp[5], cp[6], cp[7], tau0)
    null_space_torque_into(J, Jbar, tau0, u)
    for i in range(n):
        u[i] += J[0, i] * F[0] + J[1, i] * F[1]

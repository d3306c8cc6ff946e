"""Computed-torque control in the extended task space: the model-based ideal.

Inverse-dynamics control in the operational space (Siciliano, Sciavicco,
Villani & Oriolo, *Robotics: Modelling, Planning and Control*, Springer 2009,
Sec. 8.6, inverse dynamics control in the operational space), applied to the paper's extended task space
``X = [x; h]`` (eqs. 1-3) so that it regulates the same coordinates, towards
the same reference model (eq. 8), as the proposed law::

    a    = Xm'' + Kv (Xm' - X') + Kp (Xm - X),   Xm'' = a1 Xm + a2 Xm' + b r   (eq. 8)
    ddq* = Je^+ (a - c),                        c = Je' q' (+ (dh/dxo)' xo')
    u    = M^(q) ddq* + C^(q, q') q' + G^(q) + F^v q'

With an exact model and ``Je`` invertible the closed loop is linear:
``E'' + Kv E' + Kp E = 0`` for ``E = Xm - X`` (except for the obstacle's
acceleration, which is not measured and is taken as zero).  The torque equals
``Je^T u*`` with ``u* = Je^-T (M^ ddq* + ...)``; it is formed in joint space so
that ``Je^-T`` is never needed.

The model ``M^, C^, G^`` and the viscous friction ``F^v`` are the controller's
*own estimate* (``est_dyn``, ``est_aux``; ``[estimate]`` in the scenario): the
model-agnostic algorithms of :mod:`avsc.robot.rigid_body` with estimated
parameters, never the plant's.

Two numerical choices, both documented in the README:

* ``Je^+`` is the singularity-robust damped least-squares inverse
  ``Je^T (Je Je^T + lambda^2 I)^-1`` of :func:`avsc.control.controllers.linalg.damped_inverse_into`
  (``controller.dls_sigma``, ``controller.dls_damping``); ``Je`` has rank 1 at
  the paper's stretched start ``q0 = 0``, and no inverse of it is formed.
* the drift ``c`` is a central difference of the measured extended velocity
  ``X'(q, q', xo, xo')`` along the motion, ``(X'(q + d q', xo + d xo') -
  X'(q - d q', xo - d xo')) / 2d`` with ``d`` = :data:`DRIFT_STEP`; its error is
  ``O(d^2)`` (the h-rows would need third derivatives of Omega analytically).

Packed parameters: ``[ct_Kp, ct_Kv, dls_sigma, dls_damping]``.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..criterion import extended_state_into
from ..reference import task_acceleration
from ...robot.rigid_body import rnea
from .linalg import damped_inverse_into
from ..._glossary import ARM

DRIFT_STEP = 1e-5
"""Time step [s] of the central difference giving the drift ``Je' q'``."""


@njit(cache=True)
@ARM
def extended_drift_into(L, q, dq, opos, ovel, orad, omask, crit, delta, c):
    """``d X'/dt`` at zero joint and obstacle acceleration, by a central difference in time.

    Parameters
    ----------
    q, dq : (n,) float arrays
        Joint angles [rad] and rates [rad/s].
    opos, ovel : (m, 2) float arrays
        Obstacle centres [m] and velocities [m/s].
    orad, omask, crit : float arrays
        As in :func:`avsc.control.criterion.extended_state_into`.
    c : (n,) float array, out
        ``Je' q' + (dh/dxo)' xo'`` [m/s^2 for the x rows].
    """
    n = q.shape[0]
    m = opos.shape[0]
    qs = np.empty(n)
    os_ = np.empty((m, 2))
    X = np.empty(n)
    Xd_p = np.empty(n)
    Xd_m = np.empty(n)
    Jt = np.empty((n, n))
    cl = np.empty((m, n))
    for sgn in (1.0, -1.0):
        for i in range(n):
            qs[i] = q[i] + sgn * delta * dq[i]
        for j in range(m):
            os_[j, 0] = opos[j, 0] + sgn * delta * ovel[j, 0]
            os_[j, 1] = opos[j, 1] + sgn * delta * ovel[j, 1]
        out = Xd_p if sgn > 0.0 else Xd_m
        extended_state_into(L, qs, dq, os_, ovel, orad, omask, crit, X, out, Jt, cl)
    for i in range(n):
        c[i] = (Xd_p[i] - Xd_m[i]) / (2.0 * delta)


@njit(cache=True)
@ARM
def computed_torque_law(cp, est_dyn, est_aux, L, opos, ovel, orad, omask, crit, ref_model, xs, xm, r, Je, q, dq, u):
    """Computed torque in the extended task space (module docstring).

    Parameters
    ----------
    L, opos, ovel, orad, omask, crit : float arrays
        Kinematics, measured obstacle states and the criterion.
    xs, xm : (2n,) float arrays
        Measured extended state and reference-model state.
    Je : (n, n) float array
        Extended Jacobian at the measured state.
    q, dq : (n,) float arrays
        Measured joint angles [rad] and rates [rad/s].
    """
    Kp = cp[0]
    Kv = cp[1]
    eps = cp[2]
    lam = cp[3]
    n = q.shape[0]
    c = np.empty(n)
    extended_drift_into(L, q, dq, opos, ovel, orad, omask, crit, DRIFT_STEP, c)
    y = np.empty(n)
    for i in range(n):
        y[i] = task_acceleration(ref_model, Kp, Kv, xs, xm, r, i, c[i])
    A = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            acc = 0.0
            for k in range(n):
                acc += Je[i, k] * Je[j, k]
            A[i, j] = acc
    Ainv = np.empty((n, n))
    damped_inverse_into(A, eps, lam, Ainv)
    z = np.empty(n)
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += Ainv[i, j] * y[j]
        z[i] = acc
    ddq = np.empty(n)
    for k in range(n):
        acc = 0.0
        for i in range(n):
            acc += Je[i, k] * z[i]
        ddq[k] = acc
    rnea(est_dyn, est_aux[0], q, dq, ddq, u)
    for i in range(n):
        u[i] += est_aux[1 + i] * dq[i]

"""Operational-space control on a spatial arm: the model-based baseline, on its own estimated model.

The law (Khatib 1987) in the pose-task coordinates ``x = [p; r]`` of
:mod:`avsc.robot.spatial_step`, tracking the same reference model (eq. 8) as the paper's
law, as the planar baseline does (:mod:`avsc.control.controllers.osc`)::

    a*    = xm'' + Kv (xm' - x') + Kp (xm - x)            (6,), xm'' = a1 xm + a2 xm' + b r
    Lam   = (J M^-1 J^T)^-1,   Jbar = M^-1 J^T Lam
    tau   = J^T Lam (a* - Jdot dq) + b(q, dq) + (I - J^T Jbar^T) (-dOmega/dq - D dq)

``M`` and ``b`` (Coriolis and centrifugal terms, plus gravity when the plant has no
firmware compensation) come from the controller's *estimated* model, computed by the loop;
never from the plant.  The null-space torque descends the same criterion ``Omega`` (posture and
capsule-sphere barriers, :mod:`avsc.control.spatial_criterion`) the paper's law puts in ``h``.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from .._scratch import scratch
from .controllers.linalg import spd_inverse_ws
from .reference import task_acceleration
from .._glossary import ARM


class OscWork(NamedTuple):
    """Scratch of :func:`osc_pose_law_ws` for ``n`` joints (:func:`new_osc_work`).

    Attributes
    ----------
    Minv : (n, n) float array
        ``M^-1`` [1/(kg m^2)].
    JMi : (6, n) float array
        ``J M^-1``.
    A : (6, 6) float array
        ``J M^-1 J^T``.
    Lam : (6, 6) float array
        ``Lam = A^-1``, the task-space inertia.
    a : (6,) float array
        ``a* - Jdot dq``.
    F : (6,) float array
        ``Lam (a* - Jdot dq)``.
    t0 : (n,) float array
        The null-space torque before projection [N m].
    y, z : (6,) float arrays
        ``J M^-1 t0`` and ``Lam J M^-1 t0``.
    Lc, col : (n, n) and (n,) float arrays
        Cholesky scratch for ``M``.
    Lc6, col6 : (6, 6) and (6,) float arrays
        Cholesky scratch for ``A``.
    """

    Minv: np.ndarray
    JMi: np.ndarray
    A: np.ndarray
    Lam: np.ndarray
    a: np.ndarray
    F: np.ndarray
    t0: np.ndarray
    y: np.ndarray
    z: np.ndarray
    Lc: np.ndarray
    col: np.ndarray
    Lc6: np.ndarray
    col6: np.ndarray


@scratch
@ARM
def new_osc_work(n):
    """A zero-filled :class:`OscWork` for ``n`` joints.

    Returns
    -------
    OscWork
        The arrays of the shapes listed there.
    """
    return OscWork(np.zeros((n, n)), np.zeros((6, n)), np.zeros((6, 6)), np.zeros((6, 6)), np.zeros(6),
                   np.zeros(6), np.zeros(n), np.zeros(6), np.zeros(6), np.zeros((n, n)), np.zeros(n),
                   np.zeros((6, 6)), np.zeros(6))


@njit(cache=True)
@ARM
def osc_pose_law(gains, ref_model, J, Jdq, M, bias, grad, xs, xm, r, dq, u):
    """``u`` (n,) [N m] from the law above; allocates its scratch (:func:`osc_pose_law_ws` does not).

    Parameters
    ----------
    gains, ref_model, J, Jdq, M, bias, grad, xs, xm, r, dq : arrays
        As :func:`osc_pose_law_ws`.
    """
    osc_pose_law_ws(gains, ref_model, J, Jdq, M, bias, grad, xs, xm, r, dq, u, new_osc_work(dq.shape[0]))


@njit(cache=True)
@ARM
def osc_pose_law_ws(gains, ref_model, J, Jdq, M, bias, grad, xs, xm, r, dq, u, ws):
    """``u`` (n,) [N m] from the law above; allocates nothing.

    Parameters
    ----------
    gains : (3,) float array
        ``[Kp [1/s^2], Kv [1/s], D [N m s/rad]]``.
    J : (6, n) float array
        Pose-task Jacobian (rows: position [m/rad], orientation [rad/rad]).
    Jdq : (6,) float array
        ``Jdot dq``, the task acceleration at zero joint acceleration [m/s^2, rad/s^2].
    bias : (n,) float array
        Estimated bias torques ``b(q, dq)`` [N m] (Coriolis and centrifugal, plus gravity
        when the plant has no firmware compensation).
    grad : (n,) float array
        ``dOmega/dq`` of the null-space criterion.
    xs : (2n,) float array
        Measured extended state ``[X; Xdot]`` (the pose task in its first 6 entries of each half).
    xm : (2n,) float array
        Reference-model state ``[Xm; Xm']`` (eq. 8).
    r : (n,) float array
        Reference input of eq. (8).
    dq : (n,) float array
        Measured joint rates [rad/s].
    ws : OscWork
        Scratch (:func:`new_osc_work`).
    """
    n = dq.shape[0]
    Kp, Kv, D = gains[0], gains[1], gains[2]
    Minv, JMi, A, Lam, a, F, t0, y, z = ws.Minv, ws.JMi, ws.A, ws.Lam, ws.a, ws.F, ws.t0, ws.y, ws.z
    spd_inverse_ws(M, Minv, ws.Lc, ws.col)
    for i in range(6):
        for j in range(n):
            v = 0.0
            for k in range(n):
                v += J[i, k] * Minv[k, j]
            JMi[i, j] = v
    for i in range(6):                         # A = J M^-1 J^T, SPD where J has full rank
        for j in range(6):
            v = 0.0
            for k in range(n):
                v += JMi[i, k] * J[j, k]
            A[i, j] = v
    spd_inverse_ws(A, Lam, ws.Lc6, ws.col6)
    for i in range(6):
        a[i] = task_acceleration(ref_model, Kp, Kv, xs, xm, r, i, Jdq[i])
    for i in range(6):
        F[i] = 0.0
        for j in range(6):
            F[i] += Lam[i, j] * a[j]
    # null space: t0 - J^T Jbar^T t0 with Jbar^T t0 = Lam J M^-1 t0
    for i in range(n):
        t0[i] = -grad[i] - D * dq[i]
    for i in range(6):
        y[i] = 0.0
        for k in range(n):
            y[i] += JMi[i, k] * t0[k]
    for i in range(6):
        z[i] = 0.0
        for j in range(6):
            z[i] += Lam[i, j] * y[j]
    for i in range(n):
        v = bias[i] + t0[i]
        for a6 in range(6):
            v += J[a6, i] * (F[a6] - z[a6])
        u[i] = v

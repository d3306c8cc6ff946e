"""Computed torque on a spatial arm: the model-based ideal, on the controller's own estimated model.

The planar baseline (:mod:`avsc.control.controllers.computed_torque`) lifted to the pose task:
inverse dynamics in the paper's extended task space ``X = [x; h]`` (eqs. 1-3), with
``x = [p; r]`` the end-effector position and rotation vector of
:mod:`avsc.robot.spatial_step` and ``h = N^T dOmega/dq`` the null-space coordinate of the
criterion (posture and capsule-sphere barriers, :mod:`avsc.control.spatial_criterion`), towards
the same reference model (eq. 8) as the paper's law::

    a    = Xm'' + Kv (Xm' - X') + Kp (Xm - X),   Xm'' = a1 Xm + a2 Xm' + b r   (eq. 8)
    ddq* = Je^+ (a - c),                        c = Je' q' (+ (dh/dxo)' xo')
    u    = M^(q) ddq* + b^(q, q') - f^(q, q')

With an exact model and ``Je`` invertible the closed loop is ``E'' + Kv E' + Kp E = 0`` for
``E = Xm - X`` on every row, the pose and ``h`` alike (the obstacle's acceleration is not
measured and is taken as zero, as in the planar law).

How the redundancy is resolved.  No pseudo-inverse of the 6 x 7 pose Jacobian ``J`` is used:
as in the planar baseline and in the paper's law, the seventh row ``dh/dq`` of the square
extended Jacobian ``Je = [J; dh/dq]`` (7 x 7) fixes the self-motion, so the null-space motion
is the one that drives the criterion's ``h`` along its reference model.  ``Je^+`` is the
singularity-robust damped inverse of the planar baseline
(:func:`avsc.control.controllers.linalg.damped_inverse_into`; ``controller.dls_sigma``,
``controller.dls_damping``) applied to ``Je`` with its rows scaled to unit length (and the
task error scaled alike): ``B = D Je``, ``ddq* = B^T (B B^T + lambda^2 I)^-1 D (a - c)``.
This equals ``Je^-1 (a - c)`` wherever the smallest singular value of ``B`` is above
``dls_sigma``.  The scaling is what the spatial arm needs and the planar arm did not: ``h`` is
in J m^3/rad, and on the Panda its row ``dh/dq`` is about 2e-3 long against 0.1-1.8 for the
pose rows, so the unscaled ``Je`` has a smallest singular value near 7e-4 everywhere and the
damped inverse would ignore the ``h`` row (the self-motion then drifts into a joint limit) and
damp the pose rows too.  Scaling rows does not change ``Je^-1 (a - c)``, only where damping starts.

The drift ``c``.  Its pose rows are exact, ``Jdot dq`` from the kinematics (as OSC uses it,
:mod:`avsc.control.spatial_osc`).  Its ``h`` row, ``d/dt (dh/dq q' + dh/dxo xo')`` at zero
joint and obstacle acceleration, would need third derivatives of ``Omega``; it is the central
difference in time of the measured ``h'`` along the motion, ``(h'(q + d q', xo + d xo') -
h'(q - d q', xo - d xo')) / 2d`` with ``d`` = :data:`DRIFT_STEP`, as the planar baseline does
(error ``O(d^2)``).

``M^``, ``b^`` (Coriolis and centrifugal terms, plus gravity when the plant has no
firmware compensation) and the passive joint torque ``f^`` (the file's joint damping, which the
planar baseline's estimated friction ``F^v q'`` stands for) are the controller's *estimated* model (``[estimate]``: a MuJoCo model
compiled from the arm's file on its own, without the payload, masses times
``estimate.mass_scale``), computed by the loop; never the plant's.  The gains are the planar
baseline's ``controller.ct_Kp`` and ``controller.ct_Kv``, the same on every row.

Packed parameters: ``[ct_Kp, ct_Kv, dls_sigma, dls_damping]``.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..robot.spatial_step import pose_kinematics_into
from .controllers.linalg import damped_inverse_ws
from .reference import task_acceleration
from .spatial_criterion import criterion_into
from .._glossary import ARM

DRIFT_STEP = 1e-5
"""Time step [s] of the central difference giving the ``h`` row of the drift."""


@njit(cache=True)
@ARM
def h_rate(cw, dq, ovel, c=0):
    """``h_c' = dh_c/dq q' + dh_c/dxo xo'`` from a filled criterion work.

    Parameters
    ----------
    cw : CriterionWork
        Filled by :func:`avsc.control.spatial_criterion.criterion_into` (``dh0``, ``dh0_dxo``).
    ovel : (m, 3) float array
        Sphere velocities [m/s].
    c : int, default 0
        Which extended coordinate (column of ``N``).

    Returns
    -------
    float
        The rate of the extended coordinate ``h_c`` [unit of h / s].
    """
    v = 0.0
    for j in range(dq.shape[0]):
        v += cw.dh0[c, j] * dq[j]
    for jo in range(ovel.shape[0]):
        for a in range(3):
            v += cw.dh0_dxo[c, jo, a] * ovel[jo, a]
    return v


@njit(cache=True)
@ARM
def extended_drift_into(kin, R_ref, q, dq, opos, ovel, orad, omask, crit, q_c, q_w, delta, sw, cw, qs, os_, c):
    """The drift ``c = Je' q' + (dh/dxo)' xo'`` (n,) at zero joint and obstacle acceleration.

    ``sw`` and ``cw`` hold the kinematics and the criterion at the measured ``(q, dq)`` on entry
    (``sw.Jd`` gives the pose rows) and again on return; in between they are the scratch of the
    two displaced evaluations of the ``h`` row (their values on return are recomputed, not saved,
    and are bit-identical to those on entry).

    Parameters
    ----------
    R_ref : (3, 3) float array
        The reference orientation of the pose task.
    q, dq : (n,) float arrays
        Measured joint angles [rad] and rates [rad/s].
    opos, ovel : (m, 3) float arrays
        Sphere centres [m] and velocities [m/s].
    orad, omask, crit, q_c, q_w : float arrays
        As in :func:`avsc.control.spatial_criterion.criterion_into`.
    sw : SpatialWork
        Kinematics at ``(q, dq)`` (:func:`avsc.robot.spatial_step.pose_kinematics_into`).
    cw : CriterionWork
        Criterion at ``(q, opos)``.
    qs : (n,) float array
        Scratch.
    os_ : (m, 3) float array
        Scratch.
    c : (n,) float array, out
        Rows ``0..m-1``: ``Jdot q'`` [m/s^2, rad/s^2]; rows ``m..n-1``: the drift of each ``h``
        [unit of h / s^2].
    """
    n = q.shape[0]
    m = opos.shape[0]
    mt = n - sw.N.shape[1]                     # task rows: 6 (pose) or 3 (position)
    for a in range(mt):
        v = 0.0
        for j in range(n):
            v += sw.Jd[a, j] * dq[j]
        c[a] = v
    for a in range(mt, n):
        c[a] = 0.0
    for sgn in (1.0, -1.0):
        for i in range(n):
            qs[i] = q[i] + sgn * delta * dq[i]
        for jo in range(m):
            for a in range(3):
                os_[jo, a] = opos[jo, a] + sgn * delta * ovel[jo, a]
        pose_kinematics_into(kin, qs, dq, R_ref, sw)
        criterion_into(kin, sw, qs, os_, orad, omask, crit, q_c, q_w, cw)
        for a in range(mt, n):
            c[a] += sgn * h_rate(cw, dq, ovel, a - mt)
    for a in range(mt, n):
        c[a] = c[a] / (2.0 * delta)
    pose_kinematics_into(kin, q, dq, R_ref, sw)
    criterion_into(kin, sw, q, opos, orad, omask, crit, q_c, q_w, cw)


@njit(cache=True)
@ARM
def spatial_ct_law_ws(cp, ref_model, Je, c, M, bias, xs, xm, r, u, B, y, A, Ainv, z, ddq, w, V, S):
    """Computed torque on the pose task and ``h`` (module docstring); ``u`` (n,) [N m]; allocates nothing.

    Parameters
    ----------
    Je : (n, n) float array
        Extended Jacobian ``[J; dh/dq]`` at the measured state.
    c : (n,) float array
        The drift (:func:`extended_drift_into`).
    bias : (n,) float array
        Estimated ``b^ - f^`` [N m]: bias torques (Coriolis and centrifugal, plus gravity when
        the plant has no firmware compensation) minus the passive joint torques.
    xs : (2n,) float array
        Measured extended state ``[X; X']``.
    xm : (2n,) float array
        Reference-model state ``[Xm; Xm']`` (eq. 8).
    r : (n,) float array
        Reference input of eq. (8).
    B, A, Ainv, V, S : (n, n) float arrays
        Scratch: ``D Je``, ``B B^T``, its damped inverse, eigenvectors and a copy.
    y, z, ddq, w : (n,) float arrays
        Scratch: ``D (a - c)``, ``(B B^T + lambda^2 I)^-1 D (a - c)``, ``ddq*`` [rad/s^2] and the
        eigenvalues.
    """
    n = Je.shape[0]
    Kp, Kv = cp[0], cp[1]
    # B: Je with unit rows, and the task error y scaled alike
    for i in range(n):
        nrm = 0.0
        for k in range(n):
            nrm += Je[i, k] * Je[i, k]
        wi = 1.0 / np.sqrt(nrm) if nrm > 0.0 else 1.0
        for k in range(n):
            B[i, k] = wi * Je[i, k]
        y[i] = wi * task_acceleration(ref_model, Kp, Kv, xs, xm, r, i, c[i])
    for i in range(n):
        for j in range(n):
            v = 0.0
            for k in range(n):
                v += B[i, k] * B[j, k]
            A[i, j] = v
    damped_inverse_ws(A, cp[2], cp[3], Ainv, w, V, S)
    for i in range(n):
        v = 0.0
        for j in range(n):
            v += Ainv[i, j] * y[j]
        z[i] = v
    for k in range(n):
        v = 0.0
        for i in range(n):
            v += B[i, k] * z[i]
        ddq[k] = v
    for i in range(n):
        v = bias[i]
        for j in range(n):
            v += M[i, j] * ddq[j]
        u[i] = v


@njit(cache=True)
@ARM
def spatial_ct_law(cp, ref_model, Je, c, M, bias, xs, xm, r, u):
    """:func:`spatial_ct_law_ws` with its scratch allocated; ``u`` (n,) [N m].

    Parameters
    ----------
    cp, ref_model, Je, c, M, bias, xs, xm, r : float arrays
        As in :func:`spatial_ct_law_ws`.
    """
    n = Je.shape[0]
    e = np.empty
    spatial_ct_law_ws(cp, ref_model, Je, c, M, bias, xs, xm, r, u, e((n, n)), e(n), e((n, n)), e((n, n)), e(n),
                      e(n), e(n), e((n, n)), e((n, n)))

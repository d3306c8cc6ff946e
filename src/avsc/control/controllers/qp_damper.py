"""The reactive QP baseline on a planar arm: velocity dampers on the links, computed torque on an estimated model.

The QP (:mod:`avsc.control.qp_damper`, shared with spatial arms) picks the joint acceleration
``x`` that tracks the end-effector rows of the reference model (eq. 8) under velocity dampers on
the constrained obstacle-link clearances (``obstacles.links``) and bounds on the joint rates
and accelerations; the torque is computed torque on the controller's *estimated* model
(``est_dyn``, ``est_aux``, from ``[estimate]``; never the plant's)::

    u = M^(q) x + C^(q, q') q' + G^(q) + F^v q'

Packed parameters: :func:`avsc.control.qp_damper.pack_qp`.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ...robot.kinematics import jacobian_into, link_points_into, segment_clearance
from ...robot.rigid_body import rnea
from ..qp_damper import damper_qp_ws, damper_row, new_damper_work
from ..reference import planar_task_acceleration_into
from ..._glossary import ARM


@njit(cache=True)
@ARM
def qp_damper_law(cp, est_dyn, est_aux, L, opos, ovel, orad, omask, ref_model, xs, xm, r, q, dq, u):
    """Joint torques ``u`` (n,) [N m] of the QP baseline (module docstring).

    Parameters
    ----------
    cp : (11 + n,) float array
        Packed parameters (:func:`avsc.control.qp_damper.pack_qp`).
    L : (n,) float array
        Link lengths [m].
    opos, ovel : (m, 2) float arrays
        Measured obstacle centres [m] and velocities [m/s].
    orad, omask : float arrays
        Obstacle radii [m] (m,) and link masks (m, n).
    xs, xm : (2n,) float arrays
        Measured extended state and reference-model state (the end-effector coordinates 0, 1
        and ``n``, ``n + 1`` are used).
    r : (n,) float array
        Reference input.
    q, dq : (n,) float arrays
        Measured joint state [rad, rad/s].
    u : (n,) float array, out
        Joint torques [N m].
    """
    Kp, Kv = cp[0], cp[1]
    n = q.shape[0]
    m = opos.shape[0]
    P = np.empty((n + 1, 2))
    J = np.empty((2, n))
    link_points_into(L, q, P)
    jacobian_into(P, J)
    ws = new_damper_work(n, m * n)
    planar_task_acceleration_into(ref_model, Kp, Kv, xs, xm, r, P, dq, ws.a)
    go = np.empty(2)
    hqq = np.empty((n, n))
    hqo = np.empty((n, 2))
    nd = 0
    for j in range(m):
        for link in range(n):
            if omask[j, link] == 0.0:
                continue
            d = segment_clearance(P, link, opos[j], orad[j], ws.gq, go, hqq, hqo, False)
            nd = damper_row(cp, d, ws.gq, go[0] * ovel[j, 0] + go[1] * ovel[j, 1], dq, nd, ws.A, ws.b)
    damper_qp_ws(cp, J, 2, q, dq, nd, ws)
    rnea(est_dyn, est_aux[0], q, dq, ws.x, u)
    for i in range(n):
        u[i] += est_aux[1 + i] * dq[i]

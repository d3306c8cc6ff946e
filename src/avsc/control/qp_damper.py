"""The reactive QP baseline with velocity dampers, written once for planar and spatial arms.

Each control period, a joint-acceleration QP (the acceleration-level form of the velocity-damper
scheme of Faverjon & Tournassoud, "A local based approach for path planning of manipulators with
a high number of degrees of freedom", ICRA 1987; in modern terms a control-barrier-function
safety filter on the clearances) chooses ``x = q''`` [rad/s^2]::

    minimise    1/2 |J x - a|^2 + 1/2 w |x + K (q - q_p) + D q'|^2
                a = xm'' + Kv (xm' - x') + Kp (xm - x) - J' q'        (task rows of eq. 8)
    subject to  d'(t + h) = grad_q d . (q' + h x) + grad_xo d . xo' >= -xi (d - d_s) / (d_i - d_s)
                            for every constrained obstacle-link pair with d < d_i
                |q' + h x| <= qd_max,    |x| <= qdd_max

``d`` is a link's clearance from an obstacle [m], ``xo'`` the obstacle's measured velocity (a
moving obstacle is accounted for), ``h`` the look-ahead [s] over which the joint rates the
acceleration gives are held to the dampers and the rate bounds, ``w`` a small weight that keeps
the Hessian positive definite and, through the redundancy the task leaves, holds the posture
``q_p`` (stiffness ``K`` [1/s^2], damping ``D`` [1/s]).  ``q_p`` is by default the working
posture of the paper's criterion on a planar arm (the one its law settles in without obstacles,
:func:`avsc.control.hscale.reference_configuration`) and ``robot.q0`` on a spatial arm, so that
the baseline meets the obstacles where the law meets them.  The QP is solved by the
compiled dual active-set method of :mod:`avsc.control.qp_solver`.  If the constraints have no
common point (an obstacle faster than the bounds allow, or a link already inside), the rate
bounds are dropped, then the dampers; the acceleration bounds alone always have one, so the
torque stays bounded whatever the error.

The caller turns ``x`` into torques with its own *estimated* model (computed torque,
``u = M^(q) x + b^(q, q')``): :mod:`avsc.control.controllers.qp_damper` on a planar arm,
:func:`avsc.control.spatial_step.spatial_control_step` on a spatial one.

Packed parameters (:func:`pack_qp`, 11 + n): ``[qp_Kp [1/s^2], qp_Kv [1/s], qp_xi [m/s],
qp_d_influence [m], qp_d_safe [m], qp_max_rate [rad/s], qp_max_accel [rad/s^2], qp_horizon [s],
qp_weight, qp_null_damping [1/s], qp_posture [1/s^2], qp_posture_target (n) [rad]]``.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from .._scratch import scratch
from .qp_solver import QP_OK, QpWork, new_qp_work, solve_qp_ws

N_QP_PARAMS = 11
"""Length of the packed parameters before the posture target (n more)."""


def pack_qp(c, target) -> np.ndarray:
    """The packed parameters (module docstring) from the ``[controller]`` table.

    Parameters
    ----------
    c : avsc.scenario.Controller
        The validated ``[controller]`` table.
    target : (n,) array_like
        The posture held [rad] (:func:`posture_target`).

    Returns
    -------
    (11 + n,) float array
    """
    return np.array([c.qp_Kp, c.qp_Kv, c.qp_xi, c.qp_d_influence, c.qp_d_safe, c.qp_max_rate, c.qp_max_accel,
                     c.qp_horizon, c.qp_weight, c.qp_null_damping, c.qp_posture, *target], float)


def posture_target(sc) -> np.ndarray:
    """The posture the baseline holds [rad] (n,): ``controller.qp_posture_target``, or its default.

    The default is, on a planar arm, the working posture of the paper's criterion
    (:func:`avsc.control.hscale.reference_configuration`: the end effector on the path's
    centre, ``h = 0``; kinematics only), and ``robot.q0`` on a spatial arm.

    Parameters
    ----------
    sc : avsc.scenario.Scenario
        A validated scenario.
    """
    if sc.controller.qp_posture_target:
        return np.asarray(sc.controller.qp_posture_target, float)
    if sc.robot.spatial:
        return np.asarray(sc.robot.q0, float)
    from .hscale import reference_configuration

    try:
        return reference_configuration(np.asarray(sc.robot.link_lengths, float), sc.reference.center[:2],
                                       sc.criterion.k_q or 1.0)
    except ValueError:  # no posture puts the end effector there (the path's centre out of reach)
        return np.zeros(sc.robot.n)


class DamperWork(NamedTuple):
    """Scratch of :func:`damper_qp_ws` for ``n`` joints and up to ``nd`` damper rows (:func:`new_damper_work`).

    Attributes
    ----------
    H : (n, n) float array
        Hessian.
    g : (n,) float array
        Linear term.
    A : (4 n + nd, n) float array
        Constraint normals: the acceleration bounds (rows ``< 2 n``), the dampers (filled by
        :func:`damper_row`), then the rate bounds.
    b : (nd + 4 n,) float array
        Their lower bounds.
    a : (6,) float array
        The desired task acceleration (filled by the caller).
    x : (n,) float array
        The joint acceleration chosen [rad/s^2].
    gq : (n,) float array
        Scratch for one clearance gradient [m/rad].
    qp : QpWork
        The solver's scratch.
    """

    H: np.ndarray
    g: np.ndarray
    A: np.ndarray
    b: np.ndarray
    a: np.ndarray
    x: np.ndarray
    gq: np.ndarray
    qp: QpWork


@scratch
def new_damper_work(n, nd):
    """A zero-filled :class:`DamperWork` for ``n`` joints and up to ``nd`` damper rows.

    Parameters
    ----------
    n : int
        Number of joints.
    nd : int
        Most obstacle-link pairs.

    Returns
    -------
    DamperWork
    """
    rows = nd + 4 * n
    return DamperWork(np.zeros((n, n)), np.zeros(n), np.zeros((rows, n)), np.zeros(rows), np.zeros(6), np.zeros(n),
                      np.zeros(n), new_qp_work(n))


@njit(cache=True, _nrt=False)
def damper_row(cp, d, gq, rate_o, dq, row, A, b):
    """Write the velocity damper of one pair as damper ``row`` (row ``2 n + row`` of ``A, b``); returns the next one.

    Nothing is written (and ``row`` is returned) when ``d >= d_i``.

    Parameters
    ----------
    cp : (11 + n,) float array
        Packed parameters.
    d : float
        Clearance [m].
    gq : (n,) float array
        ``dd/dq`` [m/rad].
    rate_o : float
        ``dd/dxo . xo'`` [m/s], the clearance rate the obstacle's motion causes.
    dq : (n,) float array
        Measured joint rates [rad/s].
    row : int
        Dampers written so far.
    A, b : float arrays, out
        Constraint rows.
    """
    xi, di, ds, h = cp[2], cp[3], cp[4], cp[7]
    if d >= di:
        return row
    n = dq.shape[0]
    rhs = -xi * (d - ds) / (di - ds) - rate_o
    for i in range(n):
        A[2 * n + row, i] = h * gq[i]
        rhs -= gq[i] * dq[i]
    b[2 * n + row] = rhs
    return row + 1


@njit(cache=True, _nrt=False)
def damper_qp_ws(cp, J, mt, q, dq, nd, ws):
    """Solve the QP of the module docstring for ``ws.x``; the caller has filled ``ws.a[:mt]`` and ``nd`` damper rows.

    Parameters
    ----------
    cp : (11 + n,) float array
        Packed parameters.
    J : (>= mt, n) float array
        Task Jacobian (its first ``mt`` rows are used).
    mt : int
        Task rows.
    q, dq : (n,) float arrays
        Measured joint angles [rad] and rates [rad/s].
    nd : int
        Damper rows written by :func:`damper_row`.
    ws : DamperWork
        Scratch; ``ws.x`` receives the joint acceleration [rad/s^2].

    Returns
    -------
    int
        How many groups of constraints were kept: 3 (all), 2 (the rate bounds dropped),
        1 (the acceleration bounds only).
    """
    n = dq.shape[0]
    H, g, A, b, a, x = ws.H, ws.g, ws.A, ws.b, ws.a, ws.x
    vmax, amax, h, w, Dn, Kn = cp[5], cp[6], cp[7], cp[8], cp[9], cp[10]
    for i in range(n):
        for j in range(n):
            s = w if i == j else 0.0
            for r in range(mt):
                s += J[r, i] * J[r, j]
            H[i, j] = s
        s = w * (Dn * dq[i] + Kn * (q[i] - cp[N_QP_PARAMS + i]))
        for r in range(mt):
            s -= J[r, i] * a[r]
        g[i] = s
    r0 = 2 * n + nd
    for i in range(n):
        for j in range(n):
            A[i, j] = 0.0
            A[n + i, j] = 0.0
            A[r0 + i, j] = 0.0
            A[r0 + n + i, j] = 0.0
        A[i, i] = -1.0                         # x <= amax
        b[i] = -amax
        A[n + i, i] = 1.0                      # x >= -amax
        b[n + i] = -amax
        A[r0 + i, i] = -h                      # q' + h x <= vmax
        b[r0 + i] = dq[i] - vmax
        A[r0 + n + i, i] = h                   # q' + h x >= -vmax
        b[r0 + n + i] = -vmax - dq[i]
    max_iter = 10 * (nd + 4 * n) + 20
    status, _ = solve_qp_ws(H, g, A, b, r0 + 2 * n, x, ws.qp, max_iter)
    if status == QP_OK:
        return 3
    status, _ = solve_qp_ws(H, g, A, b, r0, x, ws.qp, max_iter)
    if status == QP_OK:
        return 2
    solve_qp_ws(H, g, A, b, 2 * n, x, ws.qp, max_iter)   # a box: always feasible
    return 1

"""Desired paths and the reference model (eqs. 7-8 and Section 4), for every arm.

Desired path
------------
Packed in a row of 10 floats ``[kind, cx, cy, cz, ax, ay, az, f, phase, dim]``
(:func:`pack_path`), ``dim`` the number of position coordinates of the task: 2 on a planar
arm (``cz = az = 0``), 3 on a spatial one, whose ``z`` follows the formula of ``x``:

* ``eight`` (code 0), the paper's eight-shaped path (Fig. 4)::

      x_d = cx + ax sin(4 pi f t + phase),  y_d = cy + ay cos(2 pi f t + phase)
      z_d = cz + az sin(4 pi f t + phase)

  with ``cx = 1, cy = 0, ax = ay = 0.1 m, f = fo = 0.5 Hz`` in the paper.
* ``circle`` (code 1)::

      x_d = cx + ax cos(2 pi f t + phase),  y_d = cy + ay sin(2 pi f t + phase)
      z_d = cz + az cos(2 pi f t + phase)

The other extended coordinates are zero: a spatial arm's orientation error (``r_d = 0``,
the orientation held at the start one) and the null-space coordinates
(``h_d = hdot_d = hddot_d = 0``, eq. 50).

Reference model
---------------
``Xm'' = a1 Xm + a2 Xm' + b r`` (eq. 8 with ``Am1 = a1 I, Am2 = a2 I, Bm1 = b I``).
The paper prints ``Am1 = Am2 = Bm1 = I``; the reading notes show the right
values are ``a1 = a2 = -1, b = 1`` (the printed ``r`` equals
``Xd + Xd' + Xd''``, and with ``+I`` the model is unstable).  The input is
chosen so that ``Xm = Xd`` solves the model::

    r = (Xd'' - a1 Xd - a2 Xd') / b

which is the paper's ``r = Xd + Xd' + Xd''`` for the default values.

Task acceleration
-----------------
The model-based baselines (operational-space control, computed torque, the QP) all track the
reference model the same way, row by row of the task: they ask for a joint acceleration
``q''`` with ``J q'' = a - c``, the desired task acceleration ``a`` less the drift
``c = J' q'`` (how the task accelerates at zero joint acceleration)::

    a_i = Xm_i'' + Kv (Xm_i' - X_i') + Kp (Xm_i - X_i),    Xm_i'' from eq. (8)

:func:`task_acceleration` gives ``a_i - c_i`` for one row, :func:`planar_task_acceleration_into`
for the two end-effector rows of a planar arm.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from .._scratch import scratch
from .._glossary import ARM
from ..robot.kinematics import jacobian_dq_into

PATHS = {"eight": 0, "circle": 1}
PATH_ROW = 10
"""Floats per packed desired path (module docstring)."""


def pack_path(ref) -> np.ndarray:
    """The row (10,) of a validated :class:`avsc.scenario.Reference`, planar (2-entry) or spatial (3-entry).

    Parameters
    ----------
    ref : avsc.scenario.Reference
        A validated reference: ``path`` (``eight`` or ``circle``), ``center`` [m] and
        ``amplitude`` [m] of 2 entries (planar arms) or 3, ``frequency`` [Hz], ``phase`` [rad].

    Returns
    -------
    (10,) float array
        ``[kind, cx, cy, cz, ax, ay, az, f, phase, dim]`` (module docstring).
    """
    dim = len(ref.center)
    c = [*ref.center, 0.0][:3]
    a = [*ref.amplitude, 0.0][:3]
    return np.array([PATHS[ref.path], *c, *a, ref.frequency, ref.phase, dim], float)


@njit(cache=True, inline="always")
def desired_into(path, t, Xd, dXd, ddXd):
    """Desired extended position, velocity and acceleration at ``t`` [s]; allocates nothing.

    Parameters
    ----------
    path : (10,) float array
        Packed path (:func:`pack_path`).
    t : float
    Xd, dXd, ddXd : (n,) float arrays, out
        ``Xd`` [m, rad], ``Xd'`` and ``Xd''``: the position in entries ``0..dim-1``, the
        other extended coordinates zero.
    """
    for i in range(Xd.shape[0]):
        Xd[i] = 0.0
        dXd[i] = 0.0
        ddXd[i] = 0.0
    dim = int(path[9])
    w = 2.0 * np.pi * path[7]
    ph = path[8]
    if int(path[0]) == 0:
        a = 2.0 * w * t + ph
        b = w * t + ph
        for i in (0, 2):
            if i < dim:
                Xd[i] = path[1 + i] + path[4 + i] * np.sin(a)
                dXd[i] = path[4 + i] * 2.0 * w * np.cos(a)
                ddXd[i] = -path[4 + i] * 4.0 * w * w * np.sin(a)
        Xd[1] = path[2] + path[5] * np.cos(b)
        dXd[1] = -path[5] * w * np.sin(b)
        ddXd[1] = -path[5] * w * w * np.cos(b)
    else:
        a = w * t + ph
        for i in (0, 2):
            if i < dim:
                Xd[i] = path[1 + i] + path[4 + i] * np.cos(a)
                dXd[i] = -path[4 + i] * w * np.sin(a)
                ddXd[i] = -path[4 + i] * w * w * np.cos(a)
        Xd[1] = path[2] + path[5] * np.sin(a)
        dXd[1] = path[5] * w * np.cos(a)
        ddXd[1] = -path[5] * w * w * np.sin(a)


@njit(cache=True)
@ARM
def reference_input_into(path, model, t, r):
    """Reference-model input ``r(t) = (Xd'' - a1 Xd - a2 Xd') / b`` (n,), into ``r``.

    ``model = [a1, a2, b]``.

    Parameters
    ----------
    r : (n,) float array
        Output, written in place.
    """
    n = r.shape[0]
    reference_input_ws(path, model, t, r, np.empty(n), np.empty(n), np.empty(n))


@njit(cache=True, inline="always")
@ARM
def reference_input_ws(path, model, t, r, Xd, dXd, ddXd):
    """:func:`reference_input_into` that also returns ``Xd, Xd', Xd''`` (n,) at ``t`` in the given arrays.

    Parameters
    ----------
    r : (n,) float array
        Output: r(t).
    Xd : (n,) float array
        Output: Xd(t).
    dXd : (n,) float array
        Output: Xd'(t).
    ddXd : (n,) float array
        Output: Xd''(t).
    """
    desired_into(path, t, Xd, dXd, ddXd)
    for i in range(r.shape[0]):
        r[i] = (ddXd[i] - model[0] * Xd[i] - model[1] * dXd[i]) / model[2]


@njit(cache=True, _nrt=False)
def _model_rhs(model, xm, r, out):
    n = r.shape[0]
    for i in range(n):
        out[i] = xm[n + i]
        out[n + i] = model[0] * xm[i] + model[1] * xm[n + i] + model[2] * r[i]


@njit(cache=True, inline="always", _nrt=False)
@ARM
def model_rk4_into(model, dt, xm, r0, rh, r1, k1, k2, k3, k4, tmp):
    """Advance ``xm = [Xm; Xm']`` (2n,) in place by one RK4 step of the reference model (eq. 8).

    The planar and the spatial reference steps both end here, given the input at the
    start, the middle and the end of the step.

    Parameters
    ----------
    dt : float
        Step [s].
    xm : (2n,) float array
        Reference-model state, advanced in place.
    r0, rh, r1 : (n,) float arrays
        The reference input ``r`` at ``t``, ``t + dt/2`` and ``t + dt``.
    k1, k2, k3, k4, tmp : (2n,) float arrays
        Scratch: the stage slopes and the stage state.
    """
    n2 = xm.shape[0]
    _model_rhs(model, xm, r0, k1)
    for i in range(n2):
        tmp[i] = xm[i] + 0.5 * dt * k1[i]
    _model_rhs(model, tmp, rh, k2)
    for i in range(n2):
        tmp[i] = xm[i] + 0.5 * dt * k2[i]
    _model_rhs(model, tmp, rh, k3)
    for i in range(n2):
        tmp[i] = xm[i] + dt * k3[i]
    _model_rhs(model, tmp, r1, k4)
    for i in range(n2):
        xm[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


_TASK = ARM.but("""
a : (>= 2,) float array, out
    ``a[:2]``: the end-effector rows' desired acceleration less their drift [m/s^2].
Kp : float
    Position gain [1/s^2].
Kv : float
    Velocity gain [1/s].
""")


@njit(cache=True, _nrt=False)
@_TASK
def task_acceleration(model, Kp, Kv, xs, xm, r, i, c):
    """``a_i - c`` of task row ``i`` (module docstring), in the row's unit per s^2.

    Parameters
    ----------
    i : int
        The row, ``0 <= i < n``.
    c : float
        The row's drift ``(J' q')_i`` (its acceleration at zero joint acceleration).
    """
    n = r.shape[0]
    acc_m = model[0] * xm[i] + model[1] * xm[n + i] + model[2] * r[i]  # eq. (8)
    return acc_m + Kv * (xm[n + i] - xs[n + i]) + Kp * (xm[i] - xs[i]) - c


@njit(cache=True)
@_TASK
def planar_task_acceleration_into(model, Kp, Kv, xs, xm, r, P, dq, a):
    """:func:`task_acceleration` of a planar arm's end-effector rows 0 and 1, their drift from ``P``.

    The drift is ``(J' q')_c = sum_ij d^2 x_c / dq_i dq_j q'_i q'_j``, the second derivatives
    from :func:`avsc.robot.kinematics.jacobian_dq_into`; ``xs`` and ``xm`` are read at the
    end-effector coordinates 0, 1 and ``n``, ``n + 1``.
    """
    n = dq.shape[0]
    dJ = np.empty((n, 2, n))
    jacobian_dq_into(P, dJ)
    for c in range(2):
        jdq = 0.0
        for i in range(n):
            for j in range(n):
                jdq += dJ[i, c, j] * dq[i] * dq[j]
        a[c] = task_acceleration(model, Kp, Kv, xs, xm, r, c, jdq)


class ReferenceWork(NamedTuple):
    """Scratch arrays of :func:`reference_step_ws` (see :func:`reference_workspace`).

    Attributes
    ----------
    rh : ndarray
        (n,) r(t + dt/2).
    r1 : ndarray
        (n,) r(t + dt).
    Xd : ndarray
        (n,) scratch for desired_into.
    dXd : ndarray
        (n,) scratch for Xd'.
    ddXd : ndarray
        (n,) scratch for Xd''.
    k1 : ndarray
        (2n,) RK4 stages.
    k2 : ndarray
        (2n,) RK4 stage.
    k3 : ndarray
        (2n,) RK4 stage.
    k4 : ndarray
        (2n,) RK4 stage.
    tmp : ndarray
        (2n,) RK4 stage state.
    """

    rh: np.ndarray  # (n,) r(t + dt/2)
    r1: np.ndarray  # (n,) r(t + dt)
    Xd: np.ndarray  # (n,) scratch for desired_into
    dXd: np.ndarray
    ddXd: np.ndarray
    k1: np.ndarray  # (2n,) RK4 stages
    k2: np.ndarray
    k3: np.ndarray
    k4: np.ndarray
    tmp: np.ndarray  # (2n,)


@scratch
def reference_workspace(n):
    """Allocate the scratch arrays of :func:`reference_step_ws` for ``n`` extended coordinates.

    Parameters
    ----------
    n : int
        Number of extended coordinates (joints).
    """
    return ReferenceWork(
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty(2 * n),
        np.empty(2 * n),
        np.empty(2 * n),
        np.empty(2 * n),
        np.empty(2 * n),
    )


_STEP = ARM.but("""
t : float
    Time at the start of the step [s].
dt : float
    Step [s].
xm : (2n,) float array
    Reference-model state, advanced in place.
""")


@njit(cache=True)
@_STEP
def reference_step(path, model, t, dt, xm):
    """Advance the reference-model state ``xm = [Xm; Xm']`` (2n,) in place by one RK4 step.

    The input ``r`` is evaluated exactly at ``t``, ``t + dt/2`` and ``t + dt``.
    """
    n = xm.shape[0] // 2
    r0 = np.empty(n)
    reference_input_into(path, model, t, r0)
    reference_step_ws(path, model, t, dt, xm, r0, reference_workspace(n))


@njit(cache=True, inline="always")
@_STEP
def reference_step_ws(path, model, t, dt, xm, r0, ws):
    """:func:`reference_step` given ``r0 = r(t)`` (n,) and scratch ``ws`` (:func:`reference_workspace`).

    Allocates nothing; the controller has already evaluated ``r(t)``.

    Parameters
    ----------
    r0 : (n,) float array
        r(t), already computed by the controller.
    ws : ReferenceWork
        Scratch arrays (:func:`reference_workspace`).
    """
    reference_input_ws(path, model, t + 0.5 * dt, ws.rh, ws.Xd, ws.dXd, ws.ddXd)
    reference_input_ws(path, model, t + dt, ws.r1, ws.Xd, ws.dXd, ws.ddXd)
    model_rk4_into(model, dt, xm, r0, ws.rh, ws.r1, ws.k1, ws.k2, ws.k3, ws.k4, ws.tmp)


@njit(cache=True, _nrt=False)
@_STEP
def reference_step_rows(path, model, t, dt, xm, r0, ws):
    """:func:`reference_step_ws` with its scratch as the rows of one (10, 2n) array; allocates nothing.

    The spatial loop's form (its scratch is one array, :mod:`avsc.robot.spatial_step`);
    compiled without numba's runtime.

    Parameters
    ----------
    r0 : (n,) float array
        r(t), already computed by the controller.
    ws : (10, 2n) float array
        Scratch rows, in the order of :class:`ReferenceWork`.
    """
    n = r0.shape[0]
    reference_step_ws(path, model, t, dt, xm, r0,
                      ReferenceWork(ws[0, :n], ws[1, :n], ws[2, :n], ws[3, :n], ws[4, :n],
                                    ws[5], ws[6], ws[7], ws[8], ws[9]))


_SAMPLED = ARM.but("""
t : (m,) float array
    Times [s].
n : int
    Number of extended coordinates (joints).
""")


@_SAMPLED
def desired(path: np.ndarray, t, n: int = 3):
    """Desired ``Xd``, ``Xd'``, ``Xd''`` at times ``t`` (m,), each of shape (m, n)."""
    path = np.ascontiguousarray(path, dtype=float)
    t = np.atleast_1d(np.asarray(t, dtype=float))
    out = np.empty((3, t.size, n))
    for k, tk in enumerate(t):
        desired_into(path, float(tk), out[0, k], out[1, k], out[2, k])
    return out[0], out[1], out[2]


@_SAMPLED
def reference_input(path: np.ndarray, model: np.ndarray, t, n: int = 3) -> np.ndarray:
    """Reference input ``r`` at times ``t`` (m,), shape (m, n)."""
    path = np.ascontiguousarray(path, dtype=float)
    model = np.ascontiguousarray(model, dtype=float)
    t = np.atleast_1d(np.asarray(t, dtype=float))
    out = np.empty((t.size, n))
    for k, tk in enumerate(t):
        reference_input_into(path, model, float(tk), out[k])
    return out

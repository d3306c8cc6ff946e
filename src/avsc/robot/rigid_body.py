"""Rigid-body dynamics of a planar serial arm, for any set of link parameters.

These algorithms know nothing of *which* robot they describe: they take a
packed parameter array ``dyn`` and compute with it.  Two callers use them with
different parameters, and the split is what keeps the paper's claim visible:

* :mod:`avsc.robot.plant` (the simulator) passes the *true* parameters,
  payload included;
* model-based baselines (:mod:`avsc.controllers.computed_torque`,
  :mod:`avsc.controllers.osc`) pass their own *estimated* parameters
  ``est_dyn`` (:func:`avsc.models.build_models`, from ``[estimate]``), which
  never contain the payload and may be scaled on purpose.

No controller imports :mod:`avsc.robot.plant`.

Spatial algebra is planar (Featherstone, *Rigid Body Dynamics Algorithms*,
ch. 2, planar case) with every vector expressed in the fixed world frame about
the origin, so no coordinate transforms appear:

* motion vector ``v = [omega, v_Ox, v_Oy]`` (angular rate, velocity of the
  body point at the origin),
* force vector ``f = [n_O, f_x, f_y]`` (moment about the origin, force),
* the motion subspace of revolute joint ``i`` at ``P[i]`` is ``s_i = [1, P_iy, -P_ix]``.

Gravity acts along ``-y`` and enters as a fictitious base acceleration
``a_0 = [0, 0, g]``.

Parameters of a robot are packed in a ``(n, 4)`` array ``dyn`` whose columns
are link length [m], mass [kg], centre-of-mass distance from the joint [m]
and inertia about the centre of mass [kg m^2] (:func:`avsc.models.link_table`).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .kinematics import link_points_into


@njit(cache=True)
def _body_inertia(m, cx, cy, Ic, I):
    """World-frame spatial inertia of a planar body about the origin, into ``I`` (3, 3)."""
    I[0, 0] = Ic + m * (cx * cx + cy * cy)
    I[0, 1] = -m * cy
    I[0, 2] = m * cx
    I[1, 0] = -m * cy
    I[1, 1] = m
    I[1, 2] = 0.0
    I[2, 0] = m * cx
    I[2, 1] = 0.0
    I[2, 2] = m


@njit(cache=True)
def _crm(v, m, out):
    """Motion cross product ``out = v x m`` (planar)."""
    out[0] = 0.0
    out[1] = -v[0] * m[2] + v[2] * m[0]
    out[2] = v[0] * m[1] - v[1] * m[0]


@njit(cache=True)
def _crf(v, f, out):
    """Force cross product ``out = v x* f`` (planar)."""
    out[0] = v[1] * f[2] - v[2] * f[1]
    out[1] = -v[0] * f[2]
    out[2] = v[0] * f[1]


@njit(cache=True)
def _geometry(dyn, q, S, Ib):
    """Joint axes ``S`` (n, 3) and body inertias ``Ib`` (n, 3, 3) in the world frame."""
    n = dyn.shape[0]
    P = np.empty((n + 1, 2))
    link_points_into(dyn[:, 0], q, P)
    th = 0.0
    for i in range(n):
        th += q[i]
        S[i, 0] = 1.0
        S[i, 1] = P[i, 1]
        S[i, 2] = -P[i, 0]
        cx = P[i, 0] + dyn[i, 2] * np.cos(th)
        cy = P[i, 1] + dyn[i, 2] * np.sin(th)
        _body_inertia(dyn[i, 1], cx, cy, dyn[i, 3], Ib[i])


@njit(cache=True)
def rnea(dyn, g, q, dq, ddq, tau):
    """Recursive Newton-Euler inverse dynamics ``tau = M(q) ddq + C(q, dq) dq + G(q)``.

    Parameters
    ----------
    dyn : (n, 4) float array
        Packed link parameters (see module docstring).
    g : float
        Gravity [m/s^2], acting along -y.
    q, dq, ddq : (n,) float arrays
        Joint angles [rad], rates [rad/s], accelerations [rad/s^2].
    tau : (n,) float array, out
        Joint torques [N m] (no friction).
    """
    n = dyn.shape[0]
    S = np.empty((n, 3))
    Ib = np.empty((n, 3, 3))
    _geometry(dyn, q, S, Ib)
    v = np.zeros(3)
    a = np.zeros(3)
    a[2] = g
    F = np.empty((n, 3))
    tmp = np.empty(3)
    h = np.empty(3)
    for i in range(n):
        for r in range(3):
            v[r] += S[i, r] * dq[i]
        _crm(v, S[i], tmp)
        for r in range(3):
            a[r] += S[i, r] * ddq[i] + tmp[r] * dq[i]
        for r in range(3):
            h[r] = Ib[i, r, 0] * v[0] + Ib[i, r, 1] * v[1] + Ib[i, r, 2] * v[2]
        _crf(v, h, tmp)
        for r in range(3):
            F[i, r] = Ib[i, r, 0] * a[0] + Ib[i, r, 1] * a[1] + Ib[i, r, 2] * a[2] + tmp[r]
    for i in range(n - 1, -1, -1):
        tau[i] = S[i, 0] * F[i, 0] + S[i, 1] * F[i, 1] + S[i, 2] * F[i, 2]
        if i > 0:
            for r in range(3):
                F[i - 1, r] += F[i, r]


@njit(cache=True)
def mass_matrix_into(dyn, q, M):
    """Joint-space inertia matrix by the composite-rigid-body algorithm.

    Parameters
    ----------
    dyn : (n, 4) float array
    q : (n,) float array
    M : (n, n) float array, out
        [kg m^2].
    """
    n = dyn.shape[0]
    S = np.empty((n, 3))
    Ib = np.empty((n, 3, 3))
    _geometry(dyn, q, S, Ib)
    Ic = Ib.copy()
    for i in range(n - 2, -1, -1):
        for r in range(3):
            for c in range(3):
                Ic[i, r, c] += Ic[i + 1, r, c]
    F = np.empty(3)
    for i in range(n):
        for r in range(3):
            F[r] = Ic[i, r, 0] * S[i, 0] + Ic[i, r, 1] * S[i, 1] + Ic[i, r, 2] * S[i, 2]
        for j in range(i + 1):
            M[i, j] = F[0] * S[j, 0] + F[1] * S[j, 1] + F[2] * S[j, 2]
            M[j, i] = M[i, j]


@njit(cache=True)
def aba(dyn, g, q, dq, tau, ddq):
    """Articulated-body forward dynamics ``ddq = M^-1 (tau - C dq - G)``, O(n).

    The mass matrix is neither formed nor inverted.

    Parameters
    ----------
    dyn : (n, 4) float array
    g : float
        Gravity [m/s^2].
    q, dq, tau : (n,) float arrays
        [rad], [rad/s], joint torques [N m] (friction already included).
    ddq : (n,) float array, out
        [rad/s^2].
    """
    n = dyn.shape[0]
    S = np.empty((n, 3))
    IA = np.empty((n, 3, 3))
    _geometry(dyn, q, S, IA)
    c = np.empty((n, 3))
    pA = np.empty((n, 3))
    v = np.zeros(3)
    h = np.empty(3)
    tmp = np.empty(3)
    for i in range(n):
        for r in range(3):
            v[r] += S[i, r] * dq[i]
        _crm(v, S[i], tmp)
        for r in range(3):
            c[i, r] = tmp[r] * dq[i]
        for r in range(3):
            h[r] = IA[i, r, 0] * v[0] + IA[i, r, 1] * v[1] + IA[i, r, 2] * v[2]
        _crf(v, h, tmp)
        for r in range(3):
            pA[i, r] = tmp[r]
    U = np.empty((n, 3))
    D = np.empty(n)
    u = np.empty(n)
    Ia = np.empty((3, 3))
    for i in range(n - 1, -1, -1):
        for r in range(3):
            U[i, r] = IA[i, r, 0] * S[i, 0] + IA[i, r, 1] * S[i, 1] + IA[i, r, 2] * S[i, 2]
        D[i] = S[i, 0] * U[i, 0] + S[i, 1] * U[i, 1] + S[i, 2] * U[i, 2]
        u[i] = tau[i] - (S[i, 0] * pA[i, 0] + S[i, 1] * pA[i, 1] + S[i, 2] * pA[i, 2])
        if i > 0:
            for r in range(3):
                for cc in range(3):
                    Ia[r, cc] = IA[i, r, cc] - U[i, r] * U[i, cc] / D[i]
            for r in range(3):
                pa = pA[i, r] + Ia[r, 0] * c[i, 0] + Ia[r, 1] * c[i, 1] + Ia[r, 2] * c[i, 2]
                pa += U[i, r] * u[i] / D[i]
                pA[i - 1, r] += pa
                for cc in range(3):
                    IA[i - 1, r, cc] += Ia[r, cc]
    a = np.zeros(3)
    a[2] = g
    for i in range(n):
        for r in range(3):
            a[r] += c[i, r]
        ddq[i] = (u[i] - (U[i, 0] * a[0] + U[i, 1] * a[1] + U[i, 2] * a[2])) / D[i]
        for r in range(3):
            a[r] += S[i, r] * ddq[i]


# --- allocating wrappers ---------------------------------------------------


def mass_matrix(dyn: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Joint-space inertia matrix ``M(q)`` (n, n) [kg m^2]."""
    dyn = np.ascontiguousarray(dyn, dtype=float)
    M = np.empty((dyn.shape[0], dyn.shape[0]))
    mass_matrix_into(dyn, np.ascontiguousarray(q, dtype=float), M)
    return M


def inverse_dynamics(dyn: np.ndarray, g: float, q, dq, ddq) -> np.ndarray:
    """``M ddq + C dq + G`` (n,) [N m], without friction."""
    dyn = np.ascontiguousarray(dyn, dtype=float)
    tau = np.empty(dyn.shape[0])
    rnea(dyn, float(g), *(np.ascontiguousarray(a, dtype=float) for a in (q, dq, ddq)), tau)
    return tau


def bias_forces(dyn: np.ndarray, g: float, q, dq) -> np.ndarray:
    """Coriolis, centrifugal and gravity torques ``C dq + G`` (n,) [N m]."""
    return inverse_dynamics(dyn, g, q, dq, np.zeros(len(q)))


def forward_dynamics(dyn: np.ndarray, g: float, q, dq, tau) -> np.ndarray:
    """Joint accelerations (n,) [rad/s^2] for applied torque ``tau`` (no friction)."""
    dyn = np.ascontiguousarray(dyn, dtype=float)
    ddq = np.empty(dyn.shape[0])
    aba(dyn, float(g), *(np.ascontiguousarray(a, dtype=float) for a in (q, dq, tau)), ddq)
    return ddq

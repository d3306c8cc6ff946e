"""Rigid-body dynamics of a planar serial arm, for any set of link parameters.

These algorithms know nothing of *which* robot they describe: they take a
packed parameter array ``dyn`` and compute with it.  Two callers use them with
different parameters, and the split is what keeps the paper's claim visible:

* :mod:`avsc.robot.plant` (the simulator) passes the *true* parameters,
  payload included;
* model-based baselines (:mod:`avsc.control.controllers.computed_torque`,
  :mod:`avsc.control.controllers.osc`) pass their own *estimated* parameters
  ``est_dyn`` (:func:`avsc.sim.models.build_models`, from ``[estimate]``), which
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
and inertia about the centre of mass [kg m^2] (:func:`avsc.sim.models.link_table`).
"""
# Over 400 lines only with its numpydoc docstrings (every parameter documented, with units and
# shapes); its code is about 240 lines, which read as one piece.
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from .._scratch import scratch
from .kinematics import link_points_into
from .._glossary import ARM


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
def _geometry_into(dyn, q, S, Ib, P):
    """Joint axes ``S`` (n, 3), body inertias ``Ib`` (n, 3, 3) in the world frame; ``P`` (n+1, 2) scratch."""
    n = dyn.shape[0]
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
def _geometry(dyn, q, S, Ib):
    """Joint axes ``S`` (n, 3) and body inertias ``Ib`` (n, 3, 3) in the world frame."""
    _geometry_into(dyn, q, S, Ib, np.empty((dyn.shape[0] + 1, 2)))


@njit(cache=True)
@ARM
def rnea(dyn, g, q, dq, ddq, tau):
    """Recursive Newton-Euler inverse dynamics ``tau = M(q) ddq + C(q, dq) dq + G(q)``.

    Parameters
    ----------
    dyn : (n, 4) float array
        Packed link parameters (see module docstring).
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


class AbaWork(NamedTuple):
    """Scratch arrays of :func:`aba_ws` for ``n`` joints (see :func:`aba_workspace`).

    Spatial inertias are symmetric, so only ``[I00, I01, I02, I11, I12, I22]`` is kept.

    Attributes
    ----------
    S : ndarray
        (n, 3) joint motion subspaces [1, P_iy, -P_ix].
    IA : ndarray
        (n, 6) articulated inertias (upper triangle).
    c : ndarray
        (n, 3) velocity-product accelerations.
    pA : ndarray
        (n, 3) articulated bias forces.
    U : ndarray
        (n, 3) IA S.
    D : ndarray
        (n,) S^T IA S.
    u : ndarray
        (n,) tau - S^T pA.
    """

    S: np.ndarray  # (n, 3) joint motion subspaces [1, P_iy, -P_ix]
    IA: np.ndarray  # (n, 6) articulated inertias (upper triangle)
    c: np.ndarray  # (n, 3) velocity-product accelerations
    pA: np.ndarray  # (n, 3) articulated bias forces
    U: np.ndarray  # (n, 3) IA S
    D: np.ndarray  # (n,) S^T IA S
    u: np.ndarray  # (n,) tau - S^T pA


@scratch
@ARM
def aba_workspace(n):
    """Allocate the scratch arrays of :func:`aba_ws` for ``n`` joints."""
    return AbaWork(
        np.empty((n, 3)),
        np.empty((n, 6)),
        np.empty((n, 3)),
        np.empty((n, 3)),
        np.empty((n, 3)),
        np.empty(n),
        np.empty(n),
    )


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
    aba_ws(dyn, g, q, dq, tau, ddq, aba_workspace(dyn.shape[0]))


@njit(cache=True, inline="always")
@ARM
def aba_ws(dyn, g, q, dq, tau, ddq, ws):
    """:func:`aba` with preallocated scratch arrays ``ws`` (:func:`aba_workspace`): allocates nothing.

    The planar spatial vectors are written out as scalars, with the same
    operations in the same order as the matrix form (Featherstone, Table 7.1)
    and the products by the constant ``S_i[0] = 1`` dropped (they are exact).

    Parameters
    ----------
    ws : AbaWork
        Scratch arrays (:func:`aba_workspace`).
    """
    n = dyn.shape[0]
    S, IA, c, pA, U, D, u = ws.S, ws.IA, ws.c, ws.pA, ws.U, ws.D, ws.u
    # pass 1: geometry, velocities, bias terms (rigid-body inertias in IA)
    px = 0.0
    py = 0.0
    th = 0.0
    v0 = 0.0
    v1 = 0.0
    v2 = 0.0
    for i in range(n):
        th += q[i]
        ct = np.cos(th)
        st = np.sin(th)
        s1 = py
        s2 = -px
        S[i, 0] = 1.0
        S[i, 1] = s1
        S[i, 2] = s2
        mi = dyn[i, 1]
        cx = px + dyn[i, 2] * ct
        cy = py + dyn[i, 2] * st
        I00 = dyn[i, 3] + mi * (cx * cx + cy * cy)
        I01 = -mi * cy
        I02 = mi * cx
        I11 = mi
        I12 = 0.0
        I22 = mi
        IA[i, 0] = I00
        IA[i, 1] = I01
        IA[i, 2] = I02
        IA[i, 3] = I11
        IA[i, 4] = I12
        IA[i, 5] = I22
        px = px + dyn[i, 0] * ct
        py = py + dyn[i, 0] * st
        dqi = dq[i]
        v0 += dqi
        v1 += s1 * dqi
        v2 += s2 * dqi
        # c = (v x S_i) dq_i
        c[i, 0] = 0.0 * dqi
        c[i, 1] = (-v0 * s2 + v2) * dqi
        c[i, 2] = (v0 * s1 - v1) * dqi
        # pA = v x* (I v)
        h0 = I00 * v0 + I01 * v1 + I02 * v2
        h1 = I01 * v0 + I11 * v1 + I12 * v2
        h2 = I02 * v0 + I12 * v1 + I22 * v2
        pA[i, 0] = v1 * h2 - v2 * h1
        pA[i, 1] = -v0 * h2
        pA[i, 2] = v0 * h1
    # pass 2: articulated inertias and bias forces, tip to base
    for i in range(n - 1, -1, -1):
        s1 = S[i, 1]
        s2 = S[i, 2]
        A00 = IA[i, 0]
        A01 = IA[i, 1]
        A02 = IA[i, 2]
        A11 = IA[i, 3]
        A12 = IA[i, 4]
        A22 = IA[i, 5]
        U0 = A00 + A01 * s1 + A02 * s2
        U1 = A01 + A11 * s1 + A12 * s2
        U2 = A02 + A12 * s1 + A22 * s2
        Di = U0 + s1 * U1 + s2 * U2
        ui = tau[i] - (pA[i, 0] + s1 * pA[i, 1] + s2 * pA[i, 2])
        U[i, 0] = U0
        U[i, 1] = U1
        U[i, 2] = U2
        D[i] = Di
        u[i] = ui
        if i > 0:
            B00 = A00 - U0 * U0 / Di
            B01 = A01 - U0 * U1 / Di
            B02 = A02 - U0 * U2 / Di
            B11 = A11 - U1 * U1 / Di
            B12 = A12 - U1 * U2 / Di
            B22 = A22 - U2 * U2 / Di
            c0 = c[i, 0]
            c1 = c[i, 1]
            c2 = c[i, 2]
            pa0 = pA[i, 0] + B00 * c0 + B01 * c1 + B02 * c2
            pa1 = pA[i, 1] + B01 * c0 + B11 * c1 + B12 * c2
            pa2 = pA[i, 2] + B02 * c0 + B12 * c1 + B22 * c2
            pa0 += U0 * ui / Di
            pa1 += U1 * ui / Di
            pa2 += U2 * ui / Di
            pA[i - 1, 0] += pa0
            pA[i - 1, 1] += pa1
            pA[i - 1, 2] += pa2
            IA[i - 1, 0] += B00
            IA[i - 1, 1] += B01
            IA[i - 1, 2] += B02
            IA[i - 1, 3] += B11
            IA[i - 1, 4] += B12
            IA[i - 1, 5] += B22
    # pass 3: accelerations, base to tip (gravity as a base acceleration)
    a0 = 0.0
    a1 = 0.0
    a2 = g
    for i in range(n):
        a0 += c[i, 0]
        a1 += c[i, 1]
        a2 += c[i, 2]
        ddqi = (u[i] - (U[i, 0] * a0 + U[i, 1] * a1 + U[i, 2] * a2)) / D[i]
        ddq[i] = ddqi
        a0 += ddqi
        a1 += S[i, 1] * ddqi
        a2 += S[i, 2] * ddqi


# --- allocating wrappers ---------------------------------------------------


@ARM
def mass_matrix(dyn: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Joint-space inertia matrix ``M(q)`` (n, n) [kg m^2]."""
    dyn = np.ascontiguousarray(dyn, dtype=float)
    M = np.empty((dyn.shape[0], dyn.shape[0]))
    mass_matrix_into(dyn, np.ascontiguousarray(q, dtype=float), M)
    return M


@ARM
def inverse_dynamics(dyn: np.ndarray, g: float, q, dq, ddq) -> np.ndarray:
    """``M ddq + C dq + G`` (n,) [N m], without friction.

    Parameters
    ----------
    ddq : (n,) float array
        Joint accelerations [rad/s^2].
    """
    dyn = np.ascontiguousarray(dyn, dtype=float)
    tau = np.empty(dyn.shape[0])
    rnea(dyn, float(g), *(np.ascontiguousarray(a, dtype=float) for a in (q, dq, ddq)), tau)
    return tau


@ARM
def bias_forces(dyn: np.ndarray, g: float, q, dq) -> np.ndarray:
    """Coriolis, centrifugal and gravity torques ``C dq + G`` (n,) [N m]."""
    return inverse_dynamics(dyn, g, q, dq, np.zeros(len(q)))


@ARM
def forward_dynamics(dyn: np.ndarray, g: float, q, dq, tau) -> np.ndarray:
    """Joint accelerations (n,) [rad/s^2] for applied torque ``tau`` (no friction)."""
    dyn = np.ascontiguousarray(dyn, dtype=float)
    ddq = np.empty(dyn.shape[0])
    aba(dyn, float(g), *(np.ascontiguousarray(a, dtype=float) for a in (q, dq, tau)), ddq)
    return ddq

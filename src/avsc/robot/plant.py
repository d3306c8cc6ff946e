"""The true plant: rigid-body dynamics with the true parameters, friction, RK4.

Only the simulator uses this module.  The controller of the paper never sees
anything in it (that is the paper's central claim); model-based baselines use
the same model-agnostic algorithms of :mod:`avsc.robot.rigid_body`, but with
their own *estimated* parameters (``est_dyn``), never these.

The parameters ``dyn`` (n, 4) handed to these functions are the true ones
(:attr:`avsc.models.Models.plant_dyn`, payload merged into the last link).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .rigid_body import (  # noqa: F401  (re-exported: the plant's dynamics are these algorithms)
    aba,
    bias_forces,
    forward_dynamics,
    inverse_dynamics,
    mass_matrix,
    mass_matrix_into,
    rnea,
)


@njit(cache=True)
def friction_into(visc, coul, v_coul, dq, out):
    """Joint friction torque ``-b dq - f_c tanh(dq / v_c)`` [N m], into ``out`` (n,)."""
    for i in range(dq.shape[0]):
        out[i] = -visc[i] * dq[i] - coul[i] * np.tanh(dq[i] / v_coul)


@njit(cache=True)
def plant_rhs(dyn, g, visc, coul, v_coul, q, dq, tau, ddq):
    """Joint accelerations of the true plant under applied torque ``tau`` (n,) [N m]."""
    n = q.shape[0]
    tot = np.empty(n)
    friction_into(visc, coul, v_coul, dq, tot)
    for i in range(n):
        tot[i] += tau[i]
    aba(dyn, g, q, dq, tot, ddq)


@njit(cache=True)
def rk4_step(dyn, g, visc, coul, v_coul, q, dq, tau, dt, substeps):
    """Advance ``(q, dq)`` in place by ``dt`` with ``substeps`` classical RK4 steps.

    The torque ``tau`` is held constant over ``dt`` (zero-order hold).
    """
    n = q.shape[0]
    h = dt / substeps
    k1q = np.empty(n)
    k1v = np.empty(n)
    k2q = np.empty(n)
    k2v = np.empty(n)
    k3q = np.empty(n)
    k3v = np.empty(n)
    k4q = np.empty(n)
    k4v = np.empty(n)
    qt = np.empty(n)
    vt = np.empty(n)
    for _ in range(substeps):
        for i in range(n):
            k1q[i] = dq[i]
        plant_rhs(dyn, g, visc, coul, v_coul, q, dq, tau, k1v)
        for i in range(n):
            qt[i] = q[i] + 0.5 * h * k1q[i]
            vt[i] = dq[i] + 0.5 * h * k1v[i]
            k2q[i] = vt[i]
        plant_rhs(dyn, g, visc, coul, v_coul, qt, vt, tau, k2v)
        for i in range(n):
            qt[i] = q[i] + 0.5 * h * k2q[i]
            vt[i] = dq[i] + 0.5 * h * k2v[i]
            k3q[i] = vt[i]
        plant_rhs(dyn, g, visc, coul, v_coul, qt, vt, tau, k3v)
        for i in range(n):
            qt[i] = q[i] + h * k3q[i]
            vt[i] = dq[i] + h * k3v[i]
            k4q[i] = vt[i]
        plant_rhs(dyn, g, visc, coul, v_coul, qt, vt, tau, k4v)
        for i in range(n):
            q[i] += h / 6.0 * (k1q[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i])
            dq[i] += h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i])

"""The true plant: rigid-body dynamics with the true parameters, friction, RK4.

Only the simulator uses this module.  The controller of the paper never sees
anything in it (that is the paper's central claim); model-based baselines use
the same model-agnostic algorithms of :mod:`avsc.robot.rigid_body`, but with
their own *estimated* parameters (``est_dyn``), never these.

The parameters ``dyn`` (n, 4) handed to these functions are the true ones
(:attr:`avsc.sim.models.Models.plant_dyn`, payload merged into the last link).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from .._scratch import scratch
from .rigid_body import (  # noqa: F401  (re-exported: the plant's dynamics are these algorithms)
    AbaWork,
    aba,
    aba_workspace,
    aba_ws,
    bias_forces,
    forward_dynamics,
    inverse_dynamics,
    mass_matrix,
    mass_matrix_into,
    rnea,
)
from .._glossary import ARM


@njit(cache=True)
@ARM
def friction_into(visc, coul, v_coul, dq, out):
    """Joint friction torque ``-b dq - f_c tanh(dq / v_c)`` [N m], into ``out`` (n,).

    The Coulomb term is skipped on joints without Coulomb friction, where it is
    an exact zero (``x - 0 tanh(.) == x``), which saves a ``tanh`` per joint.

    Parameters
    ----------
    out : (n,) float array
        Output: friction torque [N m].
    """
    for i in range(dq.shape[0]):
        f = -visc[i] * dq[i]
        if coul[i] != 0.0:
            f = f - coul[i] * np.tanh(dq[i] / v_coul)
        out[i] = f


@njit(cache=True)
@ARM
def plant_rhs(dyn, g, visc, coul, v_coul, q, dq, tau, ddq):
    """Joint accelerations of the true plant under applied torque ``tau`` (n,) [N m]."""
    n = q.shape[0]
    plant_rhs_ws(dyn, g, visc, coul, v_coul, q, dq, tau, ddq, np.empty(n), aba_workspace(n))


@njit(cache=True, inline="always")
@ARM
def plant_rhs_ws(dyn, g, visc, coul, v_coul, q, dq, tau, ddq, tot, ws):
    """:func:`plant_rhs` with scratch ``tot`` (n,) and ``ws`` (:func:`aba_workspace`).

    Parameters
    ----------
    tot : (n,) float array
        Scratch: applied plus friction torque.
    ws : AbaWork
        Scratch arrays (:func:`avsc.robot.rigid_body.aba_workspace`).
    """
    friction_into(visc, coul, v_coul, dq, tot)
    for i in range(q.shape[0]):
        tot[i] += tau[i]
    aba_ws(dyn, g, q, dq, tot, ddq, ws)


class Rk4Work(NamedTuple):
    """Scratch arrays of :func:`rk4_step_ws` for ``n`` joints (see :func:`rk4_workspace`).

    Attributes
    ----------
    kq : ndarray
        (4, n) stage slopes of q.
    kv : ndarray
        (4, n) stage slopes of dq.
    qt : ndarray
        (n,) stage state.
    vt : ndarray
        (n,) stage rate.
    tot : ndarray
        (n,) applied plus friction torque.
    aba : AbaWork
        Scratch of :func:`avsc.robot.rigid_body.aba_ws`.
    """

    kq: np.ndarray  # (4, n) stage slopes of q
    kv: np.ndarray  # (4, n) stage slopes of dq
    qt: np.ndarray  # (n,) stage state
    vt: np.ndarray  # (n,)
    tot: np.ndarray  # (n,) applied plus friction torque
    aba: AbaWork


_RK4 = ARM.but("""
q : (n,) float array
    Joint angles [rad], advanced in place.
dq : (n,) float array
    Joint rates [rad/s], advanced in place.
tau : (n,) float array
    Applied torques, held over ``dt`` [N m].
ws : Rk4Work
    Scratch arrays (:func:`rk4_workspace`).
""")


@scratch
@ARM
def rk4_workspace(n):
    """Allocate the scratch arrays of :func:`rk4_step_ws` for ``n`` joints."""
    return Rk4Work(np.empty((4, n)), np.empty((4, n)), np.empty(n), np.empty(n), np.empty(n), aba_workspace(n))


@njit(cache=True)
@_RK4
def rk4_step(dyn, g, visc, coul, v_coul, q, dq, tau, dt, substeps):
    """Advance ``(q, dq)`` in place by ``dt`` with ``substeps`` classical RK4 steps.

    The torque ``tau`` is held constant over ``dt`` (zero-order hold).
    """
    rk4_step_ws(dyn, g, visc, coul, v_coul, q, dq, tau, dt, substeps, rk4_workspace(q.shape[0]))


@njit(cache=True, inline="always")
@_RK4
def rk4_step_ws(dyn, g, visc, coul, v_coul, q, dq, tau, dt, substeps, ws):
    """:func:`rk4_step` with preallocated scratch arrays ``ws`` (:func:`rk4_workspace`): allocates nothing."""
    n = q.shape[0]
    h = dt / substeps
    kq = ws.kq
    kv = ws.kv
    qt = ws.qt
    vt = ws.vt
    for _ in range(substeps):
        for st in range(4):
            # stage st is evaluated at (q, dq) + c h k_{st-1}, c = 0, 1/2, 1/2, 1
            if st == 0:
                for i in range(n):
                    qt[i] = q[i]
                    vt[i] = dq[i]
            else:
                c = 0.5 if st < 3 else 1.0
                for i in range(n):
                    qt[i] = q[i] + c * h * kq[st - 1, i]
                    vt[i] = dq[i] + c * h * kv[st - 1, i]
            for i in range(n):
                kq[st, i] = vt[i]
            plant_rhs_ws(dyn, g, visc, coul, v_coul, qt, vt, tau, kv[st], ws.tot, ws.aba)
        for i in range(n):
            q[i] += h / 6.0 * (kq[0, i] + 2.0 * kq[1, i] + 2.0 * kq[2, i] + kq[3, i])
            dq[i] += h / 6.0 * (kv[0, i] + 2.0 * kv[1, i] + 2.0 * kv[2, i] + kv[3, i])

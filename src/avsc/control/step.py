"""The controller's side of one control period, shared by the loop and :class:`avsc.Controller`.

Three compiled pieces, inlined into their callers (:func:`avsc.sim.loop.run_chunk_ws`
and :func:`avsc.control.deployed.controller_step`), so that the simulator and a
deployed controller run the same machine code path:

* :func:`sense_ws`: from measured ``q, dq`` and obstacle states, the extended
  state ``X, Xdot`` and Jacobian ``Je`` (eqs. 1-3), ``xs = [X; Xdot]`` and the
  reference input ``r(t)`` with ``Xd(t)`` (eq. 8);
* :func:`law_ws`: the registered law (:func:`avsc.control.controllers.dispatch.control`):
  torques ``u`` (n,) and adaptive rates ``dkappa`` (8,);
* :func:`advance_ws`: the reference model with RK4 and ``kappa_hat`` with
  forward Euler (clamped at 0) over ``dt`` (:func:`avsc.control.adaptation.advance_kappa`,
  which the spatial arms' :func:`~avsc.control.spatial_step.spatial_advance` calls too).

Nothing here knows the plant: ``ctrl`` is a :class:`~avsc.control.bundles.ControllerModel`
(the law with its parameters and, for model-based laws, the *estimated* model; the
kinematics and criterion; the obstacles' radii and masks; the reference).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from .._scratch import scratch
from .adaptation import advance_kappa
from .bundles import ControlOut, ControlState, Obstacles
from .controllers.dispatch import control
from .dampers import add_damper, dampers_on
from .criterion import ExtendedWork, extended_state_ws, extended_workspace
from ..robot.kinematics import segment_clearance
from .reference import ReferenceWork, reference_input_ws, reference_step_ws, reference_workspace


class ControllerWork(NamedTuple):
    """Scratch arrays of the controller side of one period (see :func:`controller_workspace`).

    :func:`avsc.sim.loop.run_chunk` allocates one per call, so the steps allocate nothing.

    Attributes
    ----------
    qm, dqm : (n,) float arrays
        Measured joint angles [rad] and rates [rad/s].
    Xdot : (n,) float array
        Extended velocity ``[J dq; hdot]`` (eq. 2).
    Je : (n, n) float array
        Extended Jacobian ``[J; dh/dq]``.
    clear : (m, n) float array
        Obstacle-link clearances [m].
    xs : (2n,) float array
        Measured extended state ``[X; Xdot]``.
    r : (n,) float array
        Reference input ``r(t)`` of eq. (8), reused by the reference-model step.
    Xd, dXd, ddXd : (n,) float arrays
        Desired ``Xd(t), Xd', Xd''`` (by-products of ``r``, reused by the log).
    u : (n,) float array
        Joint torques [N m].
    ustar : (n,) float array
        Extended-space control ``u*``.
    Plog : (n + 1, 2) float array
        True link points [m], for the log.
    ext : ExtendedWork
        Scratch arrays of the extended state (:func:`avsc.control.criterion.extended_workspace`).
    ref : ReferenceWork
        Scratch arrays of the reference model (:func:`avsc.control.reference.reference_workspace`).
    """

    qm: np.ndarray  # (n,) measured q
    dqm: np.ndarray  # (n,) measured dq
    Xdot: np.ndarray  # (n,)
    Je: np.ndarray  # (n, n)
    clear: np.ndarray  # (m, n)
    xs: np.ndarray  # (2n,) [X; Xdot]
    r: np.ndarray  # (n,) reference input r(t), reused by the reference-model step
    Xd: np.ndarray  # (n,) desired Xd(t), Xd', Xd'' (r's by-products, reused by the log)
    dXd: np.ndarray
    ddXd: np.ndarray
    u: np.ndarray  # (n,)
    ustar: np.ndarray  # (n,)
    Plog: np.ndarray  # (n+1, 2) true link points, for the log
    ext: ExtendedWork
    ref: ReferenceWork


@scratch
def controller_workspace(n, m):
    """Allocate the scratch arrays of the controller side for ``n`` joints, ``m`` obstacles.

    Parameters
    ----------
    n : int
        Number of joints.
    m : int
        Number of obstacles.

    Returns
    -------
    ControllerWork
        Uninitialised arrays of the shapes listed there.
    """
    return ControllerWork(
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty((n, n)),
        np.empty((m, n)),
        np.empty(2 * n),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty((n + 1, 2)),
        extended_workspace(n, m),
        reference_workspace(n),
    )


@njit(cache=True, inline="always")
def sense_ws(ctrl, t, qm, dqm, opos, ovel, X, ws):
    """Extended state from measurements and the reference at ``t`` [s]; allocates nothing.

    Parameters
    ----------
    ctrl : ControllerModel
        What the controller may know (:mod:`avsc.control.bundles`).
    t : float
        Sampling time [s].
    qm, dqm : (n,) float arrays
        Measured joint positions [rad] and rates [rad/s].
    opos, ovel : (m, 2) float arrays
        Obstacle centres [m] and velocities [m/s] at ``t``.
    X : (n,) float array, out
        Extended position ``[x; h]`` (eqs. 1-2).
    ws : ControllerWork
        Receives ``Xdot, Je, clear, xs``, ``r(t)`` and ``Xd(t), Xd', Xd''``.
    """
    geo = ctrl.geometry
    extended_state_ws(
        geo.L, qm, dqm, opos, ovel, ctrl.obs_rad, ctrl.obs_mask, geo.crit, X, ws.Xdot, ws.Je, ws.clear, ws.ext, False
    )
    n = qm.shape[0]
    xs = ws.xs
    Xdot = ws.Xdot
    for i in range(n):
        xs[i] = X[i]
        xs[n + i] = Xdot[i]
    reference_input_ws(ctrl.path, ctrl.ref_model, t, ws.r, ws.Xd, ws.dXd, ws.ddXd)


@njit(cache=True, inline="always")
def law_ws(ctrl, t, qm, dqm, opos, ovel, xm, kappa, u, dkappa, s, ws):
    """The registered law after :func:`sense_ws` at the same ``t``.

    Writes ``u`` (n,) [N m], ``dkappa`` (8,) and ``s`` (n,) from the measurements,
    ``ws.xs, ws.Je, ws.r``, the reference-model state ``xm`` (2n,) and ``kappa`` (8,).

    Parameters
    ----------
    ctrl : ControllerModel
        What the controller may know (:mod:`avsc.control.bundles`).
    t : float
        Sampling time [s].
    qm, dqm : (n,) float arrays
        Measured joint positions [rad] and rates [rad/s].
    opos, ovel : (m, 2) float arrays
        Obstacle centres [m] and velocities [m/s] at ``t``.
    xm : (2n,) float array
        Reference-model state ``[Xm; Xm']`` (eq. 8).
    kappa : (8,) float array
        Adaptive gains ``kappa_hat``.
    u : (n,) float array, out
        Joint torques [N m].
    dkappa : (8,) float array, out
        ``d kappa_hat / dt`` (eq. 16; zero for the laws that do not adapt).
    s : (n,) float array, out
        Switching vector ``s = Lambda e`` of the sliding laws.
    ws : ControllerWork
        After :func:`sense_ws`; ``ws.ustar`` receives ``u*``.
    """
    control(
        ctrl.law,
        ctrl.geometry,
        Obstacles(opos, ovel, ctrl.obs_rad, ctrl.obs_mask),
        ControlState(t, qm, dqm, ws.xs, ws.Je, xm, ws.r, kappa),
        ControlOut(u, ws.ustar, dkappa, s),
    )
    if dampers_on(ctrl.geometry.crit):
        dampers_ws(ctrl.geometry.crit, dqm, opos, ovel, ctrl.obs_rad, ctrl.obs_mask, ws.clear, u, ws.ext)


@njit(cache=True, inline="always")
def dampers_ws(crit, dq, opos, ovel, orad, omask, clear, u, ext):
    """Add the clearance dampers' torques (:mod:`avsc.control.dampers`) to ``u`` (n,) [N m].

    After :func:`sense_ws`, whose ``ext.P`` (joint positions) and ``clear`` (the constrained
    pairs' clearances) it reads; ``ext.gq, ext.go`` are its scratch.

    Parameters
    ----------
    crit : float array
        Packed criterion with the dampers ``[F_c, b, d_r]`` at entries 10-12.
    dq : (n,) float array
        Measured joint rates [rad/s].
    opos, ovel : (m, 2) float arrays
        Obstacle centres [m] and velocities [m/s].
    orad : (m,) float array
        Obstacle radii [m].
    omask : (m, n) float array
        1 where obstacle ``j`` is kept clear of link ``l``.
    clear : (m, n) float array
        Clearances [m] of the constrained pairs.
    u : (n,) float array, in/out
        Joint torques [N m].
    ext : ExtendedWork
        The extended state's scratch, after :func:`sense_ws`.
    """
    n = dq.shape[0]
    m = opos.shape[0]
    gq = ext.gq
    go = ext.go
    for j in range(m):
        for link in range(n):
            if omask[j, link] == 0.0 or not clear[j, link] < crit[12]:
                continue
            d = segment_clearance(ext.P, link, opos[j], orad[j], gq, go, ext.hqq, ext.hqo, False)
            add_damper(d, go[0] * ovel[j, 0] + go[1] * ovel[j, 1], gq, link + 1, dq, crit, u)


@njit(cache=True, inline="always")
def advance_ws(path, ref_model, t, dt, xm, kappa, dkappa, r0, ref_ws):
    """Advance the reference model (RK4, eq. 8) and ``kappa_hat`` (Euler, clamped at 0) from ``t`` to ``t + dt``.

    Parameters
    ----------
    path, ref_model : float arrays
        Packed desired path (10,) and reference model ``[a1, a2, b]`` (3,).
    t, dt : float
        Start time and step [s].
    xm : (2n,) float array, in/out
        Reference-model state ``[Xm; Xm']``.
    kappa : (8,) float array, in/out
        Adaptive gains ``kappa_hat``.
    dkappa : (8,) float array
        Their rates (eq. 16), held over the step.
    r0 : (n,) float array
        ``r(t)``.
    ref_ws : ReferenceWork
        Scratch arrays.
    """
    reference_step_ws(path, ref_model, t, dt, xm, r0, ref_ws)
    advance_kappa(kappa, dkappa, dt)

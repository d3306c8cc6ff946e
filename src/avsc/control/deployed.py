"""The compiled step of :class:`avsc.Controller` and the layout of its buffers.

:func:`controller_step` runs the shared kernels of :mod:`avsc.control.step` (the
same as :func:`avsc.simulate`) on views of one preallocated float buffer and one
int64 buffer (:mod:`avsc.control.buffers`: the table of the layout and the law's
code), so that a call from Python passes six arrays and allocates nothing (numba
unboxes every array argument on every call: the buffers keep that cost small).

The layout (:func:`buffer_layout`) is derived from the arrays themselves: the
controller's model (:class:`~avsc.control.bundles.ControllerModel`) from the arrays
given, the scratch arrays from :func:`~avsc.control.step.controller_workspace`
itself, so a change of a workspace's shapes follows without an edit here; a change
of its fields fails to compile :func:`carve`, and :func:`check_layout` checks at
construction that every carved view is where the layout put it, with its shape.  See
:mod:`avsc.deploy.controller` for the semantics.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .borrow import borrowed
from .buffers import check, f1, f2, f3, flat, i1, leaves
from .bundles import ControllerModel, Geometry, Law
from .criterion import ExtendedWork, extended_state_into
from .reference import ReferenceWork, reference_input_ws
from .step import ControllerWork, advance_ws, controller_workspace, law_ws, sense_ws
from .._glossary import ARM

STEP_OK = 0
STEP_HELD = 5
"""Status of a step whose law gave a non-finite torque or rate: the last finite torque was returned."""
BAD_INPUT = {1: "q", 2: "dq", 3: "obs_pos", 4: "obs_vel"}
PERIOD_SNAP = 1e-9
"""A gap within this fraction of the nominal period ``T`` between two calls is taken as exactly ``T``."""

MODEL_FIELDS = ("L", "crit", "params", "est_dyn", "est_aux", "obs_rows", "obs_rad", "obs_mask", "path", "ref_model")
"""The controller's fixed inputs in the buffer, in order (the law's ``ref_model`` is the model's)."""


def buffer_layout(n: int, m: int, model: dict) -> list[tuple[str, tuple, str]]:
    """``(name, shape, kind)`` of every array of a :class:`Controller`'s buffers, in order.

    Parameters
    ----------
    n, m : int
        Joints and obstacles.
    model : dict
        The arrays of :data:`MODEL_FIELDS` (their shapes are taken as given).

    Returns
    -------
    list of (str, tuple, str)
        Name, shape and kind (``"f"`` float64, ``"i"`` int64): the model, the law's code
        (``law``), the state and the workspace (``ws.``).
    """
    head = [(k, tuple(np.shape(model[k])), "f") for k in MODEL_FIELDS] + [("law", (1,), "i")]
    state = [("xm", (2 * n,)), ("kappa_hat", (8,)), ("dkappa", (8,)), ("s", (n,)), ("u_last", (n,)),
             ("torque_limit", (n,)), ("clock", (3,)), ("X", (n,)), ("tau", (n,))]
    return head + [(k, shape, "f") for k, shape in state] + leaves("ws.", controller_workspace(n, m))


@njit(cache=True, inline="always")
def carve(fb, ib):
    """Views of the buffers in the order of :func:`buffer_layout`: ``(ctrl, state, ws)``.

    Parameters
    ----------
    fb : float64 array
        The float buffer (:func:`avsc.control.buffers.pack` of :func:`buffer_layout`).
    ib : int64 array
        The int buffer: the table and the law's code.

    Returns
    -------
    tuple
        ``(ctrl, state, ws)``: the :class:`~avsc.control.bundles.ControllerModel`, the
        state views ``(xm, kappa_hat, dkappa, s, u_last, torque_limit, clock, X, tau)``
        and the :class:`~avsc.control.step.ControllerWork`, all views of ``fb``.
    """
    ref_model = f1(fb, ib, 9)
    law = Law(i1(ib, 10)[0], f1(fb, ib, 2), f2(fb, ib, 3), f1(fb, ib, 4), ref_model)
    ctrl = ControllerModel(law, Geometry(f1(fb, ib, 0), f1(fb, ib, 1)), f2(fb, ib, 5), f1(fb, ib, 6), f2(fb, ib, 7),
                           f1(fb, ib, 8), ref_model)
    st = (f1(fb, ib, 11), f1(fb, ib, 12), f1(fb, ib, 13), f1(fb, ib, 14), f1(fb, ib, 15), f1(fb, ib, 16),
          f1(fb, ib, 17), f1(fb, ib, 18), f1(fb, ib, 19))
    i = 20
    ws_head = (f1(fb, ib, i), f1(fb, ib, i + 1), f1(fb, ib, i + 2), f2(fb, ib, i + 3), f2(fb, ib, i + 4),
               f1(fb, ib, i + 5), f1(fb, ib, i + 6), f1(fb, ib, i + 7), f1(fb, ib, i + 8), f1(fb, ib, i + 9),
               f1(fb, ib, i + 10), f1(fb, ib, i + 11), f2(fb, ib, i + 12))
    i += 13
    ext = ExtendedWork(
        f2(fb, ib, i), f2(fb, ib, i + 1), f3(fb, ib, i + 2), f2(fb, ib, i + 3), f3(fb, ib, i + 4), f1(fb, ib, i + 5),
        f1(fb, ib, i + 6), f2(fb, ib, i + 7), f3(fb, ib, i + 8), f1(fb, ib, i + 9), f1(fb, ib, i + 10),
        f1(fb, ib, i + 11), f2(fb, ib, i + 12), f2(fb, ib, i + 13), f1(fb, ib, i + 14), f2(fb, ib, i + 15),
    )
    i += 16
    ref = ReferenceWork(
        f1(fb, ib, i), f1(fb, ib, i + 1), f1(fb, ib, i + 2), f1(fb, ib, i + 3), f1(fb, ib, i + 4), f1(fb, ib, i + 5),
        f1(fb, ib, i + 6), f1(fb, ib, i + 7), f1(fb, ib, i + 8), f1(fb, ib, i + 9),
    )
    ws = ControllerWork(*ws_head, ext, ref)
    return ctrl, st, ws


def check_layout(fb, ib, layout) -> None:
    """Raise if a carved view is not where :func:`buffer_layout` put it, with its shape.

    Guards :func:`carve` (written field by field) against a workspace that changed.

    Parameters
    ----------
    fb, ib : arrays
        The controller's buffers (:func:`avsc.control.buffers.pack`).
    layout : list of (str, tuple, str)
        From :func:`buffer_layout`.

    Raises
    ------
    RuntimeError
        If the number of carved views differs from the layout's, or a view has another
        shape or start than its layout entry.
    """
    ctrl, st, ws = carve(fb, ib)
    # the law's code is read as a scalar
    carved = [ctrl.geometry.L, ctrl.geometry.crit, ctrl.law.params, ctrl.law.est_dyn, ctrl.law.est_aux,
              ctrl.obs_rows, ctrl.obs_rad, ctrl.obs_mask, ctrl.path, ctrl.ref_model, None, *st, *flat(ws)]
    check(fb, ib, layout, carved, "controller buffer")


@njit(cache=True, inline="always")
def _all_finite(a):
    for v in a.ravel():
        if not np.isfinite(v):
            return False
    return True


@njit(cache=True, inline="always")
def non_finite_input(q, dq, opos, ovel):
    """0 when the measurements are all finite, else 1-4: the first of ``q, dq, opos, ovel`` that is not.

    Parameters
    ----------
    q, dq : (n,) float arrays
        Measured joint angles [rad] and rates [rad/s].
    opos, ovel : (m, d) float arrays
        Measured obstacle centres [m] and velocities [m/s] (d = 2 planar, 3 spatial).
    """
    if not _all_finite(q):
        return 1
    if not _all_finite(dq):
        return 2
    if not _all_finite(opos):
        return 3
    if not _all_finite(ovel):
        return 4
    return 0


@njit(cache=True, inline="always")
def substeps(dt, T):
    """``(count, h)``: a gap of ``dt > 0`` [s] since the last call, integrated in ``count`` steps of ``h`` [s].

    One period when ``dt`` is ``T`` to within :data:`PERIOD_SNAP`; otherwise the fewest
    steps of at most about ``T``.

    Parameters
    ----------
    dt : float
        Time since the last call [s].
    T : float
        Nominal control period [s].
    """
    if abs(dt - T) <= PERIOD_SNAP * T:
        return 1, T
    nsub = max(1, int(math.ceil(dt / T - PERIOD_SNAP)))
    return nsub, dt / nsub


@njit(cache=True)
def controller_step(fb, ib, t, q, dq, opos, ovel):
    """One control period of :class:`avsc.Controller`; allocates nothing.

    Parameters
    ----------
    fb : float64 array
        The controller's inputs, state and scratch arrays (:func:`buffer_layout`),
        updated in place; the state is ``xm, kappa_hat, dkappa, s, u_last`` and
        ``clock = [t_prev, T, n_held]``; ``ws.r`` holds ``r(t_prev)`` on entry.
    ib : int64 array
        The table of the layout (:func:`avsc.control.buffers.pack`) and the law's code.
    t : float
        Sampling time [s], not before ``clock[0]`` (checked by the caller).
    q, dq : (n,) float arrays
        Measured joint positions [rad] and rates [rad/s].
    opos, ovel : (m, 2) float arrays
        Measured obstacle centres [m] and velocities [m/s].

    Returns
    -------
    int
        0 ok, the torque [N m] to hold until the next call is in ``tau``; 1-4 a
        non-finite ``q, dq, opos, ovel`` (nothing changed); 5 the law gave a
        non-finite value: ``tau`` is the last finite torque and the rates are zeroed.
    """
    fb, ib, q, dq, opos, ovel = borrowed(fb), borrowed(ib), borrowed(q), borrowed(dq), borrowed(opos), borrowed(ovel)
    n = q.shape[0]
    ctrl, st, ws = carve(fb, ib)
    xm, kappa, dkappa, s, u_last, tlim, clock, X, tau = st
    bad = non_finite_input(q, dq, opos, ovel)
    if bad:
        return bad
    path = ctrl.path
    ref_model = ctrl.ref_model
    t_prev = clock[0]
    T = clock[1]
    dt = t - t_prev
    if dt > 0.0:
        nsub, h = substeps(dt, T)
        for i in range(nsub):
            ti = t_prev + i * h
            if i > 0:
                reference_input_ws(path, ref_model, ti, ws.r, ws.Xd, ws.dXd, ws.ddXd)
            advance_ws(path, ref_model, ti, h, xm, kappa, dkappa, ws.r, ws.ref)
    sense_ws(ctrl, t, q, dq, opos, ovel, X, ws)
    u = ws.u
    law_ws(ctrl, t, q, dq, opos, ovel, xm, kappa, u, dkappa, s, ws)
    status = 0
    if not (_all_finite(u) and _all_finite(dkappa)):
        status = 5
        clock[2] += 1.0
        for g in range(8):
            dkappa[g] = 0.0
        for i in range(n):
            u[i] = u_last[i]
    for i in range(n):
        u_last[i] = u[i]
        lim = tlim[i]
        v = u[i]
        if v > lim:
            v = lim
        elif v < -lim:
            v = -lim
        tau[i] = v
    clock[0] = t
    return status


@njit(cache=True)
@ARM
def measured_xm(L, q, dq, opos, ovel, orad, omask, crit):
    """``[X; Xdot]`` (2n,) from measurements (eqs. 1-3): the reference model's start on the measured state.

    Parameters
    ----------
    q, dq : (n,) float arrays
        Measured joint angles [rad] and rates [rad/s].
    opos, ovel : (m, 2) float arrays
        Measured obstacle centres [m] and velocities [m/s].
    omask : (m, n) float array
        1 where a link is checked against an obstacle, 0 where not.
    crit : (5,) or (3,) float array
        Packed criterion of eq. (3) (:class:`avsc.control.bundles.Geometry`).

    Returns
    -------
    (2n,) float array
        ``[X; Xdot]`` with ``X = [x; h]`` (eqs. 1-2) and ``Xdot = [J dq; hdot]``.
    """
    n = q.shape[0]
    X = np.empty(n)
    Xdot = np.empty(n)
    extended_state_into(L, q, dq, opos, ovel, orad, omask, crit, X, Xdot, np.empty((n, n)), np.empty((opos.shape[0], n)))
    xm = np.empty(2 * n)
    xm[:n] = X
    xm[n:] = Xdot
    return xm

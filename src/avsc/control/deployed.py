"""The compiled step of :class:`avsc.Controller` and the layout of its single buffer.

:func:`controller_step` runs the shared kernels of :mod:`avsc.control.step` (the
same as :func:`avsc.simulate`) on views of one preallocated float buffer, so that a
call from Python passes a few arrays and allocates nothing (numba unboxes every
array argument on every call: one buffer keeps that cost small).

The layout (:func:`buffer_layout`) is derived from the arrays themselves: the
controller's model (:class:`~avsc.control.bundles.ControllerModel`) from the arrays
given, the scratch arrays from :func:`~avsc.control.step.controller_workspace`
itself, so a change of a workspace's shapes follows without an edit here; a change
of its fields fails to compile :func:`_carve`, and :func:`check_layout` checks at
construction that every carved view has the constructor's shape.  See
:mod:`avsc.deploy.controller` for the semantics.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .borrow import borrowed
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


def _leaves(prefix: str, tup) -> list[tuple[str, tuple]]:
    """``(name, shape)`` of every array of a (nested) NamedTuple, in field order."""
    out = []
    for name in tup._fields:
        v = getattr(tup, name)
        if isinstance(v, tuple):
            out += _leaves(f"{prefix}{name}.", v)
        else:
            out.append((prefix + name, tuple(v.shape)))
    return out


def buffer_layout(n: int, m: int, model: dict) -> list[tuple[str, tuple]]:
    """The arrays of a :class:`Controller`'s buffer, in order: ``(name, shape)``.

    Parameters
    ----------
    n, m : int
        Joints and obstacles.
    model : dict
        The arrays of :data:`MODEL_FIELDS` (their shapes are taken as given).
    """
    head = [(k, tuple(np.shape(model[k]))) for k in MODEL_FIELDS]
    state = [("xm", (2 * n,)), ("kappa_hat", (8,)), ("dkappa", (8,)), ("s", (n,)), ("u_last", (n,)),
             ("torque_limit", (n,)), ("clock", (3,)), ("X", (n,)), ("tau", (n,))]
    return head + state + _leaves("ws.", controller_workspace(n, m))


def pack_layout(layout) -> tuple[np.ndarray, np.ndarray]:
    """Offsets (k + 1,) and shapes (k, 3) (padded with 1) of a layout, as int64 arrays.

    Parameters
    ----------
    layout : list of (str, tuple)
        ``(name, shape)`` of the ``k`` arrays of the buffer (:func:`buffer_layout`).

    Returns
    -------
    offs : (k + 1,) int64 array
        Start of each array in the buffer (in floats), then the buffer's total size.
    shp : (k, 3) int64 array
        Each array's shape, padded with 1 to three entries.
    """
    sizes = [int(np.prod(shape)) for _, shape in layout]
    offs = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    shp = np.ones((len(layout), 3), dtype=np.int64)
    for i, (_, shape) in enumerate(layout):
        shp[i, : len(shape)] = shape
    return offs, shp


@njit(cache=True, inline="always")
def _v1(buf, offs, i):
    return buf[offs[i]:offs[i + 1]]


@njit(cache=True, inline="always")
def _v2(buf, offs, shp, i):
    return buf[offs[i]:offs[i + 1]].reshape((shp[i, 0], shp[i, 1]))


@njit(cache=True, inline="always")
def _v3(buf, offs, shp, i):
    return buf[offs[i]:offs[i + 1]].reshape((shp[i, 0], shp[i, 1], shp[i, 2]))


@njit(cache=True, inline="always")
def _carve(buf, offs, shp, code):
    """Views of ``buf`` in the order of :func:`buffer_layout`: ``(ctrl, state, ws)``."""
    ref_model = _v1(buf, offs, 9)
    law = Law(code, _v1(buf, offs, 2), _v2(buf, offs, shp, 3), _v1(buf, offs, 4), ref_model)
    ctrl = ControllerModel(law, Geometry(_v1(buf, offs, 0), _v1(buf, offs, 1)), _v2(buf, offs, shp, 5),
                           _v1(buf, offs, 6), _v2(buf, offs, shp, 7), _v1(buf, offs, 8), ref_model)
    st = (_v1(buf, offs, 10), _v1(buf, offs, 11), _v1(buf, offs, 12), _v1(buf, offs, 13), _v1(buf, offs, 14),
          _v1(buf, offs, 15), _v1(buf, offs, 16), _v1(buf, offs, 17), _v1(buf, offs, 18))
    i = 19
    ws_head = (_v1(buf, offs, i), _v1(buf, offs, i + 1), _v1(buf, offs, i + 2), _v2(buf, offs, shp, i + 3),
               _v2(buf, offs, shp, i + 4), _v1(buf, offs, i + 5), _v1(buf, offs, i + 6), _v1(buf, offs, i + 7),
               _v1(buf, offs, i + 8), _v1(buf, offs, i + 9), _v1(buf, offs, i + 10), _v1(buf, offs, i + 11),
               _v2(buf, offs, shp, i + 12))
    i += 13
    ext = ExtendedWork(
        _v2(buf, offs, shp, i), _v2(buf, offs, shp, i + 1), _v3(buf, offs, shp, i + 2), _v2(buf, offs, shp, i + 3),
        _v3(buf, offs, shp, i + 4), _v1(buf, offs, i + 5), _v1(buf, offs, i + 6), _v2(buf, offs, shp, i + 7),
        _v3(buf, offs, shp, i + 8), _v1(buf, offs, i + 9), _v1(buf, offs, i + 10), _v1(buf, offs, i + 11),
        _v2(buf, offs, shp, i + 12), _v2(buf, offs, shp, i + 13), _v1(buf, offs, i + 14), _v2(buf, offs, shp, i + 15),
    )
    i += 16
    ref = ReferenceWork(
        _v1(buf, offs, i), _v1(buf, offs, i + 1), _v1(buf, offs, i + 2), _v1(buf, offs, i + 3), _v1(buf, offs, i + 4),
        _v1(buf, offs, i + 5), _v1(buf, offs, i + 6), _v1(buf, offs, i + 7), _v1(buf, offs, i + 8),
        _v1(buf, offs, i + 9),
    )
    ws = ControllerWork(*ws_head, ext, ref)
    return ctrl, st, ws


@njit(cache=True)
@ARM
def carve(buf, offs, shp, code):
    """:func:`_carve` callable from Python (for :func:`check_layout`).

    Parameters
    ----------
    buf : (offs[-1],) float array
        The controller's buffer (:func:`buffer_layout`).
    offs, shp : int64 arrays
        Offsets (k + 1,) and shapes (k, 3) of its arrays (:func:`pack_layout`).

    Returns
    -------
    tuple
        ``(ctrl, state, ws)``: the :class:`~avsc.control.bundles.ControllerModel`, the
        state views ``(xm, kappa_hat, dkappa, s, u_last, torque_limit, clock, X, tau)``
        and the :class:`~avsc.control.step.ControllerWork`, all views of ``buf``.
    """
    return _carve(buf, offs, shp, code)


@ARM
def check_layout(buf, offs, shp, code, layout) -> None:
    """Raise if a carved view is not where :func:`buffer_layout` put it, with its shape.

    Guards :func:`_carve` (written field by field) against a workspace that changed.

    Parameters
    ----------
    buf : (offs[-1],) float array
        The controller's buffer.
    offs, shp : int64 arrays
        Offsets (k + 1,) and shapes (k, 3) of its arrays (:func:`pack_layout`).
    layout : list of (str, tuple)
        ``(name, shape)`` of the ``k`` arrays (:func:`buffer_layout`).

    Raises
    ------
    RuntimeError
        If the number of carved views differs from the layout's, or a view has another
        shape or start than its layout entry.
    """
    ctrl, st, ws = carve(buf, offs, shp, code)
    views = [ctrl.geometry.L, ctrl.geometry.crit, ctrl.law.params, ctrl.law.est_dyn, ctrl.law.est_aux, ctrl.obs_rows,
             ctrl.obs_rad, ctrl.obs_mask, ctrl.path, ctrl.ref_model, *st]
    views += [a for a in _flat(ws)]
    if len(views) != len(layout):
        raise RuntimeError(f"controller buffer: {len(views)} carved arrays for {len(layout)} in the layout")
    base = buf.__array_interface__["data"][0]
    for (name, shape), a, o in zip(layout, views, offs[:-1]):
        if tuple(a.shape) != tuple(shape) or (a.size and a.__array_interface__["data"][0] != base + 8 * int(o)):
            raise RuntimeError(f"controller buffer: {name} carved as {a.shape}, laid out as {shape}")


def _flat(tup):
    for v in tup:
        if isinstance(v, tuple):
            yield from _flat(v)
        else:
            yield v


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
@ARM
def controller_step(buf, offs, shp, code, t, q, dq, opos, ovel):
    """One control period of :class:`avsc.Controller`; allocates nothing.

    Parameters
    ----------
    buf : float array
        The controller's inputs, state and scratch arrays (:func:`buffer_layout`),
        updated in place; the state is ``xm, kappa_hat, dkappa, s, u_last`` and
        ``clock = [t_prev, T, n_held]``; ``ws.r`` holds ``r(t_prev)`` on entry.
    offs, shp : int arrays
        Offsets and shapes of the arrays in ``buf`` (:func:`pack_layout`).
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
    buf, offs, shp, q = borrowed(buf), borrowed(offs), borrowed(shp), borrowed(q)
    dq, opos, ovel = borrowed(dq), borrowed(opos), borrowed(ovel)
    n = q.shape[0]
    ctrl, st, ws = _carve(buf, offs, shp, code)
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

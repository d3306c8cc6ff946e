"""The compiled step of :class:`avsc.Controller` on a spatial arm, and the layout of its two buffers.

:func:`spatial_controller_step` runs the kernels of :mod:`avsc.control.spatial_step` (the same
as :func:`avsc.simulate` on a spatial scene) on views of one preallocated float buffer and one
int64 buffer (:mod:`avsc.control.buffers`), so that a call from Python passes six arrays and
allocates nothing (numba unboxes every array argument on every call: the arm's geometry, the
kinematics and criterion scratch are about 60 arrays, which would cost tens of microseconds a
call).

The layout (:func:`spatial_layout`) is derived from the arrays themselves: the workspaces from
their constructors (:func:`~avsc.robot.spatial_step.new_work`,
:func:`~avsc.control.spatial_criterion.new_criterion_work`,
:func:`~avsc.control.spatial_step.new_ctl_work`), so a change of their shapes follows without
an edit here; a change of their fields fails to compile :func:`carve_spatial`, and
:func:`check_spatial_layout` checks at construction that every carved view is where the layout
put it, with its shape.  See :mod:`avsc.deploy.controller` for the semantics.
"""
from __future__ import annotations

import numpy as np
from numba import carray, njit

from ..robot.spatial import SpatialKin
from ..robot.spatial_step import SpatialWork, new_work
from .native import address_to_voidptr
from .borrow import borrowed
from .buffers import check, f1, f2, f3, flat, i1, leaves
from .deployed import _all_finite, non_finite_input, substeps
from .spatial_criterion import CriterionWork, new_criterion_work
from .spatial_osc import OscWork
from .qp_damper import DamperWork
from .qp_solver import QpWork
from .spatial_step import SpatialCtlWork, new_ctl_work, spatial_advance, spatial_control_step
from .reference import reference_input_ws

HEAD = [("kin." + f, "i" if f == "cap_link" else "f") for f in SpatialKin._fields] + [
    ("cp", "f"), ("crit", "f"), ("q_c", "f"), ("q_w", "f"), ("obs_rad", "f"), ("omask", "f"), ("path", "f"),
    ("ref_model", "f"), ("R_ref", "f"), ("tau_max", "f"), ("obs_rows", "f"),
    ("est.gains", "f"), ("est.rowadr", "i"), ("est.rownnz", "i"), ("est.colind", "i"), ("est.ptr", "i"),
    ("law", "i"),
    ("xm", "f"), ("kappa_hat", "f"), ("dkappa", "f"), ("u_last", "f"), ("clock", "f"), ("tau", "f"), ("rws", "f"),
]
"""The buffers' fixed entries, in order: the controller's model, then its state (``clock = [t_prev, T, n_held]``)."""
I_SW = len(HEAD)
I_CW = I_SW + len(SpatialWork._fields)
I_CS = I_CW + len(CriterionWork._fields)
I_OSC = I_CS + len(SpatialCtlWork._fields) - 2
I_QP = I_OSC + len(OscWork._fields)
I_END = I_QP + len(DamperWork._fields) - 1 + len(QpWork._fields)


def spatial_layout(model: dict, n: int, m: int) -> list[tuple[str, tuple, str]]:
    """``(name, shape, kind)`` of every array of a spatial controller's buffers, in order.

    Parameters
    ----------
    model : dict
        The arrays of the names of :data:`HEAD` (their shapes are taken as given), ``kin`` a
        :class:`~avsc.robot.spatial.SpatialKin`.
    n, m : int
        Joints and obstacles.

    Returns
    -------
    list of (str, tuple, str)
        Name, shape and kind (``"f"`` float64, ``"i"`` int64).
    """
    kin = model["kin"]
    out = []
    for name, kind in HEAD:
        a = getattr(kin, name[4:]) if name.startswith("kin.") else model[name]
        out.append((name, tuple(np.shape(a)), kind))
    c = kin.cap_link.shape[0]
    for prefix, ws in (("sw.", new_work(kin)), ("cw.", new_criterion_work(n, m, c)), ("cs.", new_ctl_work(n, m, c))):
        out += leaves(prefix, ws)
    return out


@njit(cache=True, inline="always")
def carve_spatial(fb, ib):
    """Views of the buffers in the order of :func:`spatial_layout`.

    Parameters
    ----------
    fb : float64 array
        The float buffer (:func:`avsc.control.buffers.pack`).
    ib : int64 array
        The int buffer with its table.

    Returns
    -------
    tuple
        ``(kin, model, law, state, est, sw, cw, cs)``, all views of the buffers (``est``'s
        MuJoCo arrays are views of the estimated model's data).
    """
    kin = SpatialKin(f2(fb, ib, 0), f3(fb, ib, 1), f2(fb, ib, 2), f2(fb, ib, 3), f1(fb, ib, 4), i1(ib, 5),
                     f2(fb, ib, 6), f2(fb, ib, 7), f1(fb, ib, 8))
    model = (f1(fb, ib, 9), f1(fb, ib, 10), f1(fb, ib, 11), f1(fb, ib, 12), f1(fb, ib, 13), f2(fb, ib, 14),
             f1(fb, ib, 15), f1(fb, ib, 16), f2(fb, ib, 17), f1(fb, ib, 18), f2(fb, ib, 19))
    gains, rowadr, rownnz, colind, ptr = f1(fb, ib, 20), i1(ib, 21), i1(ib, 22), i1(ib, 23), i1(ib, 24)
    law = i1(ib, 25)
    state = (f1(fb, ib, 26), f1(fb, ib, 27), f1(fb, ib, 28), f1(fb, ib, 29), f1(fb, ib, 30), f1(fb, ib, 31),
             f2(fb, ib, 32))
    n = rowadr.shape[0]
    est = (ptr[0], ptr[1], ptr[2], carray(address_to_voidptr(ptr[3]), (n,), np.float64),
           carray(address_to_voidptr(ptr[4]), (n,), np.float64),
           carray(address_to_voidptr(ptr[5]), (ptr[7],), np.float64),
           carray(address_to_voidptr(ptr[6]), (n,), np.float64), rowadr, rownnz, colind, gains,
           carray(address_to_voidptr(ptr[8]), (n,), np.float64))
    i = I_SW
    sw = SpatialWork(
        f3(fb, ib, i), f2(fb, ib, i + 1), f2(fb, ib, i + 2), f2(fb, ib, i + 3), f2(fb, ib, i + 4),
        f2(fb, ib, i + 5), f1(fb, ib, i + 6), f2(fb, ib, i + 7), f2(fb, ib, i + 8), f2(fb, ib, i + 9),
        f3(fb, ib, i + 10), f2(fb, ib, i + 11), f2(fb, ib, i + 12), f2(fb, ib, i + 13), f2(fb, ib, i + 14),
        f2(fb, ib, i + 15), f2(fb, ib, i + 16), f1(fb, ib, i + 17), f2(fb, ib, i + 18), f1(fb, ib, i + 19),
        f2(fb, ib, i + 20), f2(fb, ib, i + 21), f2(fb, ib, i + 22), f1(fb, ib, i + 23), i1(ib, i + 24),
        f2(fb, ib, i + 25), f2(fb, ib, i + 26), i1(ib, i + 27),
    )
    i = I_CW
    cw = CriterionWork(
        f1(fb, ib, i), f1(fb, ib, i + 1), f2(fb, ib, i + 2), f3(fb, ib, i + 3), f2(fb, ib, i + 4),
        f1(fb, ib, i + 5), f2(fb, ib, i + 6), f3(fb, ib, i + 7), f2(fb, ib, i + 8), f2(fb, ib, i + 9),
        f1(fb, ib, i + 10), f2(fb, ib, i + 11), f2(fb, ib, i + 12), f1(fb, ib, i + 13),
    )
    i = I_OSC
    osc = OscWork(
        f2(fb, ib, i), f2(fb, ib, i + 1), f2(fb, ib, i + 2), f2(fb, ib, i + 3), f1(fb, ib, i + 4),
        f1(fb, ib, i + 5), f1(fb, ib, i + 6), f1(fb, ib, i + 7), f1(fb, ib, i + 8), f2(fb, ib, i + 9),
        f1(fb, ib, i + 10), f2(fb, ib, i + 11), f1(fb, ib, i + 12),
    )
    i = I_QP
    qp = DamperWork(
        f2(fb, ib, i), f1(fb, ib, i + 1), f2(fb, ib, i + 2), f1(fb, ib, i + 3), f1(fb, ib, i + 4),
        f1(fb, ib, i + 5), f1(fb, ib, i + 6),
        QpWork(f2(fb, ib, i + 7), f2(fb, ib, i + 8), f2(fb, ib, i + 9), f2(fb, ib, i + 10), f1(fb, ib, i + 11),
               f1(fb, ib, i + 12), f1(fb, ib, i + 13), f1(fb, ib, i + 14), f1(fb, ib, i + 15), i1(ib, i + 16)),
    )
    i = I_CS
    cs = SpatialCtlWork(
        f1(fb, ib, i), f2(fb, ib, i + 1), f1(fb, ib, i + 2), f1(fb, ib, i + 3), f1(fb, ib, i + 4),
        f1(fb, ib, i + 5), f1(fb, ib, i + 6), f1(fb, ib, i + 7), f1(fb, ib, i + 8), f1(fb, ib, i + 9),
        f2(fb, ib, i + 10), f1(fb, ib, i + 11), f1(fb, ib, i + 12), f1(fb, ib, i + 13), f1(fb, ib, i + 14),
        f1(fb, ib, i + 15), f2(fb, ib, i + 16), f2(fb, ib, i + 17), f2(fb, ib, i + 18), f2(fb, ib, i + 19),
        f2(fb, ib, i + 20), f2(fb, ib, i + 21), f1(fb, ib, i + 22), f1(fb, ib, i + 23), f1(fb, ib, i + 24),
        f1(fb, ib, i + 25), osc, qp,
    )
    return kin, model, law, state, est, sw, cw, cs


def check_spatial_layout(fb, ib, layout) -> None:
    """Raise if a carved view is not where :func:`spatial_layout` put it, with its shape.

    Guards :func:`carve_spatial` (written field by field) against a workspace that changed.

    Parameters
    ----------
    fb, ib : arrays
        The buffers (:func:`avsc.control.buffers.pack`), the estimated model's addresses in ``est.ptr``.
    layout : list of (str, tuple, str)
        From :func:`spatial_layout`.

    Raises
    ------
    RuntimeError
        If the number of carved views differs from the layout's, or a view has another shape
        or start than its layout entry.
    """
    kin, model, law, state, est, sw, cw, cs = carve_spatial(fb, ib)
    # est.ptr is read as scalars; then the workspaces, osc and qp (with its solver's scratch) inside cs
    carved = [*kin, *model, est[10], est[7], est[8], est[9], None, law, *state, *flat((sw, cw, cs))]
    if I_END != len(layout):
        raise RuntimeError(f"spatial controller buffer: {I_END} carved arrays for {len(layout)} in the layout")
    check(fb, ib, layout, carved, "spatial controller buffer")


@njit(cache=True)
def spatial_controller_step(fb, ib, t, q, dq, opos, ovel):
    """One control period of :class:`avsc.Controller` on a spatial arm; allocates nothing.

    Parameters
    ----------
    fb : float64 array
        The controller's float inputs, state and scratch (:func:`spatial_layout`), updated in
        place; the state is ``xm, kappa_hat, dkappa, u_last`` and ``clock = [t_prev, T, n_held]``;
        ``cs.r`` holds ``r(t_prev)`` on entry.
    ib : int64 array
        The table of the layout and the int arrays (capsule links, OSC's sparsity pattern and
        the addresses of its estimated model).
    t : float
        Sampling time [s], not before ``clock[0]`` (checked by the caller).
    q, dq : (n,) float arrays
        Measured joint angles [rad] and rates [rad/s].
    opos, ovel : (m, 3) float arrays
        Measured sphere centres [m] and velocities [m/s].

    Returns
    -------
    int
        0 ok, the torque [N m] to hold until the next call is in ``tau``; 1-4 a non-finite
        ``q, dq, opos, ovel`` (nothing changed); 5 the law gave a non-finite value: ``tau`` is
        the last finite torque and the rates are zeroed.
    """
    fb, ib, q, dq, opos, ovel = borrowed(fb), borrowed(ib), borrowed(q), borrowed(dq), borrowed(opos), borrowed(ovel)
    bad = non_finite_input(q, dq, opos, ovel)
    if bad:
        return bad
    kin, model, law, state, est, sw, cw, cs = carve_spatial(fb, ib)
    cp, crit, q_c, q_w, obs_rad, omask, path, ref_model, R_ref, tau_max, _rows = model
    xm, kappa, dkappa, u_last, clock, tau, rws = state
    n = q.shape[0]
    t_prev = clock[0]
    T = clock[1]
    dt = t - t_prev
    if dt > 0.0:
        nsub, h = substeps(dt, T)
        for i in range(nsub):
            ti = t_prev + i * h
            if i > 0:
                reference_input_ws(path, ref_model, ti, cs.r, cs.Xd, cs.dXd, cs.ddXd)
            spatial_advance(path, ref_model, ti, h, xm, kappa, dkappa, cs.r, rws)
    finite = spatial_control_step(law[0], kin, cp, crit, q_c, q_w, obs_rad, omask, path, ref_model, R_ref, tau_max,
                                  est, t, q, dq, opos, ovel, xm, kappa, sw, cw, cs)
    u = cs.u
    status = 0
    if not (finite and _all_finite(u) and _all_finite(cs.dkappa)):
        status = 5
        clock[2] += 1.0
        for g in range(8):
            dkappa[g] = 0.0
        for i in range(n):
            tau[i] = u_last[i]
    else:
        for g in range(8):
            dkappa[g] = cs.dkappa[g]
        for i in range(n):
            u_last[i] = u[i]
            tau[i] = u[i]
    clock[0] = t
    return status

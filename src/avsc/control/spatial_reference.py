"""The desired pose and the reference model (eq. 8) of a spatial arm.

The extended coordinates are ``X = [p (3); r (3); h (k)]``: the end-effector position
[m], its orientation error as a rotation vector ``log(R_e R_ref^T)`` [rad] about the
fixed reference orientation ``R_ref`` (the start orientation), and the null-space
coordinates.  The desired orientation is constant (``r_d = 0``) and ``h_d = 0`` (eq. 50).

Desired position, packed in a row of 9 floats ``[kind, cx, cy, cz, ax, ay, az, f, phase]``
(the planar paths of :mod:`avsc.control.reference` with a third coordinate that follows
the first one's formula):

* ``eight`` (code 0): ``p_d = c + (ax sin(2wt + ph), ay cos(wt + ph), az sin(2wt + ph))``,
  ``w = 2 pi f``: a figure eight in the plane spanned by ``(ax, 0, az)`` and ``y``;
* ``circle`` (code 1): ``p_d = c + (ax cos(wt + ph), ay sin(wt + ph), az cos(wt + ph))``.

The reference model ``Xm'' = a1 Xm + a2 Xm' + b r`` with ``r = (Xd'' - a1 Xd - a2 Xd') / b``
(so that ``Xm = Xd`` solves it) is advanced by RK4 over each control period, exactly as
on the planar arms.

The kernels allocate nothing and are compiled without numba's runtime (``_nrt=False``,
no reference counting; :mod:`avsc.robot.spatial_step`).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .reference import PATHS, model_rk4_into
from .._glossary import ARM


def pack_path(ref) -> np.ndarray:
    """The row (9,) of a validated :class:`avsc.scenario.Reference` with 3-entry ``center``/``amplitude``.

    Parameters
    ----------
    ref : avsc.scenario.Reference
        A validated reference: ``path`` (``eight`` or ``circle``), ``center`` (3,) [m],
        ``amplitude`` (3,) [m], ``frequency`` [Hz], ``phase`` [rad].

    Returns
    -------
    (9,) float array
        ``[kind, cx, cy, cz, ax, ay, az, f, phase]`` (module docstring).
    """
    return np.array([PATHS[ref.path], *ref.center, *ref.amplitude, ref.frequency, ref.phase])


@njit(cache=True, _nrt=False)
@ARM
def desired_pose_into(path, t, Xd, dXd, ddXd):
    """Desired extended position, velocity and acceleration (n,) at ``t`` [s]; zero beyond the position.

    Parameters
    ----------
    path : (9,) float array
        The packed desired position (:func:`pack_path`).
    Xd, dXd, ddXd : (n,) float arrays, out
        ``Xd`` [m, rad], ``Xd'`` and ``Xd''``: the position in entries 0-2, the orientation
        (``r_d = 0``) and null-space coordinates (``h_d = 0``, eq. 50) zero.
    """
    for i in range(Xd.shape[0]):
        Xd[i] = 0.0
        dXd[i] = 0.0
        ddXd[i] = 0.0
    w = 2.0 * np.pi * path[7]
    ph = path[8]
    if int(path[0]) == 0:
        a, b = 2.0 * w * t + ph, w * t + ph
        for i in (0, 2):
            Xd[i] = path[1 + i] + path[4 + i] * np.sin(a)
            dXd[i] = path[4 + i] * 2.0 * w * np.cos(a)
            ddXd[i] = -path[4 + i] * 4.0 * w * w * np.sin(a)
        Xd[1] = path[2] + path[5] * np.cos(b)
        dXd[1] = -path[5] * w * np.sin(b)
        ddXd[1] = -path[5] * w * w * np.cos(b)
    else:
        a = w * t + ph
        for i in (0, 2):
            Xd[i] = path[1 + i] + path[4 + i] * np.cos(a)
            dXd[i] = -path[4 + i] * w * np.sin(a)
            ddXd[i] = -path[4 + i] * w * w * np.cos(a)
        Xd[1] = path[2] + path[5] * np.sin(a)
        dXd[1] = path[5] * w * np.cos(a)
        ddXd[1] = -path[5] * w * w * np.sin(a)


@njit(cache=True, _nrt=False)
@ARM
def pose_input_into(path, model, t, r, Xd, dXd, ddXd):
    """``r(t) = (Xd'' - a1 Xd - a2 Xd') / b`` (n,) into ``r``; ``Xd, Xd', Xd''`` left in the scratch arrays.

    Parameters
    ----------
    path : (9,) float array
        The packed desired position (:func:`pack_path`).
    r : (n,) float array, out
        Reference input of eq. (8).
    Xd, dXd, ddXd : (n,) float arrays, out
        The desired ``Xd, Xd', Xd''`` at ``t`` (:func:`desired_pose_into`).
    """
    desired_pose_into(path, t, Xd, dXd, ddXd)
    for i in range(r.shape[0]):
        r[i] = (ddXd[i] - model[0] * Xd[i] - model[1] * dXd[i]) / model[2]


@njit(cache=True, _nrt=False)
@ARM
def pose_reference_step(path, model, t, dt, xm, r0, ws):
    """Advance ``xm = [Xm; Xm']`` (2n,) in place by one RK4 step of ``dt`` from ``t``, given ``r0 = r(t)``.

    ``ws`` is a (10, 2n) scratch array; ``r`` is evaluated exactly at ``t + dt/2`` and ``t + dt``.

    Parameters
    ----------
    path : (9,) float array
        The packed desired position (:func:`pack_path`).
    t, dt : float
        Start time and step [s].
    xm : (2n,) float array, in/out
        Reference-model state ``[Xm; Xm']``.
    r0 : (n,) float array
        Reference input ``r(t)``.
    ws : (10, 2n) float array
        Scratch rows.
    """
    n = r0.shape[0]
    rh, r1, Xd, dXd, ddXd = ws[0, :n], ws[1, :n], ws[2, :n], ws[3, :n], ws[4, :n]
    k1, k2, k3, k4, tmp = ws[5], ws[6], ws[7], ws[8], ws[9]
    pose_input_into(path, model, t + 0.5 * dt, rh, Xd, dXd, ddXd)
    pose_input_into(path, model, t + dt, r1, Xd, dXd, ddXd)
    model_rk4_into(model, dt, xm, r0, rh, r1, k1, k2, k3, k4, tmp)

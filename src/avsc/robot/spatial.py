"""Kinematics of a spatial serial arm of hinge joints (pose task, m = 6; position task: its first 3 rows).

Geometry only (frames, axes, capsules): no mass or inertia, so the controller
may use all of it.  The arrays come from :func:`avsc.robot.load.load_arm`.

Conventions
-----------
* ``n`` hinge joints.  Body ``i`` carries joint ``i``; before its joint moves,
  it sits at the fixed pose ``(T_pos[i], T_rot[i])`` in the frame of body
  ``i - 1`` (of the world for ``i = 0``); the end-effector frame sits at
  ``(T_pos[n], T_rot[n])`` in body ``n - 1``.  Joint ``i`` turns body ``i`` by
  ``q_i - q_ref_i`` about the unit axis ``j_axis[i]`` through the point
  ``j_pos[i]``, both in body ``i``'s frame (MuJoCo's hinge convention).
* Frames: ``R[i], p[i]`` (i < n) is body ``i`` in the world after its joint,
  ``R[n], p[n]`` the end effector; ``w[i]`` and ``o[i]`` are joint ``i``'s axis
  and anchor in the world.
* The pose task ``x = (p_e, r)`` [m, rad]: the end-effector position and the
  orientation error ``r = log(R_e R_ref^T)`` as a rotation vector (world
  frame) about a fixed reference orientation ``R_ref``.  Its Jacobian is
  ``J = [J_v; A(r) J_w]`` with the geometric Jacobian ``(J_v, J_w)`` and
  ``A(r) = J_l(r)^{-1}``, the inverse left Jacobian of SO(3), because
  ``d/dt log(E) = J_l(r)^{-1} w`` for ``E' = [w]x E``.  ``A`` is smooth for
  ``|r| < 2 pi``, but ``log`` itself is not differentiable at ``|r| = pi``
  (180 deg of orientation error), where ``r`` jumps: choose ``R_ref`` equal
  to the desired orientation so that the task stays near ``r = 0``.
* Derivatives in q are stored as in the planar module:
  ``dJ[i, :, j] = d J[:, j] / d q_i`` and ``dN[i] = d N / d q_i``.
* The null-space basis ``N`` and its derivative are in :mod:`avsc.robot.spatial_null`;
  :mod:`avsc.robot.spatial_step` computes everything a control step needs in one call.
* The kernels that allocate nothing are compiled without numba's runtime
  (``_nrt=False``: no reference counting, see :mod:`avsc.robot.spatial_step`); the
  ``*_into`` wrappers that allocate their scratch keep it.
"""
# Over 400 lines only with its numpydoc docstrings (every parameter documented, with units and
# shapes); its code is about 260 lines, which read as one piece.
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit
from .._glossary import SPATIAL


class SpatialKin(NamedTuple):
    """Geometry of a spatial arm of ``n`` hinge joints and ``c`` capsules, as plain arrays.

    Built by :func:`avsc.robot.load.load_arm`; see the module conventions for the
    frames.  Geometry only (no mass or inertia), so the controller may use all of it.

    Attributes
    ----------
    T_pos : (n+1, 3) float array
        Fixed position [m] of body ``i`` before its joint moves, in the frame of body
        ``i - 1`` (of the world for ``i = 0``); row ``n`` is the end-effector frame
        in body ``n - 1``.
    T_rot : (n+1, 3, 3) float array
        Fixed orientation (rotation matrix) that goes with ``T_pos``.
    j_pos : (n, 3) float array
        Point [m] on the axis of joint ``i``, in body ``i``'s frame.
    j_axis : (n, 3) float array
        Unit axis of joint ``i``, in body ``i``'s frame.
    q_ref : (n,) float array
        Joint angles [rad] at which every body sits at its pre-joint pose:
        joint ``i`` turns body ``i`` by ``q_i - q_ref_i``.
    cap_link : (c,) int array
        Body carrying capsule ``l``; ``-1`` is the fixed base, whose capsule ends
        are given in the world frame.
    cap_a : (c, 3) float array
        First end point [m] of each capsule's axis segment, in the frame of its body.
    cap_b : (c, 3) float array
        Second end point [m] of each capsule's axis segment, in the frame of its body.
    cap_r : (c,) float array
        Capsule radii [m].
    """

    T_pos: np.ndarray
    T_rot: np.ndarray
    j_pos: np.ndarray
    j_axis: np.ndarray
    q_ref: np.ndarray
    cap_link: np.ndarray
    cap_a: np.ndarray
    cap_b: np.ndarray
    cap_r: np.ndarray


@njit(cache=True, inline="always")
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True)
@SPATIAL
def frames_into(kin, q, R, p, w, o):
    """World frames of every body, the end effector, the joint axes and anchors.

    Compiled kernel; allocates two (3, 3) scratch arrays (:func:`frames_ws` allocates nothing).

    Parameters
    ----------
    R : (n+1, 3, 3) float64 array
        Output: ``R[i]`` is the orientation of body ``i`` after its joint (``i < n``),
        ``R[n]`` that of the end effector, in the world.
    p : (n+1, 3) float64 array
        Output: origins [m] of the same frames in the world.
    w : (n, 3) float64 array
        Output: unit axis of joint ``i`` in the world.
    o : (n, 3) float64 array
        Output: anchor [m] of joint ``i`` (its ``j_pos`` point) in the world.
    """
    frames_ws(kin, q, R, p, w, o, np.empty((3, 3)), np.empty((3, 3)))


@njit(cache=True, _nrt=False)
@SPATIAL
def frames_ws(kin, q, R, p, w, o, Rb, Rq):
    """:func:`frames_into` with caller-provided scratch, allocating nothing.

    Parameters
    ----------
    R : (n+1, 3, 3) float64 array
        Output: body orientations after their joints, then the end effector's (world).
    p : (n+1, 3) float64 array
        Output: origins [m] of the same frames (world).
    w : (n, 3) float64 array
        Output: unit joint axes (world).
    o : (n, 3) float64 array
        Output: joint anchors [m] (world).
    Rb : (3, 3) float64 array
        Scratch: the pre-joint orientation of the body being placed.
    Rq : (3, 3) float64 array
        Scratch: the rotation of its joint about ``j_axis`` by ``q_i - q_ref_i``.
    """
    n = q.shape[0]
    for i in range(n + 1):
        # pre-joint pose of body i (or of the end effector) from its parent's frame
        for a in range(3):
            s = kin.T_pos[i, a]
            if i > 0:
                s = p[i - 1, a]
                for c in range(3):
                    s += R[i - 1, a, c] * kin.T_pos[i, c]
            p[i, a] = s
            for b in range(3):
                if i > 0:
                    s = 0.0
                    for c in range(3):
                        s += R[i - 1, a, c] * kin.T_rot[i, c, b]
                else:
                    s = kin.T_rot[i, a, b]
                Rb[a, b] = s
        if i == n:
            for a in range(3):
                for b in range(3):
                    R[n, a, b] = Rb[a, b]
            break
        ux, uy, uz = kin.j_axis[i, 0], kin.j_axis[i, 1], kin.j_axis[i, 2]
        th = q[i] - kin.q_ref[i]
        c_, s_ = np.cos(th), np.sin(th)
        v = 1.0 - c_
        Rq[0, 0] = c_ + ux * ux * v
        Rq[0, 1] = ux * uy * v - uz * s_
        Rq[0, 2] = ux * uz * v + uy * s_
        Rq[1, 0] = uy * ux * v + uz * s_
        Rq[1, 1] = c_ + uy * uy * v
        Rq[1, 2] = uy * uz * v - ux * s_
        Rq[2, 0] = uz * ux * v - uy * s_
        Rq[2, 1] = uz * uy * v + ux * s_
        Rq[2, 2] = c_ + uz * uz * v
        for a in range(3):
            wa = 0.0
            oa = p[i, a]
            for c in range(3):
                wa += Rb[a, c] * kin.j_axis[i, c]
                oa += Rb[a, c] * kin.j_pos[i, c]
            w[i, a] = wa
            o[i, a] = oa
            for b in range(3):
                s = 0.0
                for c in range(3):
                    s += Rb[a, c] * Rq[c, b]
                R[i, a, b] = s
        for a in range(3):
            s = o[i, a]
            for c in range(3):
                s -= R[i, a, c] * kin.j_pos[i, c]
            p[i, a] = s


@njit(cache=True, _nrt=False)
def rotation_log(E, r):
    """Rotation vector ``r`` (3,) [rad] of the rotation matrix ``E`` (``norm(r) <= pi``).

    Parameters
    ----------
    E : (3, 3) float array
        A rotation matrix.
    r : (3,) float array
        Output: the rotation vector [rad].
    """
    vx = 0.5 * (E[2, 1] - E[1, 2])
    vy = 0.5 * (E[0, 2] - E[2, 0])
    vz = 0.5 * (E[1, 0] - E[0, 1])
    s = np.sqrt(vx * vx + vy * vy + vz * vz)
    c = 0.5 * (E[0, 0] + E[1, 1] + E[2, 2] - 1.0)
    th = np.arctan2(s, c)
    if c > -0.99:
        k = 1.0 + th * th / 6.0 if s < 1e-8 else th / s
        r[0], r[1], r[2] = k * vx, k * vy, k * vz
        return
    # near pi: the axis from the symmetric part (1 - cos) a a^T
    best, col = -1.0, 0
    for a in range(3):
        if E[a, a] > best:
            best, col = E[a, a], a
    ax0 = 0.5 * (E[0, col] + E[col, 0]) - (c if col == 0 else 0.0)
    ax1 = 0.5 * (E[1, col] + E[col, 1]) - (c if col == 1 else 0.0)
    ax2 = 0.5 * (E[2, col] + E[col, 2]) - (c if col == 2 else 0.0)
    nrm = np.sqrt(ax0 ** 2 + ax1 ** 2 + ax2 ** 2)
    sg = 1.0 if ax0 * vx + ax1 * vy + ax2 * vz >= 0.0 else -1.0
    r[0] = sg * th * ax0 / nrm
    r[1] = sg * th * ax1 / nrm
    r[2] = sg * th * ax2 / nrm


@njit(cache=True, inline="always")
def _jl_inv_coeffs(th):
    """``f(th) = 1/th^2 - (1 + cos th)/(2 th sin th)`` and ``g = f'(th)/th``."""
    if th < 0.1:
        t2 = th * th
        t4 = t2 * t2
        return (1.0 / 12.0 + t2 / 720.0 + t4 / 30240.0 + t4 * t2 / 1209600.0,
                1.0 / 360.0 + t2 / 7560.0 + t4 / 201600.0 + t4 * t2 / 5987520.0)
    s, c = np.sin(th), np.cos(th)
    f = 1.0 / (th * th) - (1.0 + c) / (2.0 * th * s)
    g = -2.0 / th ** 4 + (th + s) / (2.0 * th ** 3 * (1.0 - c))
    return f, g


@njit(cache=True, _nrt=False)
@SPATIAL
def jl_inv_into(r, A):
    """Inverse left Jacobian of SO(3), ``A = J_l(r)^{-1} = I - [r]x / 2 + f(|r|) [r]x^2``.

    ``f(t) = 1/t^2 - (1 + cos t) / (2 t sin t)`` (a Taylor series below
    ``|r| = 0.1``).  ``A`` maps the world angular velocity to the rate of the
    rotation vector: ``dr/dt = A(r) w``.  Smooth for ``|r| < 2 pi``.

    Parameters
    ----------
    A : (3, 3) float64 array
        Output: ``J_l(r)^{-1}`` (dimensionless).
    """
    th = np.sqrt(r[0] ** 2 + r[1] ** 2 + r[2] ** 2)
    f, _ = _jl_inv_coeffs(th)
    rr = r[0] ** 2 + r[1] ** 2 + r[2] ** 2
    for a in range(3):
        for b in range(3):
            A[a, b] = f * (r[a] * r[b] - (rr if a == b else 0.0)) + (1.0 if a == b else 0.0)
    A[0, 1] += 0.5 * r[2]
    A[1, 0] -= 0.5 * r[2]
    A[0, 2] -= 0.5 * r[1]
    A[2, 0] += 0.5 * r[1]
    A[1, 2] += 0.5 * r[0]
    A[2, 1] -= 0.5 * r[0]


@njit(cache=True, _nrt=False)
@SPATIAL
def jl_inv_dr_into(r, dA):
    """Derivative of :func:`jl_inv_into` in the rotation vector: ``dA[k] = dA / dr_k``.

    Parameters
    ----------
    dA : (3, 3, 3) float64 array
        Output: ``dA[k, a, b] = d A[a, b] / d r_k`` [1/rad].
    """
    th = np.sqrt(r[0] ** 2 + r[1] ** 2 + r[2] ** 2)
    f, g = _jl_inv_coeffs(th)
    rr = th * th
    for k in range(3):
        for a in range(3):
            for b in range(3):
                # [r]^2 = r r^T - |r|^2 I ; d/dr_k = e_k r^T + r e_k^T - 2 r_k I
                sq = r[a] * r[b] - (rr if a == b else 0.0)
                dsq = ((r[b] if a == k else 0.0) + (r[a] if b == k else 0.0)
                       - (2.0 * r[k] if a == b else 0.0))
                dA[k, a, b] = g * r[k] * sq + f * dsq
        # -[e_k]/2
        k1, k2 = (k + 1) % 3, (k + 2) % 3
        dA[k, k1, k2] += 0.5
        dA[k, k2, k1] -= 0.5


@njit(cache=True, _nrt=False)
@SPATIAL
def geometric_jacobian_into(pe, w, o, Jg):
    """Geometric Jacobian ``Jg = [J_v; J_w]`` of a point carried by the last body.

    ``J_v[:, j] = w_j x (pe - o_j)`` and ``J_w[:, j] = w_j``: joint ``j``'s
    contribution to the point's linear and the body's angular velocity (world frame).

    Parameters
    ----------
    w : (n, 3) float64 array
        Unit joint axes in the world (:func:`frames_into`).
    o : (n, 3) float64 array
        Joint anchors [m] in the world (:func:`frames_into`).
    Jg : (6, n) float64 array
        Output: rows 0-2 ``J_v`` [m/rad], rows 3-5 ``J_w`` [rad/rad].
    """
    n = w.shape[0]
    for j in range(n):
        cx, cy, cz = _cross(w[j, 0], w[j, 1], w[j, 2], pe[0] - o[j, 0], pe[1] - o[j, 1], pe[2] - o[j, 2])
        Jg[0, j], Jg[1, j], Jg[2, j] = cx, cy, cz
        Jg[3, j], Jg[4, j], Jg[5, j] = w[j, 0], w[j, 1], w[j, 2]


@njit(cache=True, _nrt=False)
@SPATIAL
def geometric_jacobian_dq_into(pe, w, o, dJg):
    """``dJg[i, :, j] = d Jg[:, j] / d q_i``, the q-derivative of :func:`geometric_jacobian_into`.

    For ``i < j`` joint ``i`` moves axis ``j``: ``d w_j = w_i x w_j`` and
    ``d v_j = (w_i x w_j) x (pe - o_j) + w_j x (w_i x (pe - o_j))``; for
    ``i >= j`` only the point moves: ``d v_j = w_j x (w_i x (pe - o_i))``, ``d w_j = 0``.

    Parameters
    ----------
    w : (n, 3) float64 array
        Unit joint axes in the world.
    o : (n, 3) float64 array
        Joint anchors [m] in the world.
    dJg : (n, 6, n) float64 array
        Output: rows 0-2 [m/rad^2], rows 3-5 [1/rad].
    """
    n = w.shape[0]
    for i in range(n):
        for j in range(n):
            if i < j:
                # d w_j = w_i x w_j ;  d v_j = (w_i x w_j) x (pe - o_j) + w_j x (w_i x (pe - o_j))
                ax, ay, az = _cross(w[i, 0], w[i, 1], w[i, 2], w[j, 0], w[j, 1], w[j, 2])
                dx, dy, dz = pe[0] - o[j, 0], pe[1] - o[j, 1], pe[2] - o[j, 2]
                bx, by, bz = _cross(ax, ay, az, dx, dy, dz)
                ux, uy, uz = _cross(w[i, 0], w[i, 1], w[i, 2], dx, dy, dz)
                cx, cy, cz = _cross(w[j, 0], w[j, 1], w[j, 2], ux, uy, uz)
                dJg[i, 0, j], dJg[i, 1, j], dJg[i, 2, j] = bx + cx, by + cy, bz + cz
                dJg[i, 3, j], dJg[i, 4, j], dJg[i, 5, j] = ax, ay, az
            else:
                # only the tip moves: d v_j = w_j x (w_i x (pe - o_i))
                ux, uy, uz = _cross(w[i, 0], w[i, 1], w[i, 2],
                                    pe[0] - o[i, 0], pe[1] - o[i, 1], pe[2] - o[i, 2])
                cx, cy, cz = _cross(w[j, 0], w[j, 1], w[j, 2], ux, uy, uz)
                dJg[i, 0, j], dJg[i, 1, j], dJg[i, 2, j] = cx, cy, cz
                dJg[i, 3, j] = 0.0
                dJg[i, 4, j] = 0.0
                dJg[i, 5, j] = 0.0


@njit(cache=True)
@SPATIAL
def pose_task_into(R, p, R_ref, Jg, x, J):
    """Pose task ``x`` and its analytic Jacobian ``J`` from the frames and ``Jg``.

    ``x = (p_e, r)`` with ``r = log(R_e R_ref^T)`` (:func:`rotation_log`) and
    ``J = [J_v; A(r) J_w]``, ``A = J_l(r)^{-1}`` (:func:`jl_inv_into`), so that
    ``dx/dt = J dq``.  Allocates its scratch (:func:`pose_task_ws` does not).

    Parameters
    ----------
    R : (n+1, 3, 3) float64 array
        Frame orientations from :func:`frames_into` (uses the end effector's ``R[n]``).
    R_ref : (3, 3) float64 array
        Fixed reference orientation of the orientation error.
    Jg : (6, n) float64 array
        Geometric Jacobian of the end effector (:func:`geometric_jacobian_into`).
    x : (6,) float64 array
        Output: end-effector position [m] then rotation vector ``r`` [rad] (world frame).
    J : (6, n) float64 array
        Output: ``dx/dq``, rows 0-2 [m/rad], rows 3-5 [rad/rad].
    """
    pose_task_ws(R, p, R_ref, Jg, x, J, np.empty((3, 3)), np.empty(3), np.empty((3, 3)))


@njit(cache=True, _nrt=False)
@SPATIAL
def pose_task_ws(R, p, R_ref, Jg, x, J, E, r, A):
    """:func:`pose_task_into` with caller-provided scratch, allocating nothing.

    Parameters
    ----------
    R : (n+1, 3, 3) float64 array
        Frame orientations from :func:`frames_into` (uses ``R[n]``).
    R_ref : (3, 3) float64 array
        Fixed reference orientation.
    x : (6,) float64 array
        Output: position [m] and rotation vector [rad] of the pose task.
    J : (6, n) float64 array
        Output: the task Jacobian ``[J_v; A(r) J_w]``.
    E : (3, 3) float64 array
        Scratch: the orientation error ``R_e R_ref^T``.
    r : (3,) float64 array
        Scratch: its rotation vector [rad] (a copy of ``x[3:]``).
    A : (3, 3) float64 array
        Output: ``A(r) = J_l(r)^{-1}``, which :func:`pose_task_dq_ws` takes.
    """
    n = Jg.shape[1]
    for a in range(3):
        x[a] = p[n, a]
        for b in range(3):
            s = 0.0
            for c in range(3):
                s += R[n, a, c] * R_ref[b, c]
            E[a, b] = s
    rotation_log(E, r)
    x[3], x[4], x[5] = r[0], r[1], r[2]
    jl_inv_into(r, A)
    for j in range(n):
        J[0, j], J[1, j], J[2, j] = Jg[0, j], Jg[1, j], Jg[2, j]
        for a in range(3):
            J[3 + a, j] = A[a, 0] * Jg[3, j] + A[a, 1] * Jg[4, j] + A[a, 2] * Jg[5, j]


@njit(cache=True)
@SPATIAL
def pose_task_dq_into(x, J, Jg, dJg, dJ):
    """Derivative of the pose-task Jacobian in ``q``: ``dJ[i, :, j] = d J[:, j] / d q_i``.

    Rows 0-2 are those of ``dJg``; rows 3-5 add the change of ``A(r)`` through
    ``dr/dq_i = J[3:, i]`` (see :func:`pose_task_dq_ws`).  Allocates its scratch.

    Parameters
    ----------
    x : (6,) float64 array
        Pose task from :func:`pose_task_into` (uses the rotation vector ``x[3:]``).
    J : (6, n) float64 array
        Task Jacobian from :func:`pose_task_into`.
    dJg : (n, 6, n) float64 array
        Its derivative (:func:`geometric_jacobian_dq_into`).
    dJ : (n, 6, n) float64 array
        Output: rows 0-2 [m/rad^2], rows 3-5 [1/rad].
    """
    n = J.shape[1]
    A = np.empty((3, 3))
    jl_inv_into(x[3:6], A)
    pose_task_dq_ws(x, J, Jg, dJg, dJ, A, np.empty((3, 3, 3)), np.empty((n, 3, 3)))


@njit(cache=True, _nrt=False)
@SPATIAL
def pose_task_dq_ws(x, J, Jg, dJg, dJ, A, dA, dAq):
    """:func:`pose_task_dq_into` given ``A = A(r)``, with caller-provided scratch.

    ``d(A J_w)[:, j] / dq_i = A dJ_w[:, j] / dq_i + (sum_k dA/dr_k J[3 + k, i]) J_w[:, j]``,
    with ``dr/dq_i = J[3:, i]``; ``dJ_w[:, j] / dq_i = 0`` for ``i >= j``.

    Parameters
    ----------
    J : (6, n) float64 array
        Task Jacobian from :func:`pose_task_ws`.
    dJg : (n, 6, n) float64 array
        Its derivative in ``q``.
    dJ : (n, 6, n) float64 array
        Output: ``dJ[i, :, j] = d J[:, j] / d q_i``.
    A : (3, 3) float64 array
        ``A(r)`` as left by :func:`pose_task_ws` (input).
    dA : (3, 3, 3) float64 array
        Scratch: ``dA/dr_k`` (:func:`jl_inv_dr_into`).
    dAq : (n, 3, 3) float64 array
        Scratch: ``dA/dq_i`` [1/rad].
    """
    n = J.shape[1]
    jl_inv_dr_into(x[3:6], dA)
    for i in range(n):
        for a in range(3):
            for b in range(3):
                dAq[i, a, b] = dA[0, a, b] * J[3, i] + dA[1, a, b] * J[4, i] + dA[2, a, b] * J[5, i]
    for i in range(n):
        for j in range(n):
            dJ[i, 0, j], dJ[i, 1, j], dJ[i, 2, j] = dJg[i, 0, j], dJg[i, 1, j], dJg[i, 2, j]
            w0, w1, w2 = Jg[3, j], Jg[4, j], Jg[5, j]
            if i < j:
                d0, d1, d2 = dJg[i, 3, j], dJg[i, 4, j], dJg[i, 5, j]
                for a in range(3):
                    dJ[i, 3 + a, j] = (A[a, 0] * d0 + A[a, 1] * d1 + A[a, 2] * d2
                                       + dAq[i, a, 0] * w0 + dAq[i, a, 1] * w1 + dAq[i, a, 2] * w2)
            else:   # the axis of joint j does not move with joint i >= j
                for a in range(3):
                    dJ[i, 3 + a, j] = dAq[i, a, 0] * w0 + dAq[i, a, 1] * w1 + dAq[i, a, 2] * w2


@njit(cache=True, _nrt=False)
@SPATIAL
def jacobian_dot_into(dJ, dq, Jd):
    """Time derivative of a matrix from its ``q``-derivative: ``Jd = sum_i dJ[i] dq_i``.

    Used for the task Jacobian (``dJ`` (n, 6, n) -> ``Jd`` (6, n)) and for the
    null-space vector (``dN`` (n, n, 1) -> ``N_dot`` (n, 1)).

    Parameters
    ----------
    dJ : (n, m, k) float64 array
        ``dJ[i] = d J / d q_i`` of an (m, k) matrix ``J``.
    Jd : (m, k) float64 array
        Output: ``dJ/dt`` (the units of ``J`` per second).
    """
    n, m = dJ.shape[0], dJ.shape[1]
    for a in range(m):
        for j in range(dJ.shape[2]):
            s = 0.0
            for i in range(n):
                s += dJ[i, a, j] * dq[i]
            Jd[a, j] = s



@njit(cache=True, _nrt=False)
@SPATIAL
def geometric_jacobian_dot_into(Jg, dq, Jgd):
    """``Jgd = dJg/dt = sum_i dJg[i] dq_i`` straight from ``Jg``, without ``dJg``; allocates nothing.

    With the columns ``Jg_j = [v_j; w_j]``, the angular velocity ``om_j = sum_{i < j} w_i dq_i``
    of the body before joint ``j`` and ``V_j = sum_{i >= j} v_i dq_i``, the terms of
    :func:`geometric_jacobian_dq_into` add up to
    ``Jgd_j = [om_j x v_j + w_j x V_j;  om_j x w_j]``: ``O(n)``, not ``O(n^2)``.

    Parameters
    ----------
    Jg : (6, n) float64 array
        Geometric Jacobian of a point on the last body (:func:`geometric_jacobian_into`).
    Jgd : (6, n) float64 array
        Output: rows 0-2 [m/(rad s)], rows 3-5 [1/s].
    """
    n = Jg.shape[1]
    V0 = V1 = V2 = 0.0
    for j in range(n):
        V0 += Jg[0, j] * dq[j]
        V1 += Jg[1, j] * dq[j]
        V2 += Jg[2, j] * dq[j]
    o0 = o1 = o2 = 0.0
    for j in range(n):
        vx, vy, vz = Jg[0, j], Jg[1, j], Jg[2, j]
        wx, wy, wz = Jg[3, j], Jg[4, j], Jg[5, j]
        a0, a1, a2 = _cross(o0, o1, o2, vx, vy, vz)
        b0, b1, b2 = _cross(wx, wy, wz, V0, V1, V2)
        Jgd[0, j], Jgd[1, j], Jgd[2, j] = a0 + b0, a1 + b1, a2 + b2
        Jgd[3, j], Jgd[4, j], Jgd[5, j] = _cross(o0, o1, o2, wx, wy, wz)
        V0 -= vx * dq[j]
        V1 -= vy * dq[j]
        V2 -= vz * dq[j]
        o0 += wx * dq[j]
        o1 += wy * dq[j]
        o2 += wz * dq[j]


@njit(cache=True, _nrt=False)
@SPATIAL
def jl_inv_dot_into(r, rd, Ad):
    """Time derivative of :func:`jl_inv_into` along ``rd = dr/dt``: ``Ad = sum_k dA/dr_k rd_k``.

    ``Ad = -[rd]x / 2 + g (r . rd) [r]x^2 + f (rd r^T + r rd^T - 2 (r . rd) I)`` with ``f, g``
    of :func:`jl_inv_dr_into`; the contraction of its ``dA`` with ``rd``, without forming it.

    Parameters
    ----------
    rd : (3,) float64 array
        Its rate [rad/s].
    Ad : (3, 3) float64 array
        Output: ``dA/dt`` [1/s].
    """
    th = np.sqrt(r[0] ** 2 + r[1] ** 2 + r[2] ** 2)
    f, g = _jl_inv_coeffs(th)
    rr = th * th
    rrd = r[0] * rd[0] + r[1] * rd[1] + r[2] * rd[2]
    for a in range(3):
        for b in range(3):
            sq = r[a] * r[b] - (rr if a == b else 0.0)
            dsq = rd[a] * r[b] + r[a] * rd[b] - (2.0 * rrd if a == b else 0.0)
            Ad[a, b] = g * rrd * sq + f * dsq
    Ad[0, 1] += 0.5 * rd[2]
    Ad[1, 0] -= 0.5 * rd[2]
    Ad[0, 2] -= 0.5 * rd[1]
    Ad[2, 0] += 0.5 * rd[1]
    Ad[1, 2] += 0.5 * rd[0]
    Ad[2, 1] -= 0.5 * rd[0]


@njit(cache=True, _nrt=False)
@SPATIAL
def pose_task_dot_ws(x, J, Jg, Jgd, dq, A, Jd, rd, Ad):
    """``Jd = dJ/dt`` of the pose task from ``Jgd = dJg/dt``, without ``dJ/dq``; allocates nothing.

    ``Jd = [Jgd_v; A(r) Jgd_w + (dA/dt) J_w]`` with ``dA/dt`` along ``dr/dt = J[3:] dq``
    (:func:`jl_inv_dot_into`): the same as ``sum_i dJ[i] dq_i`` of :func:`pose_task_dq_ws`.

    Parameters
    ----------
    J : (6, n) float64 array
        Task Jacobian from :func:`pose_task_ws`.
    Jgd : (6, n) float64 array
        Its time derivative (:func:`geometric_jacobian_dot_into`).
    A : (3, 3) float64 array
        ``A(r)`` as left by :func:`pose_task_ws`.
    Jd : (6, n) float64 array
        Output: ``dJ/dt`` (so ``d2x/dt2 = J ddq + Jd dq``).
    rd : (3,) float64 array
        Scratch: ``dr/dt`` [rad/s].
    Ad : (3, 3) float64 array
        Scratch: ``dA/dt`` [1/s].
    """
    n = J.shape[1]
    for a in range(3):
        v = 0.0
        for j in range(n):
            v += J[3 + a, j] * dq[j]
        rd[a] = v
    jl_inv_dot_into(x[3:6], rd, Ad)
    for j in range(n):
        Jd[0, j], Jd[1, j], Jd[2, j] = Jgd[0, j], Jgd[1, j], Jgd[2, j]
        w0, w1, w2 = Jg[3, j], Jg[4, j], Jg[5, j]
        d0, d1, d2 = Jgd[3, j], Jgd[4, j], Jgd[5, j]
        for a in range(3):
            Jd[3 + a, j] = (A[a, 0] * d0 + A[a, 1] * d1 + A[a, 2] * d2
                            + Ad[a, 0] * w0 + Ad[a, 1] * w1 + Ad[a, 2] * w2)


@njit(cache=True, _nrt=False)
def capsule_points_into(kin, R, p, A, B):
    """World end points of the capsules' axis segments, from the body frames.

    A capsule on the base (``cap_link = -1``) keeps its world-frame end points.

    Parameters
    ----------
    kin : SpatialKin
        Geometry of the arm (``c`` capsules).
    R : (n+1, 3, 3) float64 array
        Body orientations from :func:`frames_into`.
    p : (n+1, 3) float64 array
        Body origins [m] from :func:`frames_into`.
    A : (c, 3) float64 array
        Output: world position [m] of each capsule's ``cap_a`` end.
    B : (c, 3) float64 array
        Output: world position [m] of each capsule's ``cap_b`` end.
    """
    for c in range(kin.cap_link.shape[0]):
        L = kin.cap_link[c]
        for a in range(3):
            if L < 0:
                A[c, a] = kin.cap_a[c, a]
                B[c, a] = kin.cap_b[c, a]
            else:
                sa, sb = p[L, a], p[L, a]
                for b in range(3):
                    sa += R[L, a, b] * kin.cap_a[c, b]
                    sb += R[L, a, b] * kin.cap_b[c, b]
                A[c, a], B[c, a] = sa, sb


# --- allocating wrappers for interactive use and tests --------------------------------------

@SPATIAL
def frames(kin: SpatialKin, q: np.ndarray):
    """The frames of :func:`frames_into` at ``q``, freshly allocated.

    Parameters
    ----------
    q : (n,) array_like
        Joint angles [rad].

    Returns
    -------
    R : (n+1, 3, 3) ndarray
        Orientations of the bodies after their joints, then of the end effector.
    p : (n+1, 3) ndarray
        Origins [m] of the same frames.
    w : (n, 3) ndarray
        Unit joint axes.
    o : (n, 3) ndarray
        Joint anchors [m].  All in the world frame.
    """
    n = q.shape[0]
    R, p = np.empty((n + 1, 3, 3)), np.empty((n + 1, 3))
    w, o = np.empty((n, 3)), np.empty((n, 3))
    frames_into(kin, np.ascontiguousarray(q, dtype=np.float64), R, p, w, o)
    return R, p, w, o


@SPATIAL
def pose_task(kin: SpatialKin, q: np.ndarray, R_ref: np.ndarray):
    """The pose task, its Jacobian and the Jacobian's ``q``-derivative at ``q``, freshly allocated.

    Parameters
    ----------
    q : (n,) array_like
        Joint angles [rad].
    R_ref : (3, 3) array_like
        Fixed reference orientation of the orientation error ``r = log(R_e R_ref^T)``.

    Returns
    -------
    x : (6,) ndarray
        End-effector position [m] and rotation vector ``r`` [rad] (world frame).
    J : (6, n) ndarray
        ``dx/dq = [J_v; A(r) J_w]`` (:func:`pose_task_into`).
    dJ : (n, 6, n) ndarray
        ``dJ[i, :, j] = d J[:, j] / d q_i`` (:func:`pose_task_dq_into`).
    """
    n = q.shape[0]
    R, p, w, o = frames(kin, q)
    Jg, dJg = np.empty((6, n)), np.empty((n, 6, n))
    geometric_jacobian_into(p[n], w, o, Jg)
    geometric_jacobian_dq_into(p[n], w, o, dJg)
    x, J, dJ = np.empty(6), np.empty((6, n)), np.empty((n, 6, n))
    R_ref = np.ascontiguousarray(R_ref, dtype=np.float64)
    pose_task_into(R, p, R_ref, Jg, x, J)
    pose_task_dq_into(x, J, Jg, dJg, dJ)
    return x, J, dJ


def capsule_points(kin: SpatialKin, q: np.ndarray):
    """World end points of the capsules' axis segments at ``q``, freshly allocated.

    Parameters
    ----------
    kin : SpatialKin
        Geometry of the arm (``c`` capsules).
    q : (n,) array_like
        Joint angles [rad].

    Returns
    -------
    A : (c, 3) ndarray
        World position [m] of each capsule's ``cap_a`` end.
    B : (c, 3) ndarray
        World position [m] of each capsule's ``cap_b`` end.
    """
    R, p, _, _ = frames(kin, q)
    c = kin.cap_link.shape[0]
    A, B = np.empty((c, 3)), np.empty((c, 3))
    capsule_points_into(kin, R, p, A, B)
    return A, B

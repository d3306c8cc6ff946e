"""Everything one control step needs from a spatial arm's kinematics, in one compiled call.

:func:`pose_kinematics_into` fills a :class:`SpatialWork` (allocated once by
:func:`new_work`, nothing allocated per call) with the frames, the pose task
``x``, its Jacobian ``J`` and ``J_dot``, the null-space vector ``N``, ``dN/dq``,
``N_dot`` and the world end points of the link capsules.  See
:mod:`avsc.robot.spatial` and :mod:`avsc.robot.spatial_null` for the
conventions and the formulas.

What the loop does not use is not computed: the law needs ``J`` and ``J dq``
(eqs. 1-3), the criterion ``N`` and ``dN/dq`` (for ``dh/dq``), OSC ``J_dot dq``.
``J_dot`` comes straight from the joint rates
(:func:`~avsc.robot.spatial.geometric_jacobian_dot_into`,
:func:`~avsc.robot.spatial.pose_task_dot_ws`) rather than from the full
``dJ/dq`` (n, 6, n), and ``dN/dq`` from the hinge-chain structure of ``Jg``
with a right inverse left by the elimination that gives ``N``
(:func:`~avsc.robot.spatial_null.null_space_dq_chain_ws`); the general
kernels (:func:`~avsc.robot.spatial.pose_task_dq_into`,
:func:`~avsc.robot.spatial_null.null_space_dq_into`) give the same
derivatives and check them in the tests.

The kernels of the step (here, in :mod:`avsc.robot.spatial`,
:mod:`avsc.robot.spatial_null`, :mod:`avsc.control.spatial_criterion` and
:mod:`avsc.control.spatial_reference`) are compiled with numba's
``_nrt=False``: they allocate nothing, so they need no runtime, and without it
numba no longer wraps every tuple-field read, slice and array argument in an
atomic reference-count increment and decrement.  Those atomics were most of the
controller's time per period (``benchmarks/bench_spatial_step.py``).  A kernel
compiled so cannot allocate: numba refuses to compile one that tries.

``N`` is the generalized cross product of the rows of the *geometric* Jacobian
``Jg``.  The task Jacobian ``J = diag(I, A(r)) Jg`` has the same null space
(``A(r)`` is invertible for ``|r| < 2 pi``) and its cross product is
``det(A(r)) N`` with ``det A(r) = |r|^2 / (2 (1 - cos |r|)) > 0``: the same
direction, scaled by the orientation error.  Taking ``Jg`` makes ``N`` and ``h``
functions of ``q`` alone, independent of the reference orientation.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from . import spatial as S
from . import spatial_null as SN


class SpatialWork(NamedTuple):
    """Outputs and scratch of :func:`pose_kinematics_into`, allocated once by :func:`new_work`.

    Sizes: ``n = 7`` joints (one null-space vector, ``k = n - 6 = 1``), ``c``
    capsules, ``m = 6`` task rows.  World frame throughout; ``d/dq`` arrays are
    stored ``dX[i] = d X / d q_i``.

    Attributes
    ----------
    R : (n+1, 3, 3) float64 array
        Orientations of the bodies after their joints, then of the end effector.
    p : (n+1, 3) float64 array
        Origins [m] of the same frames.
    w : (n, 3) float64 array
        Unit joint axes.
    o : (n, 3) float64 array
        Joint anchors [m].
    Jg : (6, n) float64 array
        Geometric Jacobian ``[J_v; J_w]`` of the end effector ([m/rad]; [rad/rad]).
    Jgd : (6, n) float64 array
        ``dJg/dt`` ([m/(rad s)]; [1/s]).
    x : (6,) float64 array
        Pose task: end-effector position [m] and rotation vector ``log(R_e R_ref^T)`` [rad].
    J : (6, n) float64 array
        Task Jacobian ``dx/dq = [J_v; A(r) J_w]``.
    Jd : (6, n) float64 array
        ``dJ/dt`` (so ``d2x/dt2 = J ddq + Jd dq``).
    N : (n, 1) float64 array
        Null-space vector of ``Jg`` (generalized cross product, [m^3]); ``J N = 0`` too.
    dN : (n, n, 1) float64 array
        ``dN[i] = d N / d q_i`` [m^3/rad].
    Nd : (n, 1) float64 array
        ``dN/dt = sum_i dN[i] dq_i`` [m^3/s].
    cap_A : (c, 3) float64 array
        World position [m] of each capsule's ``cap_a`` end.
    cap_B : (c, 3) float64 array
        World position [m] of each capsule's ``cap_b`` end.
    s_Rb : (3, 3) float64 array
        Scratch of :func:`avsc.robot.spatial.frames_ws` (pre-joint orientation).
    s_Rq : (3, 3) float64 array
        Scratch of :func:`avsc.robot.spatial.frames_ws` (joint rotation).
    s_E : (3, 3) float64 array
        Scratch of :func:`avsc.robot.spatial.pose_task_ws` (``R_e R_ref^T``).
    s_r : (3,) float64 array
        Scratch of :func:`avsc.robot.spatial.pose_task_ws` (rotation vector [rad]).
    s_A : (3, 3) float64 array
        ``A(r) = J_l(r)^{-1}``, left by :func:`avsc.robot.spatial.pose_task_ws`.
    s_rd : (3,) float64 array
        Scratch of :func:`avsc.robot.spatial.pose_task_dot_ws` (``dr/dt`` [rad/s]).
    s_Ad : (3, 3) float64 array
        Scratch of :func:`avsc.robot.spatial.pose_task_dot_ws` (``dA/dt`` [1/s]).
    s_M : (6, n) float64 array
        Scratch of :func:`avsc.robot.spatial_null.null_space_rinv_ws` (eliminated ``Jg``).
    s_L : (6, 6) float64 array
        Scratch of :func:`avsc.robot.spatial_null.null_space_rinv_ws` (row operations).
    s_y : (n,) float64 array
        Scratch of :func:`avsc.robot.spatial_null.null_space_rinv_ws` (null vector of ``U``).
    s_perm : (n,) int64 array
        Scratch of :func:`avsc.robot.spatial_null.null_space_rinv_ws` (column permutation).
    s_G : (n, 6) float64 array
        A right inverse of ``Jg`` (``Jg G = I``), left by
        :func:`avsc.robot.spatial_null.null_space_rinv_ws`.
    s_ts : (n, 3) float64 array
        Scratch of :func:`avsc.robot.spatial_null.null_space_dq_chain_ws`.
    """

    R: np.ndarray
    p: np.ndarray
    w: np.ndarray
    o: np.ndarray
    Jg: np.ndarray
    Jgd: np.ndarray
    x: np.ndarray
    J: np.ndarray
    Jd: np.ndarray
    N: np.ndarray
    dN: np.ndarray
    Nd: np.ndarray
    cap_A: np.ndarray
    cap_B: np.ndarray
    s_Rb: np.ndarray
    s_Rq: np.ndarray
    s_E: np.ndarray
    s_r: np.ndarray
    s_A: np.ndarray
    s_rd: np.ndarray
    s_Ad: np.ndarray
    s_M: np.ndarray
    s_L: np.ndarray
    s_y: np.ndarray
    s_perm: np.ndarray
    s_G: np.ndarray
    s_ts: np.ndarray


def new_work(kin: S.SpatialKin) -> SpatialWork:
    """A zero-filled :class:`SpatialWork` sized for ``kin``.

    Parameters
    ----------
    kin : SpatialKin
        Geometry of the arm: ``n`` joints (``kin.j_axis``) and ``c`` capsules (``kin.cap_link``).

    Returns
    -------
    SpatialWork
        Arrays for ``n`` joints, ``c`` capsules and ``m = 6`` task rows.
    """
    n, c, m = kin.j_axis.shape[0], kin.cap_link.shape[0], 6
    e = np.zeros
    return SpatialWork(
        e((n + 1, 3, 3)), e((n + 1, 3)), e((n, 3)), e((n, 3)), e((m, n)), e((m, n)),
        e(m), e((m, n)), e((m, n)), e((n, 1)), e((n, n, 1)), e((n, 1)),
        e((c, 3)), e((c, 3)),
        e((3, 3)), e((3, 3)), e((3, 3)), e(3), e((3, 3)), e(3), e((3, 3)),
        e((m, n)), e((m, m)), e(n), np.zeros(n, dtype=np.int64), e((n, m)), e((n, 3)),
    )


@njit(cache=True, _nrt=False)
def pose_kinematics_into(kin, q, dq, R_ref, ws):
    """Fill ``ws`` with everything a control step needs at ``(q, dq)``; allocates nothing.

    In order: frames, ``Jg`` and ``Jgd``, the pose task ``x``, ``J`` and ``Jd``,
    the null-space vector ``N`` of ``Jg`` with ``dN`` and ``Nd``, and the world
    capsule end points (see :class:`SpatialWork`).

    Parameters
    ----------
    kin : SpatialKin
        Geometry of the arm (``n = 7`` joints, ``c`` capsules).
    q : (n,) float64 array
        Joint angles [rad].
    dq : (n,) float64 array
        Joint rates [rad/s] (for ``Jgd``, ``Jd`` and ``Nd`` only).
    R_ref : (3, 3) float64 array
        Fixed reference orientation of the pose task's orientation error.
    ws : SpatialWork
        Output, from :func:`new_work` for ``kin``.
    """
    n = q.shape[0]
    S.frames_ws(kin, q, ws.R, ws.p, ws.w, ws.o, ws.s_Rb, ws.s_Rq)
    S.geometric_jacobian_into(ws.p[n], ws.w, ws.o, ws.Jg)
    S.geometric_jacobian_dot_into(ws.Jg, dq, ws.Jgd)
    S.pose_task_ws(ws.R, ws.p, R_ref, ws.Jg, ws.x, ws.J, ws.s_E, ws.s_r, ws.s_A)
    S.pose_task_dot_ws(ws.x, ws.J, ws.Jg, ws.Jgd, dq, ws.s_A, ws.Jd, ws.s_rd, ws.s_Ad)
    SN.null_space_rinv_ws(ws.Jg, ws.N, ws.s_G, ws.s_M, ws.s_L, ws.s_y, ws.s_perm)
    SN.null_space_dq_chain_ws(ws.Jg, ws.N, ws.s_G, ws.dN, ws.s_ts)
    S.jacobian_dot_into(ws.dN, dq, ws.Nd)
    S.capsule_points_into(kin, ws.R, ws.p, ws.cap_A, ws.cap_B)

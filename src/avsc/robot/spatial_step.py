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
:mod:`avsc.control.reference`) are compiled with numba's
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

That is the pose task with ``k = n - 6 = 1``.  Every other task and ``k`` (the position
task, ``m = 3``: the rows ``[:3]`` of ``x``, ``J`` and ``Jd``; or a pose task with more than
7 joints) takes the block basis ``N = [-A^{-1} B; I_k]`` of the first ``m`` rows of ``Jg``
(:mod:`avsc.robot.spatial_null_block`), on the column split ``SpatialWork.cols`` fixed at the
start posture.  The work always holds the full pose (``x``, ``J``, ``Jd`` with 6 rows); the
task is the first ``m = n - k`` of them, ``k`` being ``N.shape[1]``.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from . import spatial as S
from . import spatial_null as SN
from . import spatial_null_block as SB
from .._glossary import SPATIAL


class SpatialWork(NamedTuple):
    """Outputs and scratch of :func:`pose_kinematics_into`, allocated once by :func:`new_work`.

    Sizes: ``n`` joints, ``k`` null-space vectors, ``m = n - k`` task rows (6: pose, 3:
    position; the pose arrays ``x``, ``J``, ``Jd`` have 6 rows either way, the task is their
    first ``m``), ``c`` capsules.  World frame throughout; ``d/dq`` arrays are stored
    ``dX[i] = d X / d q_i``.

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
    N : (n, k) float64 array
        Null-space basis of the task rows ``Jg[:m]`` (``J[:m] N = 0`` too): for the pose task
        with ``k = 1`` the generalized cross product [m^3], otherwise the block basis
        (dimensionless).
    dN : (n, n, k) float64 array
        ``dN[i] = d N / d q_i`` ([m^3/rad]; block basis [1/rad]).
    Nd : (n, k) float64 array
        ``dN/dt = sum_i dN[i] dq_i`` ([m^3/s]; block basis [1/s]).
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
        Scratch of :func:`avsc.robot.spatial_null.null_space_rinv_ws` (row operations); of
        :func:`avsc.robot.spatial_null_block.null_space_block_ws` (LU of ``A``, top-left m x m).
    s_y : (n,) float64 array
        Scratch of :func:`avsc.robot.spatial_null.null_space_rinv_ws` (null vector of ``U``).
    s_perm : (n,) int64 array
        Scratch of :func:`avsc.robot.spatial_null.null_space_rinv_ws` (column permutation);
        of the block basis (row order of the LU, first m entries).
    s_G : (n, 6) float64 array
        A right inverse of ``Jg`` (``Jg G = I``), left by
        :func:`avsc.robot.spatial_null.null_space_rinv_ws`; for the block basis, of
        ``Jg[:m]`` in its first ``m`` columns.
    s_ts : (n, 3) float64 array
        Scratch of :func:`avsc.robot.spatial_null.null_space_dq_chain_ws`.
    cols : (n,) int64 array
        The block basis' column split (:func:`avsc.robot.spatial_null_block.choose_columns`),
        fixed for the run; unused by the pose task with ``k = 1``.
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
    cols: np.ndarray


TASK_ROWS = {"pose": 6, "position": 3}
"""Rows ``m`` of each task (``robot.task``)."""


@SPATIAL
def task_columns(kin: S.SpatialKin, q0: np.ndarray, m: int) -> np.ndarray:
    """The fixed column split of the block basis for an ``m``-row task, chosen at ``q0``.

    Parameters
    ----------
    m : int
        Task rows (3 or 6).

    Returns
    -------
    (n,) int64 ndarray
        :func:`avsc.robot.spatial_null_block.choose_columns` of ``Jg[:m]`` at ``q0``.
    """
    n = kin.j_axis.shape[0]
    R, p, w, o, Jg = np.zeros((n + 1, 3, 3)), np.zeros((n + 1, 3)), np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((6, n))
    S.frames_into(kin, np.asarray(q0, float), R, p, w, o)
    S.geometric_jacobian_into(p[n], w, o, Jg)
    return SB.choose_columns(Jg[:m])


@SPATIAL
def start_orientation(kin: S.SpatialKin, q0: np.ndarray) -> np.ndarray:
    """The end effector's orientation at ``q0``: the constant desired one of the pose task.

    Returns
    -------
    (3, 3) ndarray
        Its rotation matrix in the world.
    """
    n = kin.j_axis.shape[0]
    R, p, w, o = np.zeros((n + 1, 3, 3)), np.zeros((n + 1, 3)), np.zeros((n, 3)), np.zeros((n, 3))
    S.frames_into(kin, np.asarray(q0, float), R, p, w, o)
    return R[n].copy()


def new_work(kin: S.SpatialKin, m: int = 6, cols: np.ndarray | None = None) -> SpatialWork:
    """A zero-filled :class:`SpatialWork` sized for ``kin`` and an ``m``-row task.

    Parameters
    ----------
    kin : SpatialKin
        Geometry of the arm: ``n`` joints (``kin.j_axis``) and ``c`` capsules (``kin.cap_link``).
    m : int, default 6
        Task rows (:data:`TASK_ROWS`); ``k = n - m >= 1`` null-space vectors.
    cols : (n,) int array, optional
        The block basis' column split (:func:`task_columns`); needed unless ``m = 6`` and
        ``k = 1`` (default: ``0..n-1``).

    Returns
    -------
    SpatialWork
        Arrays for ``n`` joints, ``k`` null-space vectors and ``c`` capsules.
    """
    n, c, r = kin.j_axis.shape[0], kin.cap_link.shape[0], 6
    k = n - m
    if k < 1:
        raise ValueError(f"{n} joints give k = n - {m} = {k} null-space coordinates; need k >= 1")
    e = np.zeros
    cols = np.arange(n, dtype=np.int64) if cols is None else np.asarray(cols, dtype=np.int64).copy()
    return SpatialWork(
        e((n + 1, 3, 3)), e((n + 1, 3)), e((n, 3)), e((n, 3)), e((r, n)), e((r, n)),
        e(r), e((r, n)), e((r, n)), e((n, k)), e((n, n, k)), e((n, k)),
        e((c, 3)), e((c, 3)),
        e((3, 3)), e((3, 3)), e((3, 3)), e(3), e((3, 3)), e(3), e((3, 3)),
        e((r, n)), e((r, r)), e(n), np.zeros(n, dtype=np.int64), e((n, r)), e((n, 3)), cols,
    )


@njit(cache=True, _nrt=False)
@SPATIAL
def pose_kinematics_into(kin, q, dq, R_ref, ws):
    """Fill ``ws`` with everything a control step needs at ``(q, dq)``; allocates nothing.

    In order: frames, ``Jg`` and ``Jgd``, the pose task ``x``, ``J`` and ``Jd``,
    the null-space basis ``N`` of the task rows of ``Jg`` with ``dN`` and ``Nd``, and the
    world capsule end points (see :class:`SpatialWork`; the task has ``m = n - k`` rows,
    ``k = ws.N.shape[1]``).

    Parameters
    ----------
    kin : SpatialKin
        Geometry of the arm (``n`` joints, ``c`` capsules).
    dq : (n,) float64 array
        Joint rates [rad/s] (for ``Jgd``, ``Jd`` and ``Nd`` only).
    R_ref : (3, 3) float64 array
        Fixed reference orientation of the pose task's orientation error.
    ws : SpatialWork
        Output, from :func:`new_work` for ``kin``.
    """
    n = q.shape[0]
    k = ws.N.shape[1]
    S.frames_ws(kin, q, ws.R, ws.p, ws.w, ws.o, ws.s_Rb, ws.s_Rq)
    S.geometric_jacobian_into(ws.p[n], ws.w, ws.o, ws.Jg)
    S.geometric_jacobian_dot_into(ws.Jg, dq, ws.Jgd)
    S.pose_task_ws(ws.R, ws.p, R_ref, ws.Jg, ws.x, ws.J, ws.s_E, ws.s_r, ws.s_A)
    S.pose_task_dot_ws(ws.x, ws.J, ws.Jg, ws.Jgd, dq, ws.s_A, ws.Jd, ws.s_rd, ws.s_Ad)
    if k == 1 and n == 7:      # the pose task on 7 joints: the generalized cross product
        SN.null_space_rinv_ws(ws.Jg, ws.N, ws.s_G, ws.s_M, ws.s_L, ws.s_y, ws.s_perm)
        SN.null_space_dq_chain_ws(ws.Jg, ws.N, ws.s_G, ws.dN, ws.s_ts)
    else:                      # any other task and k: the block basis on the fixed split
        m = n - k
        SB.null_space_block_ws(ws.Jg, m, ws.cols, ws.N, ws.s_G, ws.s_L, ws.s_perm)
        SB.null_space_block_dq_ws(ws.Jg, m, ws.N, ws.s_G, ws.dN)
    S.jacobian_dot_into(ws.dN, dq, ws.Nd)
    S.capsule_points_into(kin, ws.R, ws.p, ws.cap_A, ws.cap_B)

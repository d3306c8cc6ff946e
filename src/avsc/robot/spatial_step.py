"""Everything one control step needs from a spatial arm's kinematics, in one compiled call.

:func:`pose_kinematics_into` fills a :class:`SpatialWork` (allocated once by
:func:`new_work`, nothing allocated per call) with the frames, the pose task
``x`` and its Jacobian ``J``, ``dJ/dq``, ``J_dot``, the null-space vector ``N``,
``dN/dq``, ``N_dot`` and the world end points of the link capsules.  See
:mod:`avsc.robot.spatial` and :mod:`avsc.robot.spatial_null` for the
conventions and the formulas.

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
    """Outputs (first block) and scratch (second block) of :func:`pose_kinematics_into`.

    R (n+1, 3, 3), p (n+1, 3), w (n, 3), o (n, 3): frames, joint axes, anchors [m];
    Jg (6, n), dJg (n, 6, n): geometric Jacobian of the end effector and dJg/dq;
    x (6,), J (6, n), dJ (n, 6, n), Jd (6, n): pose task, its Jacobian, dJ/dq, dJ/dt;
    N (n, 1), dN (n, n, 1), Nd (n, 1): null-space vector, dN/dq, dN/dt;
    cap_A, cap_B (c, 3): capsule end points in the world [m].
    """

    R: np.ndarray
    p: np.ndarray
    w: np.ndarray
    o: np.ndarray
    Jg: np.ndarray
    dJg: np.ndarray
    x: np.ndarray
    J: np.ndarray
    dJ: np.ndarray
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
    s_dA: np.ndarray
    s_dAq: np.ndarray
    s_M: np.ndarray
    s_y: np.ndarray
    s_perm: np.ndarray
    s_G: np.ndarray
    s_Jp: np.ndarray
    s_u: np.ndarray


def new_work(kin: S.SpatialKin) -> SpatialWork:
    """A :class:`SpatialWork` sized for ``kin`` (n joints, c capsules, m = 6)."""
    n, c, m = kin.j_axis.shape[0], kin.cap_link.shape[0], 6
    e = np.zeros
    return SpatialWork(
        e((n + 1, 3, 3)), e((n + 1, 3)), e((n, 3)), e((n, 3)), e((m, n)), e((n, m, n)),
        e(m), e((m, n)), e((n, m, n)), e((m, n)), e((n, 1)), e((n, n, 1)), e((n, 1)),
        e((c, 3)), e((c, 3)),
        e((3, 3)), e((3, 3)), e((3, 3)), e(3), e((3, 3)), e((3, 3, 3)), e((n, 3, 3)),
        e((m, n)), e(n), np.zeros(n, dtype=np.int64), e((m, 2 * m)), e((n, m)), e(m),
    )


@njit(cache=True)
def pose_kinematics_into(kin, q, dq, R_ref, ws):
    """Fill ``ws`` (:class:`SpatialWork`) at joint angles ``q`` and rates ``dq`` (n,).

    ``R_ref`` (3, 3) is the fixed reference orientation of the pose task.
    """
    n = q.shape[0]
    S.frames_ws(kin, q, ws.R, ws.p, ws.w, ws.o, ws.s_Rb, ws.s_Rq)
    S.geometric_jacobian_into(ws.p[n], ws.w, ws.o, ws.Jg)
    S.geometric_jacobian_dq_into(ws.p[n], ws.w, ws.o, ws.dJg)
    S.pose_task_ws(ws.R, ws.p, R_ref, ws.Jg, ws.x, ws.J, ws.s_E, ws.s_r, ws.s_A)
    S.pose_task_dq_ws(ws.x, ws.J, ws.Jg, ws.dJg, ws.dJ, ws.s_A, ws.s_dA, ws.s_dAq)
    S.jacobian_dot_into(ws.dJ, dq, ws.Jd)
    SN.null_space_ws(ws.Jg, ws.N, ws.s_M, ws.s_y, ws.s_perm)
    SN.null_space_dq_ws(ws.Jg, ws.dJg, ws.N, ws.dN, ws.s_G, ws.s_Jp, ws.s_u)
    S.jacobian_dot_into(ws.dN, dq, ws.Nd)
    S.capsule_points_into(kin, ws.R, ws.p, ws.cap_A, ws.cap_B)

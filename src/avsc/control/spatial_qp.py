"""The reactive QP baseline on a spatial arm: velocity dampers on the capsules, computed torque on an estimated model.

The same QP as the planar baseline (:mod:`avsc.control.qp_damper`): the task rows (``mt`` = 6
for the pose task, 3 for the position task) of the reference model (eq. 8), velocity dampers on
the constrained sphere-capsule clearances (:mod:`avsc.control.spatial_criterion` gives their
gradients), rate and acceleration bounds; the torque is computed torque on the controller's own
*estimated* MuJoCo model (mass matrix ``M^``, bias minus passive forces ``b^``, filled by
:func:`avsc.control.spatial_step.spatial_control_step`; never the plant's)::

    u = M^ x + b^

Allocates nothing (compiled without numba's runtime, as the spatial control step).
"""
from __future__ import annotations

from numba import njit

from .qp_damper import damper_qp_ws, damper_row
from .reference import task_acceleration
from .spatial_criterion import _pair


@njit(cache=True, _nrt=False)
def spatial_qp_law_ws(cp, ref_model, kin, sw, cw, mt, M, bias, xs, xm, r, q, dq, opos, ovel, orad, omask, u, ws):
    """Joint torques ``u`` (n,) [N m] of the QP baseline on a spatial arm (module docstring).

    Parameters
    ----------
    cp : (11 + n,) float array
        Packed parameters (:func:`avsc.control.qp_damper.pack_qp`).
    ref_model : (3,) float array
        ``[a1, a2, b]`` of eq. (8).
    kin : SpatialKin
        The arm's geometry (capsules ``cap_link``, ``cap_r``).
    sw : SpatialWork
        Kinematics at the measured state (``x``, ``J``, ``Jd``, ``w``, ``o``, capsule ends).
    cw : CriterionWork
        Criterion scratch (its clearance-derivative scratch is reused).
    mt : int
        Task rows (6 or 3).
    M : (n, n) float array
        Estimated mass matrix [kg m^2].
    bias : (n,) float array
        Estimated bias minus passive torques [N m].
    xs, xm : (2n,) float arrays
        Measured extended state and reference-model state (task rows ``< mt`` used).
    r : (n,) float array
        Reference input of eq. (8).
    q, dq : (n,) float arrays
        Measured joint angles [rad] and rates [rad/s].
    opos, ovel : (m, 3) float arrays
        Sphere centres [m] and velocities [m/s].
    orad : (m,) float array
        Sphere radii [m].
    omask : (m, c) float array
        1 where a sphere constrains a capsule.
    u : (n,) float array, out
        Joint torques [N m].
    ws : DamperWork
        Scratch (:func:`avsc.control.qp_damper.new_damper_work` with ``nd >= m c``).
    """
    n = dq.shape[0]
    m = opos.shape[0]
    c = kin.cap_link.shape[0]
    Kp, Kv, di = cp[0], cp[1], cp[3]
    a = ws.a
    for i in range(mt):
        jdq = 0.0
        for j in range(n):
            jdq += sw.Jd[i, j] * dq[j]
        a[i] = task_acceleration(ref_model, Kp, Kv, xs, xm, r, i, jdq)
    gq = ws.gq
    nd = 0
    for jo in range(m):
        for l in range(c):
            if omask[jo, l] == 0.0:
                continue
            d, n0, n1, n2, nl = _pair(kin.cap_link[l], sw.cap_A[l], sw.cap_B[l], kin.cap_r[l], opos[jo], orad[jo],
                                      sw.w, sw.o, cw.Js, cw.Ju, cw.gd, cw.dqq, cw.dqo, cw.phi_qt, True, di)
            if nl == 0:
                continue
            for i in range(n):
                gq[i] = cw.gd[i] if i < nl else 0.0
            rate_o = n0 * ovel[jo, 0] + n1 * ovel[jo, 1] + n2 * ovel[jo, 2]
            nd = damper_row(cp, d, gq, rate_o, dq, nd, ws.A, ws.b)
    damper_qp_ws(cp, sw.J, mt, q, dq, nd, ws)
    x = ws.x
    for i in range(n):
        s = bias[i]
        for j in range(n):
            s += M[i, j] * x[j]
        u[i] = s

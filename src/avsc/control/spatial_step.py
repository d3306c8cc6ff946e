"""The controller's side of one control period on a spatial arm, shared by the loop and :class:`avsc.Controller`.

Two compiled pieces, called by :func:`avsc.sim.spatial_loop.run_spatial_chunk` and by the
deployed controller (:mod:`avsc.control.spatial_deployed`), so that the simulator and a
deployed controller run the same kernels:

* :func:`spatial_control_step`: from the measured ``q, dq`` and the sphere states at ``t``,
  the kinematics (:func:`~avsc.robot.spatial_step.pose_kinematics_into`), the criterion
  (:func:`~avsc.control.spatial_criterion.criterion_into`), the extended state (eqs. 1-3)
  ``X = [p; r; h]`` (pose task) or ``[p; h]`` (position task), ``Je = [J; dh/dq]``, ``Xdot = [J dq; dh/dq dq + dh/dxo . dxo]``, the
  reference input ``r(t)`` (eq. 8) and the registered law: the paper's (13)-(16) with
  ``u = Je^T u*`` (eq. 2), or a baseline on its *estimated* model, OSC
  (:mod:`~avsc.control.spatial_osc`) or computed torque (:mod:`~avsc.control.spatial_ct`);
  the torque clipped to the torque limits (the commanded one, before the clip, kept too);
* :func:`spatial_advance`: the reference model (RK4, eq. 8) and ``kappa_hat`` (forward
  Euler, clamped at 0: :func:`avsc.control.adaptation.advance_kappa`, shared with the planar
  arms) over ``dt``, with the rates of the period held.

Nothing here knows the plant: the arguments are the arm's geometry
(:class:`~avsc.robot.spatial.SpatialKin`), the criterion, the obstacles' radii and masks,
the reference, the law's gains, the torque limits and, for OSC and computed torque, their own
estimated model.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from ..robot.spatial_step import pose_kinematics_into
from .adaptation import advance_kappa
from .controllers.avs import avs_law
from .safety import safety_weights
from .dampers import dampers_on
from .spatial_criterion import criterion_into, dampers_into
from .spatial_ct import DRIFT_STEP as CT_DRIFT_STEP
from .spatial_ct import extended_drift_into, spatial_ct_law_ws
from .spatial_osc import OscWork, new_osc_work, osc_pose_law_ws
from .qp_damper import DamperWork, new_damper_work
from .spatial_qp import spatial_qp_law_ws
from .reference import desired_into, reference_input_ws, reference_step_rows
from .native import call_void_pp

LAW_AVS, LAW_OSC, LAW_CT, LAW_QP = 0, 1, 2, 3
"""Codes of the laws registered for spatial arms (``controller.name`` ``"avs"``, ``"osc"``,
``"computed-torque"``, ``"qp-damper"``)."""
LAW_CODES = {"avs": LAW_AVS, "osc": LAW_OSC, "computed-torque": LAW_CT, "qp-damper": LAW_QP}
"""The spatial laws by ``controller.name``: a new one adds its code here and its branch in
:func:`spatial_control_step`."""
USES_ESTIMATE = frozenset({LAW_OSC, LAW_CT, LAW_QP})
"""The codes of the laws that read the estimated model ``est`` (model-based baselines)."""


class SpatialCtlWork(NamedTuple):
    """Outputs and scratch of :func:`spatial_control_step`, allocated once by :func:`new_ctl_work`.

    Attributes
    ----------
    xs : (2n,) float array
        Measured extended state ``[X; Xdot]``, ``X = [p; r; h]`` (pose task) or ``[p; h]``
        (position task) [m, rad, unit of h].
    Je : (n, n) float array
        Extended Jacobian ``[J; dh/dq]`` (``m`` task rows, then ``k = n - m`` rows of ``h``).
    r : (n,) float array
        Reference input ``r(t)`` of eq. (8), reused by :func:`spatial_advance`.
    Xd, dXd, ddXd : (n,) float arrays
        The desired ``Xd(t), Xd', Xd''`` (by-products of ``r``, read by the log).
    ustar : (n,) float array
        Extended-space control ``u*`` of the paper's law.
    s : (n,) float array
        Switching vector ``s`` (zero for OSC).
    u : (n,) float array
        Joint torques [N m], clipped to the torque limits.
    dkappa : (8,) float array
        ``d kappa_hat / dt`` (eq. 16; zero for OSC).
    Mest : (n, n) float array
        OSC's estimated mass matrix [kg m^2] (dense).
    Jdq : (6,) float array
        ``Jdot dq`` [m/s^2, rad/s^2], for OSC (pose task).
    ucmd : (n,) float array
        The commanded torque [N m] before the clip (what ``simulation.max_torque`` guards).
    drift : (n,) float array
        Computed torque's drift ``Je' q'`` (:func:`~avsc.control.spatial_ct.extended_drift_into`).
    ctb : (n,) float array
        Computed torque's estimated bias minus passive torques [N m].
    qs : (n,) float array
        Scratch of the drift (a displaced ``q``).
    os_ : (m, 3) float array
        Scratch of the drift (displaced sphere centres).
    ct_B, ct_A, ct_Ainv, ct_V, ct_S : (n, n) float arrays
        Computed torque's scratch (:func:`~avsc.control.spatial_ct.spatial_ct_law_ws`).
    ct_y, ct_z, ct_ddq, ct_w : (n,) float arrays
        Computed torque's scratch.
    osc : OscWork
        OSC's scratch (:func:`avsc.control.spatial_osc.new_osc_work`).
    qp : DamperWork
        The QP baseline's scratch (:func:`avsc.control.qp_damper.new_damper_work`).
    """

    xs: np.ndarray
    Je: np.ndarray
    r: np.ndarray
    Xd: np.ndarray
    dXd: np.ndarray
    ddXd: np.ndarray
    ustar: np.ndarray
    s: np.ndarray
    u: np.ndarray
    dkappa: np.ndarray
    Mest: np.ndarray
    Jdq: np.ndarray
    ucmd: np.ndarray
    drift: np.ndarray
    ctb: np.ndarray
    qs: np.ndarray
    os_: np.ndarray
    ct_B: np.ndarray
    ct_A: np.ndarray
    ct_Ainv: np.ndarray
    ct_V: np.ndarray
    ct_S: np.ndarray
    ct_y: np.ndarray
    ct_z: np.ndarray
    ct_ddq: np.ndarray
    ct_w: np.ndarray
    osc: OscWork
    qp: DamperWork


def new_ctl_work(n: int, m: int = 0, c: int = 0) -> SpatialCtlWork:
    """A zero-filled :class:`SpatialCtlWork` for ``n`` joints and ``m`` spheres.

    Parameters
    ----------
    n : int
        Number of joints.
    m : int, default 0
        Number of obstacles (spheres).
    c : int, default 0
        Number of capsules (the QP baseline's damper rows are ``m c`` at most).

    Returns
    -------
    SpatialCtlWork
        The arrays of the shapes listed there.
    """
    e = np.zeros
    return SpatialCtlWork(e(2 * n), e((n, n)), e(n), e(n), e(n), e(n), e(n), e(n), e(n), e(8), e((n, n)), e(6),
                          e(n), e(n), e(n), e(n), e((m, 3)), e((n, n)), e((n, n)), e((n, n)), e((n, n)),
                          e((n, n)), e(n), e(n), e(n), e(n), new_osc_work(n),
                          new_damper_work(n, m * c))


@njit(cache=True, _nrt=False)
def h_rows_into(crit, cw, dq, ovel, mt, xs, Je):
    """The h entries of ``xs = [X; Xdot]`` (2n,) and the h rows of ``Je`` (n, n), in place; allocates nothing.

    ``X_h = c h0``, ``Je_h = c dh0/dq`` and ``Xdot_h = Je_h dq + F``, ``F = c dh0/dxo . dxo`` the
    obstacle's part, with the gain ``c = 1 / (1 + nu S / k_q)`` of the h-axis (gain form of
    :mod:`avsc.control.hnorm`; ``S`` from :func:`~avsc.control.spatial_criterion.criterion_into`,
    ``nu = crit[4]``, 0: ``c = 1``) and ``F`` clipped to ``omega_f |Je_h|``
    (:func:`avsc.control.hnorm.limit_feed_ws`; ``omega_f = crit[5]``, 0: exact).  With both off the
    sums are those of eq. (2), in the same order.

    Parameters
    ----------
    crit : (>= 3,) float array
        Packed criterion (:func:`avsc.sim.models.criterion_row`).
    cw : CriterionWork
        After :func:`~avsc.control.spatial_criterion.criterion_into` at the measured state.
    dq : (n,) float array
        Joint rates [rad/s].
    ovel : (m, 3) float array
        Sphere velocities [m/s].
    mt : int
        Task rows (6 pose, 3 position).
    xs : (2n,) float array, out
        Rows ``mt..n-1`` and ``n+mt..2n-1`` written.
    Je : (n, n) float array, out
        Rows ``mt..n-1`` written.
    """
    n = dq.shape[0]
    m = ovel.shape[0]
    nu = crit[4] if crit.shape[0] > 4 else 0.0
    wf = crit[5] if crit.shape[0] > 5 else 0.0
    cn = 1.0
    if nu > 0.0 and cw.omega.shape[0] > 1 and cw.omega[1] > 0.0:
        cn = 1.0 / (1.0 + nu * cw.omega[1] / crit[0])
    for c in range(n - mt):
        xs[mt + c] = cn * cw.h0[c]
        v = 0.0
        row = 0.0
        for j in range(n):
            Je[mt + c, j] = cn * cw.dh0[c, j]
            v += Je[mt + c, j] * dq[j]
            row += Je[mt + c, j] * Je[mt + c, j]
        if wf > 0.0:
            f = 0.0
            for jo in range(m):
                for a in range(3):
                    f += cw.dh0_dxo[c, jo, a] * ovel[jo, a]
            f *= cn
            fmax = wf * np.sqrt(row)
            v += min(fmax, max(-fmax, f))
        else:
            for jo in range(m):
                for a in range(3):
                    v += cn * cw.dh0_dxo[c, jo, a] * ovel[jo, a]
        xs[n + mt + c] = v


@njit(cache=True, _nrt=False)   # allocates nothing: no reference counts (robot.spatial_step)
def spatial_control_step(law, kin, cp, crit, q_c, q_w, obs_rad, omask, path, ref_model, R_ref, tau_max, est,
                         t, q, dq, opos, ovel, xm, kappa, sw, cw, cs):
    """The torque of one period at ``t`` from the measurements; allocates nothing.

    Writes ``cs.u`` (the torque [N m], clipped), ``cs.ucmd`` (before the clip), ``cs.dkappa``, ``cs.s``, ``cs.xs``, ``cs.Je``,
    ``cs.r`` and ``cs.Xd, cs.dXd, cs.ddXd``; ``sw`` and ``cw`` hold the kinematics and the
    criterion at ``q`` (read by the log).  ``xm`` and ``kappa`` are read, not changed.

    Parameters
    ----------
    law : int
        :data:`LAW_AVS` (the paper's law), :data:`LAW_OSC` or :data:`LAW_CT` (computed torque).
    kin : SpatialKin
        The arm's geometry (:class:`avsc.robot.spatial.SpatialKin`), ``c`` capsules.
    cp : float array
        Packed parameters of the paper's law (:func:`avsc.sim.spatial_models.pack_law`).
    crit : (13,) float array
        Packed criterion (:func:`avsc.sim.models.criterion_row`).
    q_c, q_w : (n,) float arrays
        Posture centres [rad] and weights [1/rad^2]
        (:func:`~avsc.control.spatial_criterion.posture_from_limits`).
    obs_rad : (m,) float array
        Sphere radii [m].
    omask : (m, c) float array
        1 where a sphere constrains a capsule.
    path : (10,) float array
        Packed desired position (:func:`~avsc.control.reference.pack_path`).
    ref_model : (3,) float array
        ``[a1, a2, b]`` of the reference model (eq. 8).
    R_ref : (3, 3) float array
        The reference orientation.
    tau_max : (n,) float array
        Torque limits [N m]; the torque is clipped to ``[-tau_max, tau_max]``.
    est : tuple
        The baselines' estimated model ``(fwd_fn, em_addr, ed_addr, e_qpos, e_qvel, e_M, e_bias,
        rowadr, rownnz, colind, gains, e_passive)`` (:func:`avsc.sim.spatial_models.estimated_model`):
        ``mj_forward`` of its own MuJoCo model at the measured state gives the mass matrix (CSR),
        bias and passive forces; unused by the paper's law.
    t : float
        Sampling time [s].
    q, dq : (n,) float arrays
        Measured joint angles [rad] and rates [rad/s].
    opos, ovel : (m, 3) float arrays
        Sphere centres [m] and velocities [m/s] at ``t``.
    xm : (2n,) float array
        Reference-model state ``[Xm; Xm']`` (eq. 8).
    kappa : (8,) float array
        Adaptive gains ``kappa_hat`` (eq. 16).
    sw : SpatialWork
        Kinematics scratch (:func:`avsc.robot.spatial_step.new_work`).
    cw : CriterionWork
        Criterion scratch (:func:`~avsc.control.spatial_criterion.new_criterion_work`).
    cs : SpatialCtlWork
        Outputs and scratch (:func:`new_ctl_work`).

    Returns
    -------
    bool
        Whether every torque before the clip and every rate ``dkappa`` is finite (the clip
        alone could turn a NaN into a limit).
    """
    n = q.shape[0]
    m = opos.shape[0]
    xs, Je, u, s, dkappa = cs.xs, cs.Je, cs.u, cs.s, cs.dkappa
    mt = n - sw.N.shape[1]                     # task rows: 6 (pose) or 3 (position)
    pose_kinematics_into(kin, q, dq, R_ref, sw)
    criterion_into(kin, sw, q, opos, obs_rad, omask, crit, q_c, q_w, cw)
    for a in range(mt):
        xs[a] = sw.x[a]
        v = 0.0
        for j in range(n):
            Je[a, j] = sw.J[a, j]
            v += sw.J[a, j] * dq[j]
        xs[n + a] = v
    h_rows_into(crit, cw, dq, ovel, mt, xs, Je)
    r = cs.r
    reference_input_ws(path, ref_model, t, r, cs.Xd, cs.dXd, cs.ddXd)
    finite = True
    ucmd = cs.ucmd
    if law == LAW_AVS:
        ustar = cs.ustar
        avs_law(cp, xs, xm, r, kappa, ustar, dkappa, s)
        sig, bet = 1.0, 1.0
        if crit.shape[0] > 9 and crit[7] > 0.0:
            # safety first (avsc.control.safety): task rows weakened, h rows strengthened near contact
            dmin = np.inf
            for jo in range(m):
                for cc in range(omask.shape[1]):
                    if omask[jo, cc] != 0.0 and cw.clear[jo, cc] < dmin:
                        dmin = cw.clear[jo, cc]
            sig, bet = safety_weights(dmin, crit[7], crit[8], crit[9])
        for j in range(n):
            acc_j = 0.0
            for a in range(n):
                acc_j += (sig if a < mt else bet) * Je[a, j] * ustar[a]
            ucmd[j] = acc_j
        if dampers_on(crit):
            dampers_into(kin, sw, crit, dq, opos, ovel, obs_rad, omask, cw, ucmd)
        for g in range(8):
            finite = finite and np.isfinite(dkappa[g])
    elif law == LAW_OSC or law == LAW_CT or law == LAW_QP:      # the baselines, on their estimated model
        Mest, Jdq = cs.Mest, cs.Jdq
        for i in range(n):
            est[3][i], est[4][i] = q[i], dq[i]
        call_void_pp(est[0], est[1], est[2])
        eM, rowadr, rownnz, colind = est[5], est[7], est[8], est[9]
        for i in range(n):
            for kk in range(rownnz[i]):
                ad = rowadr[i] + kk
                Mest[i, colind[ad]] = eM[ad]
                Mest[colind[ad], i] = eM[ad]
        if law == LAW_OSC:
            for a in range(6):
                v = 0.0
                for j in range(n):
                    v += sw.Jd[a, j] * dq[j]
                Jdq[a] = v
            osc_pose_law_ws(est[10], ref_model, sw.J[:6], Jdq, Mest, est[6], cw.grad, xs, xm, r, dq, ucmd,
                            cs.osc)
        elif law == LAW_QP:
            for i in range(n):
                cs.ctb[i] = est[6][i] - est[11][i]     # bias minus the estimated passive (damping) torque
            spatial_qp_law_ws(est[10], ref_model, kin, sw, cw, mt, Mest, cs.ctb, xs, xm, r, q, dq, opos, ovel,
                              obs_rad, omask, ucmd, cs.qp)
        else:
            extended_drift_into(kin, R_ref, q, dq, opos, ovel, obs_rad, omask, crit, q_c, q_w, CT_DRIFT_STEP,
                                sw, cw, cs.qs, cs.os_, cs.drift)
            for i in range(n):
                cs.ctb[i] = est[6][i] - est[11][i]     # bias minus the estimated passive (damping) torque
            spatial_ct_law_ws(est[10], ref_model, Je, cs.drift, Mest, cs.ctb, xs, xm, r, ucmd, cs.ct_B, cs.ct_y,
                              cs.ct_A, cs.ct_Ainv, cs.ct_z, cs.ct_ddq, cs.ct_w, cs.ct_V, cs.ct_S)
        for i in range(n):
            s[i] = 0.0
        for g in range(8):
            dkappa[g] = 0.0
    else:                                      # no such law: no torque, reported as not finite
        finite = False
        for i in range(n):
            s[i] = 0.0
            ucmd[i] = 0.0
        for g in range(8):
            dkappa[g] = 0.0
    for j in range(n):
        finite = finite and np.isfinite(ucmd[j])
        u[j] = min(tau_max[j], max(-tau_max[j], ucmd[j]))
    return finite


@njit(cache=True, _nrt=False)   # allocates nothing: no reference counts (robot.spatial_step)
def spatial_advance(path, ref_model, t, dt, xm, kappa, dkappa, r0, rws):
    """Advance the reference model (RK4, eq. 8) and ``kappa_hat`` (Euler, clamped at 0) from ``t`` to ``t + dt``.

    Parameters
    ----------
    path : (10,) float array
        Packed desired position (:func:`~avsc.control.reference.pack_path`).
    ref_model : (3,) float array
        ``[a1, a2, b]`` of the reference model (eq. 8).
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
    rws : (10, 2n) float array
        Scratch of :func:`~avsc.control.reference.reference_step_rows`.
    """
    reference_step_rows(path, ref_model, t, dt, xm, r0, rws)
    advance_kappa(kappa, dkappa, dt)


def start_xm(kin, crit, q_c, q_w, obs_rad, omask, path, R_ref, start_desired, t, q, dq, opos, ovel, sw, cw, xm):
    """The reference model's start ``xm = [Xm; Xm']`` (2n,), in place: on the desired path or on the measured state.

    ``start_desired``: ``[Xd(t); Xd'(t)]`` (``reference.start = "desired"``); otherwise the
    measured extended state ``[X; Xdot]`` (eqs. 1-3) at ``q, dq`` and the sphere states.
    Called once, from Python (it allocates).

    Parameters
    ----------
    kin : SpatialKin
        The arm's geometry.
    crit : (13,) float array
        Packed criterion.
    q_c, q_w : (n,) float arrays
        Posture centres [rad] and weights [1/rad^2].
    obs_rad : (m,) float array
        Sphere radii [m].
    omask : (m, c) float array
        1 where a sphere constrains a capsule.
    path : (10,) float array
        Packed desired position.
    R_ref : (3, 3) float array
        The reference orientation.
    start_desired : bool
        Start on the desired pose instead of on the measured state.
    t : float
        Start time [s].
    q, dq : (n,) float arrays
        Measured joint angles [rad] and rates [rad/s].
    opos, ovel : (m, 3) float arrays
        Sphere centres [m] and velocities [m/s] at ``t``.
    sw : SpatialWork
        Kinematics scratch, overwritten.
    cw : CriterionWork
        Criterion scratch, overwritten.
    xm : (2n,) float array, out
        The reference model's start ``[Xm; Xm']``.
    """
    n = q.shape[0]
    if start_desired:
        Xd, dXd, dd = np.zeros(n), np.zeros(n), np.zeros(n)
        desired_into(path, t, Xd, dXd, dd)
        xm[:n], xm[n:] = Xd, dXd
    else:
        pose_kinematics_into(kin, q, dq, R_ref, sw)
        criterion_into(kin, sw, q, opos, obs_rad, omask, crit, q_c, q_w, cw)
        mt = n - sw.N.shape[1]
        xm[:mt] = sw.x[:mt]
        xm[n:n + mt] = sw.J[:mt] @ dq
        h_rows_into(crit, cw, np.ascontiguousarray(dq, dtype=float), np.ascontiguousarray(ovel, dtype=float), mt, xm,
                    np.zeros((n, n)))

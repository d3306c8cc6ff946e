"""A first closed loop of the paper's law on a spatial arm, with MuJoCo as the plant.

Not yet wired to scenarios or the CLI: :func:`simulate_spatial` takes a
:class:`SpatialRun` (plain values) and returns the logged arrays.

Per control period ``T`` (zero-order hold, ``substeps`` MuJoCo steps per
period, stepped by address from compiled code as the planar MuJoCo engine is):

1. measure ``q, dq``; kinematics (:func:`~avsc.robot.spatial_step.pose_kinematics_into`),
   the criterion (:func:`~avsc.control.spatial_criterion.criterion_into`);
2. extended state (eqs. 1-3): ``X = [x; c_h h0]``, ``Je = [J; c_h dh0/dq]``,
   ``Xdot = [J dq; c_h (dh0/dq dq + dh0/dxo . dxo)]``;
3. desired pose: a figure eight in the y-z plane about the start position
   (``p_d = p0 + a (0, sin wt, sin 2wt / 2)``), constant orientation (the start
   orientation is ``R_ref``, so the orientation target is ``r = 0``), ``h = 0``;
   ``xm = [X_d; X_d']`` is that path itself (no reference-model filter yet);
4. the law (13)-(16) (:func:`avsc.controllers.avs.avs_law`), ``u = Je^T u*`` (eq. 2),
   clipped to the torque limits; ``kappa_hat`` by explicit Euler.

The obstacle is a mocap sphere (no contact) moving back and forth along y
through the space the elbow occupies: centre ``elbow(q0) + obstacle_offset``,
``+ obstacle_travel sin(2 pi f t)`` in y.  Every capsule of the moving links is
constrained.  The gains are a first hand choice for a 17 kg arm (a diagonal
``K3bar = [Kp | Kd]`` on the seven extended axes, small adaptive rates), not
the paper's.

Gravity compensation stands for the arm's firmware: MuJoCo's ``gravcomp`` on
every body of the arm (its own links only; never a payload).  The controller
side reads only ``kin`` (geometry), the measured state and the reference.
"""
from __future__ import annotations

import ctypes
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numba import njit

from ..control.controllers.avs import avs_law, avs_param_size
from .engines.native import call_void_pp
from ..robot.load import load_arm
from ..control.spatial_criterion import criterion_into, new_criterion_work, posture_from_limits
from ..robot.spatial_step import new_work, pose_kinematics_into

LOG_COLUMNS = ("t", "x", "y", "z", "rx", "ry", "rz", "x_d", "y_d", "z_d", "h0", "min_clearance",
               "kappa_sum", "tau_max_abs", "q1", "q2", "q3", "q4", "q5", "q6", "q7")


@dataclass(frozen=True)
class SpatialRun:
    """Plain settings of one spatial run (units: m, rad, s, N m)."""

    model: str = "panda"
    duration: float = 2.0
    control_period: float = 1e-3
    substeps: int = 1
    gravity_compensation: bool = True
    eight_size: float = 0.1              # [m], the figure eight spans this in y
    eight_frequency: float = 0.25        # [Hz]
    obstacle_radius: float = 0.05
    obstacle_offset: tuple = (0.0, 0.2, 0.0)    # centre of its travel, from the elbow at the start [m]
    obstacle_travel: float = 0.1         # amplitude along y [m]
    obstacle_frequency: float = 0.2      # [Hz]
    criterion: tuple = (0.05, 2.0, 0.12)  # k_q [J], k_obs [J], d0 [m]
    h_scale: float = 1.0
    Lambda1: float = 20.0
    Kp: tuple = (1500.0, 60.0, 5.0)      # position [N/m], orientation [N m/rad], h
    Kd: tuple = (80.0, 4.0, 0.5)
    alpha: float = 1.0
    w: float = 0.05
    beta: float = 0.05
    boundary_layer: float = 0.05
    q0: tuple = field(default=())


def pack_law(run: SpatialRun, n: int) -> np.ndarray:
    """Packed parameters of :func:`avsc.controllers.avs.avs_law` for the 7 extended axes."""
    kp = np.array([run.Kp[0]] * 3 + [run.Kp[1]] * 3 + [run.Kp[2]] * (n - 6))
    kd = np.array([run.Kd[0]] * 3 + [run.Kd[1]] * 3 + [run.Kd[2]] * (n - 6))
    K3 = np.hstack([np.diag(kp), np.diag(kd)])
    cp = np.concatenate([
        (run.Lambda1 * np.eye(n)).ravel(), np.full(8, run.alpha), np.full(8, run.w),
        np.full(8, run.beta), np.zeros(n), np.zeros(2 * n * n), K3.ravel(), np.zeros(n * n),
        np.array([run.boundary_layer, 0.0, 1.0]),
    ])
    assert cp.size == avs_param_size(n)
    return cp


@njit(cache=True)
def run_loop(steps, kin, cp, crit, q_c, q_w, h_scale, R_ref, p0, eight, obst, tau_max,
             step_fn, m_addr, d_addr, substeps, qpos, qvel, ctrl, mocap_pos, sw, cw, log):
    """The compiled loop; ``eight = [a, f]``, ``obst = [cx, cy, cz, radius, travel, f]``."""
    n = qpos.shape[0]
    T = log[1, 0] - log[0, 0]
    q, dq = np.empty(n), np.empty(n)
    xs, xm = np.zeros(2 * n), np.zeros(2 * n)
    r = np.zeros(n)
    kappa, dkappa = np.zeros(8), np.zeros(8)
    ustar, s, u = np.empty(n), np.empty(n), np.empty(n)
    Je = np.empty((n, n))
    opos, ovel, orad = np.empty((1, 3)), np.empty((1, 3)), np.empty(1)
    omask = np.ones((1, kin.cap_link.shape[0]))
    for a in range(kin.cap_link.shape[0]):
        if kin.cap_link[a] < 0:
            omask[0, a] = 0.0
    orad[0] = obst[3]
    for k in range(steps):
        t = k * T
        for i in range(n):
            q[i], dq[i] = qpos[i], qvel[i]
        ph = 2.0 * np.pi * obst[5] * t
        opos[0, 0], opos[0, 1], opos[0, 2] = obst[0], obst[1] + obst[4] * np.sin(ph), obst[2]
        ovel[0, 0], ovel[0, 1], ovel[0, 2] = 0.0, obst[4] * 2.0 * np.pi * obst[5] * np.cos(ph), 0.0
        pose_kinematics_into(kin, q, dq, R_ref, sw)
        criterion_into(kin, sw, q, opos, orad, omask, crit, q_c, q_w, cw)
        for a in range(6):
            xs[a] = sw.x[a]
            v = 0.0
            for j in range(n):
                Je[a, j] = sw.J[a, j]
                v += sw.J[a, j] * dq[j]
            xs[n + a] = v
        xs[6] = h_scale * cw.h0[0]
        v = 0.0
        for j in range(n):
            Je[6, j] = h_scale * cw.dh0[j]
            v += cw.dh0[j] * dq[j]
        for a in range(3):
            v += cw.dh0_dxo[0, a] * ovel[0, a]
        xs[n + 6] = h_scale * v
        w8 = 2.0 * np.pi * eight[1]
        amp = eight[0] / 2.0
        xm[0], xm[1], xm[2] = p0[0], p0[1] + amp * np.sin(w8 * t), p0[2] + 0.5 * amp * np.sin(2 * w8 * t)
        xm[n], xm[n + 1], xm[n + 2] = 0.0, amp * w8 * np.cos(w8 * t), amp * w8 * np.cos(2 * w8 * t)
        avs_law(cp, xs, xm, r, kappa, ustar, dkappa, s)
        tmax = 0.0
        for j in range(n):
            acc = 0.0
            for a in range(n):
                acc += Je[a, j] * ustar[a]
            acc = min(tau_max[j], max(-tau_max[j], acc))
            u[j] = acc
            ctrl[j] = acc
            tmax = max(tmax, abs(acc))
        for a in range(3):
            mocap_pos[0, a] = opos[0, a]
        cmin = 1e300
        for a in range(cw.clear.shape[1]):
            if omask[0, a] != 0.0:
                cmin = min(cmin, cw.clear[0, a])
        row = log[k]
        row[1], row[2], row[3] = sw.x[0], sw.x[1], sw.x[2]
        row[4], row[5], row[6] = sw.x[3], sw.x[4], sw.x[5]
        row[7], row[8], row[9] = xm[0], xm[1], xm[2]
        row[10], row[11] = cw.h0[0], cmin
        ks = 0.0
        for g in range(8):
            ks += kappa[g]
        row[12], row[13] = ks, tmax
        for i in range(min(n, 7)):
            row[14 + i] = q[i]
        for _ in range(substeps):
            call_void_pp(step_fn, m_addr, d_addr)
        for g in range(8):
            kappa[g] += T * dkappa[g]
        bad = False
        for i in range(n):
            if not np.isfinite(qpos[i]) or not np.isfinite(qvel[i]):
                bad = True
        if bad:
            return k + 1
    return steps


def simulate_spatial(run: SpatialRun):
    """Run ``run``; returns ``(log (steps, len(LOG_COLUMNS)), status, arm)``.

    ``status`` is ``"ok"`` or ``"diverged"`` (non-finite state, the log is cut there).
    """
    import mujoco

    arm = load_arm(run.model)
    m = arm.model
    if m.nq != arm.n or m.nv != arm.n:
        raise ValueError("spatial loop: the plant must have exactly the controlled joints")
    # the obstacle: a mocap sphere without contact, added to a copy of the arm's spec
    sp = arm.spec.copy()
    if run.gravity_compensation:      # the firmware's compensation of the arm's own links
        for b in sp.bodies:           # (set before compiling: MuJoCo counts gravcomp bodies then)
            b.gravcomp = 1.0
    body = sp.worldbody.add_body(name="avsc_obstacle0", mocap=True)
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[run.obstacle_radius, 0, 0],
                  contype=0, conaffinity=0, rgba=[0.8, 0.2, 0.2, 0.6])
    m = sp.compile()
    m.opt.timestep = run.control_period / run.substeps
    d = mujoco.MjData(m)
    q0 = np.array(run.q0, float) if run.q0 else arm.q_home.copy()
    d.qpos[:] = q0
    mujoco.mj_forward(m, d)
    sw = new_work(arm.kin)
    pose_kinematics_into(arm.kin, q0, np.zeros(arm.n), np.eye(3), sw)
    R_ref = sw.R[arm.n].copy()
    p0 = sw.p[arm.n].copy()
    elbow = sw.p[3].copy()
    obst = np.array([*(elbow + np.array(run.obstacle_offset)), run.obstacle_radius,
                     run.obstacle_travel, run.obstacle_frequency])
    c, nc = arm.kin.cap_link.shape[0], 1
    cw = new_criterion_work(arm.n, nc, c)
    q_c, q_w = posture_from_limits(arm.q_min, arm.q_max)
    steps = int(round(run.duration / run.control_period))
    log = np.zeros((steps, len(LOG_COLUMNS)))
    log[:, 0] = np.arange(steps) * run.control_period
    lib = ctypes.CDLL(str(sorted(Path(mujoco.__file__).parent.glob("libmujoco.so*"))[0]))
    step_fn = ctypes.cast(lib.mj_step, ctypes.c_void_p).value
    done = run_loop(steps, arm.kin, pack_law(run, arm.n), np.array(run.criterion, float), q_c, q_w,
                    float(run.h_scale), R_ref, p0, np.array([run.eight_size, run.eight_frequency]), obst,
                    arm.tau_max, step_fn, m._address, d._address, int(run.substeps), d.qpos, d.qvel,
                    d.ctrl, d.mocap_pos, sw, cw, log)
    return log[:done], ("ok" if done == steps else "diverged"), arm

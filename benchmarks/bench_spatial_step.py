"""The controller side of one control period of the spatial loop (``panda``), piece by piece.

The state is the ``panda`` scene's own at t = 2.5 s (simulated first), when the sphere is
closest to the elbow and the barrier is active.  Each piece is called ``--calls`` times from a
compiled loop (``q`` nudged by 1e-9 rad each call so that nothing is constant); medians over
``--runs`` runs, per call, in wall and CPU time of this process:

* the kinematics (:func:`avsc.robot.spatial_step.pose_kinematics_into`) and its kernels;
  ``general:`` the general kernels it no longer calls, for comparison (``dJg/dq``, the full
  ``dJ/dq`` then ``J_dot``, ``N`` alone, ``dN/dq`` with the pseudo-inverse);
* the criterion (:func:`avsc.control.spatial_criterion.criterion_into`);
* the reference input (:func:`avsc.control.reference.reference_input_ws`), the law
  (:func:`avsc.control.controllers.avs.avs_law` with ``u = Je^T u*``) and the reference-model
  step (:func:`avsc.control.reference.reference_step_rows`);
* ``(loop overhead)``: the loop with no piece in it;
* ``controller step``: all of it in the order of :func:`avsc.sim.spatial_loop.run_spatial_chunk`
  (sphere state, measurement, kinematics, criterion, extended state, law, torques, reference
  step): what one control period costs on top of MuJoCo's stepping.

    python benchmarks/bench_spatial_step.py [--runs 7] [--calls 100000] [--json out.json]
"""
from __future__ import annotations

import time

import numpy as np
from numba import njit

from common import arguments, load_average, machine, save, summary

import avsc
from avsc.control.controllers import initial_kappa
from avsc.control.controllers.avs import avs_law
from avsc.control.spatial_criterion import criterion_into, new_criterion_work, posture_from_limits
from avsc.control.obstacles import obstacle_state as sphere_state, pack_obstacle
from avsc.control.reference import pack_path, reference_input_ws, reference_step_rows
from avsc.robot import spatial as S
from avsc.robot import spatial_null as SN
from avsc.robot.load import load_arm
from avsc.robot.spatial_step import new_work, pose_kinematics_into
from avsc.sim.models import criterion_row
from avsc.sim.spatial_loop import pack_law

PIECES = ("sphere_state", "frames", "jacobian", "jacobian_dot", "pose_task", "pose_task_dot",
          "null_space_rinv", "null_space_dq_chain", "N_dot", "capsules", "pose_kinematics_into",
          "criterion_into", "extended state", "reference_input_ws", "avs_law + Je^T u*", "reference_step_rows",
          "controller step", "(loop overhead)",
          "general: jacobian_dq", "general: pose_task_dq + J_dot", "general: null_space", "general: null_space_dq")


@njit(cache=False)   # compiled afresh: a cached copy would keep stale package kernels inlined
def _extended(n, m, sw, cw, dq, ovel, xs, Je):
    for a in range(6):
        xs[a] = sw.x[a]
        v = 0.0
        for j in range(n):
            Je[a, j] = sw.J[a, j]
            v += sw.J[a, j] * dq[j]
        xs[n + a] = v
    xs[6] = cw.h0[0]
    v = 0.0
    for j in range(n):
        Je[6, j] = cw.dh0[0, j]
        v += cw.dh0[0, j] * dq[j]
    for jo in range(m):
        for a in range(3):
            v += cw.dh0_dxo[0, jo, a] * ovel[jo, a]
    xs[n + 6] = v


@njit(cache=False)   # compiled afresh: a cached copy would keep stale package kernels inlined
def _torques(n, cp, xs, xm, r, kappa, ustar, dkappa, s, Je, tau_max, u):
    avs_law(cp, xs, xm, r, kappa, ustar, dkappa, s)
    for j in range(n):
        acc_j = 0.0
        for a in range(n):
            acc_j += Je[a, j] * ustar[a]
        u[j] = min(tau_max[j], max(-tau_max[j], acc_j))


@njit(cache=False)   # compiled afresh: a cached copy would keep stale package kernels inlined
def run(which, calls, t, kin, q0, dq0, R_ref, sw, cw, obs_rows, obs_rad, omask, crit, q_c, q_w,
        cp, path, ref_model, xm0, kappa, tau_max):
    n, m = q0.shape[0], obs_rows.shape[0]
    T = 1e-3
    q, dq = q0.copy(), dq0.copy()
    xm = xm0.copy()
    opos, ovel = np.empty((m, 3)), np.empty((m, 3))
    xs, Je = np.zeros(2 * n), np.zeros((n, n))
    r, Xd, dXd, ddXd = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    ustar, s, u, dkappa = np.empty(n), np.empty(n), np.empty(n), np.zeros(8)
    rws = np.zeros((10, 2 * n))
    dJg, dJ, dA, dAq = np.empty((n, 6, n)), np.empty((n, 6, n)), np.empty((3, 3, 3)), np.empty((n, 3, 3))
    G12, Jp, u6 = np.empty((6, 12)), np.empty((n, 6)), np.empty(6)
    for j in range(m):
        sphere_state(obs_rows[j], t, opos[j], ovel[j])
    pose_kinematics_into(kin, q, dq, R_ref, sw)
    criterion_into(kin, sw, q, opos, obs_rad, omask, crit, q_c, q_w, cw)
    _extended(n, m, sw, cw, dq, ovel, xs, Je)
    reference_input_ws(path, ref_model, t, r, Xd, dXd, ddXd)
    S.geometric_jacobian_dq_into(sw.p[n], sw.w, sw.o, dJg)
    acc = 0.0
    for k in range(calls):
        q[k % n] += 1e-9 if k % (2 * n) < n else -1e-9
        if which == 0:
            for j in range(m):
                sphere_state(obs_rows[j], t, opos[j], ovel[j])
        elif which == 1:
            S.frames_ws(kin, q, sw.R, sw.p, sw.w, sw.o, sw.s_Rb, sw.s_Rq)
        elif which == 2:
            S.geometric_jacobian_into(sw.p[n], sw.w, sw.o, sw.Jg)
        elif which == 3:
            S.geometric_jacobian_dot_into(sw.Jg, dq, sw.Jgd)
        elif which == 4:
            S.pose_task_ws(sw.R, sw.p, R_ref, sw.Jg, sw.x, sw.J, sw.s_E, sw.s_r, sw.s_A)
        elif which == 5:
            S.pose_task_dot_ws(sw.x, sw.J, sw.Jg, sw.Jgd, dq, sw.s_A, sw.Jd, sw.s_rd, sw.s_Ad)
        elif which == 6:
            SN.null_space_rinv_ws(sw.Jg, sw.N, sw.s_G, sw.s_M, sw.s_L, sw.s_y, sw.s_perm)
        elif which == 7:
            SN.null_space_dq_chain_ws(sw.Jg, sw.N, sw.s_G, sw.dN, sw.s_ts)
        elif which == 8:
            S.jacobian_dot_into(sw.dN, dq, sw.Nd)
        elif which == 9:
            S.capsule_points_into(kin, sw.R, sw.p, sw.cap_A, sw.cap_B)
        elif which == 10:
            pose_kinematics_into(kin, q, dq, R_ref, sw)
        elif which == 11:
            criterion_into(kin, sw, q, opos, obs_rad, omask, crit, q_c, q_w, cw)
        elif which == 12:
            _extended(n, m, sw, cw, dq, ovel, xs, Je)
        elif which == 13:
            reference_input_ws(path, ref_model, t, r, Xd, dXd, ddXd)
        elif which == 14:
            _torques(n, cp, xs, xm, r, kappa, ustar, dkappa, s, Je, tau_max, u)
        elif which == 15:
            reference_step_rows(path, ref_model, t, T, xm, r, rws)
            xm[0] = xm0[0]
        elif which == 16:
            for j in range(m):
                sphere_state(obs_rows[j], t, opos[j], ovel[j])
            pose_kinematics_into(kin, q, dq, R_ref, sw)
            criterion_into(kin, sw, q, opos, obs_rad, omask, crit, q_c, q_w, cw)
            _extended(n, m, sw, cw, dq, ovel, xs, Je)
            reference_input_ws(path, ref_model, t, r, Xd, dXd, ddXd)
            _torques(n, cp, xs, xm, r, kappa, ustar, dkappa, s, Je, tau_max, u)
            reference_step_rows(path, ref_model, t, T, xm, r, rws)
            for i in range(2 * n):
                xm[i] = xm0[i]
        elif which == 18:
            S.geometric_jacobian_dq_into(sw.p[n], sw.w, sw.o, dJg)
        elif which == 19:
            S.pose_task_dq_ws(sw.x, sw.J, sw.Jg, dJg, dJ, sw.s_A, dA, dAq)
            S.jacobian_dot_into(dJ, dq, sw.Jd)
        elif which == 20:
            SN.null_space_ws(sw.Jg, sw.N, sw.s_M, sw.s_y, sw.s_perm)
        elif which == 21:
            SN.null_space_dq_ws(sw.Jg, dJg, sw.N, sw.dN, G12, Jp, u6)
        acc += sw.x[0] + sw.dN[1, 0, 0] + cw.dh0[0, 0] + u[0] + xm[0] + r[0] + opos[0, 0]
    return acc


@njit(cache=False)   # compiled afresh: a cached copy would keep stale package kernels inlined
def controller_steps(calls, t, kin, q0, dq0, R_ref, sw, cw, obs_rows, obs_rad, omask, crit, q_c, q_w,
                     cp, path, ref_model, xm0, kappa, tau_max):
    """``calls`` controller steps (the ``controller step`` piece) through the stable entry points only."""
    n, m = q0.shape[0], obs_rows.shape[0]
    T = 1e-3
    q, dq = q0.copy(), dq0.copy()
    xm = xm0.copy()
    opos, ovel = np.empty((m, 3)), np.empty((m, 3))
    xs, Je = np.zeros(2 * n), np.zeros((n, n))
    r, Xd, dXd, ddXd = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    ustar, s, u, dkappa = np.empty(n), np.empty(n), np.empty(n), np.zeros(8)
    rws = np.zeros((10, 2 * n))
    acc = 0.0
    for k in range(calls):
        q[k % n] += 1e-9 if k % (2 * n) < n else -1e-9
        for j in range(m):
            sphere_state(obs_rows[j], t, opos[j], ovel[j])
        pose_kinematics_into(kin, q, dq, R_ref, sw)
        criterion_into(kin, sw, q, opos, obs_rad, omask, crit, q_c, q_w, cw)
        _extended(n, m, sw, cw, dq, ovel, xs, Je)
        reference_input_ws(path, ref_model, t, r, Xd, dXd, ddXd)
        _torques(n, cp, xs, xm, r, kappa, ustar, dkappa, s, Je, tau_max, u)
        reference_step_rows(path, ref_model, t, T, xm, r, rws)
        for i in range(2 * n):
            xm[i] = xm0[i]
        acc += u[0] + cw.dh0[0, 0]
    return acc


def setup(t: float = 2.5) -> dict:
    """The kernels' arguments at the ``panda`` scene's state at ``t`` [s]."""
    sc = avsc.load_scenario("panda")
    res = avsc.simulate(avsc.load_scenario("panda", [f"simulation.duration={t!r}"]))
    arm = load_arm("panda")
    n, c, mo = arm.n, arm.kin.cap_link.shape[0], len(sc.obstacles)
    sw = new_work(arm.kin)
    pose_kinematics_into(arm.kin, np.asarray(sc.robot.q0, float), np.zeros(n), np.eye(3), sw)
    R_ref = sw.R[n].copy()
    q_c, q_w = posture_from_limits(arm.q_min, arm.q_max)
    omask = np.zeros((mo, c))
    for j, ob in enumerate(sc.obstacles):
        for l in range(c):
            omask[j, l] = 1.0 if arm.kin.cap_link[l] + 1 in ob.links else 0.0
    fs = res.final_state
    return dict(t=res.t_end, kin=arm.kin, q0=fs["q"].copy(), dq0=fs["dq"].copy(), R_ref=R_ref, sw=sw,
                cw=new_criterion_work(n, mo, c),
                obs_rows=np.array([pack_obstacle(ob) for ob in sc.obstacles]).reshape(mo, 19),
                obs_rad=np.array([ob.radius for ob in sc.obstacles], float), omask=omask,
                crit=criterion_row(sc.criterion), q_c=q_c, q_w=q_w, cp=pack_law(sc.controller, n),
                path=pack_path(sc.reference), ref_model=np.asarray(sc.reference.model, float),
                xm0=np.asarray(fs["xm"], float).copy(), kappa=np.asarray(fs["kappa"], float).copy(),
                tau_max=np.asarray(arm.tau_max, float))


def main() -> None:
    args = arguments(__doc__, runs=7, calls=dict(type=int, default=100000))
    print("load average before:", load_average())
    kw = setup()
    t0 = time.perf_counter()
    for which in range(len(PIECES)):
        run(which, 1, **kw)
    print(f"first calls (compile or cache load): {time.perf_counter() - t0:.1f} s")
    print(f"state: t = {kw['t']:.3f} s, min clearance {kw['cw'].clear.min() * 1e3:.1f} mm")
    results = {}
    for which, name in enumerate(PIECES):
        times, cpu = [], []
        for _ in range(args.runs):
            t0, c0 = time.perf_counter(), time.process_time()
            run(which, args.calls, **kw)
            times.append((time.perf_counter() - t0) / args.calls * 1e6)
            cpu.append((time.process_time() - c0) / args.calls * 1e6)
        results[name] = summary(times)
        results[name + " (cpu)"] = summary(cpu)
        print(f"{name:>22}: {summary(times)['median']:.3f} µs wall, {summary(cpu)['median']:.3f} µs cpu "
              f"per call (median of {args.runs})")
    print("load average after:", load_average())
    save(args.json, {"machine": machine(), "us_per_call": results})


if __name__ == "__main__":
    main()

"""Compiled spatial kinematics for n = 7 (built-in Panda): µs per call.

Each kernel of :mod:`avsc.robot.spatial` and :mod:`avsc.robot.spatial_null` is
called ``--calls`` times from a compiled loop on a moving configuration; the
median over ``--runs`` runs is reported per call, as wall time and as CPU time
of this process (the machine is shared; CPU time is less sensitive to load).
``all`` is what one control step needs: frames, geometric Jacobian and its
q-derivative, the pose task and its derivative, ``J_dot``, ``N`` and
``dN/dq``, and the capsule end points; ``pose_kinematics_into`` is the same in
one call with a preallocated workspace.  For scale, MuJoCo's
``mj_kinematics`` + ``mj_jacSite`` called from Python (bindings included).

    python benchmarks/bench_spatial_kinematics.py [--runs 7] [--calls 20000] [--json out.json]
"""
from __future__ import annotations

import time

import numpy as np
from numba import njit

from common import arguments, load_average, machine, save, summary

from avsc.robot import spatial as S
from avsc.robot import spatial_null as SN
from avsc.robot.load import load_arm
from avsc.robot.spatial_step import new_work, pose_kinematics_into

KERNELS = ("frames", "jacobian", "jacobian_dq", "pose_task", "pose_task_dq", "null_space",
           "null_space_dq", "capsules", "all (separate calls)")


@njit(cache=False)   # compiled afresh: a cached copy would keep stale package kernels inlined
def run_step(calls, kin, q0, dq, R_ref, ws):
    n = q0.shape[0]
    q = q0.copy()
    acc = 0.0
    for k in range(calls):
        q[k % n] += 1e-4
        pose_kinematics_into(kin, q, dq, R_ref, ws)
        acc += ws.N[0, 0] + ws.dN[0, 0, 0]
    return acc


@njit(cache=False)   # compiled afresh: a cached copy would keep stale package kernels inlined
def run(which, calls, kin, q0, dq, R_ref, R, p, w, o, Jg, dJg, x, J, dJ, Jd, N, dN, A, B):
    n = q0.shape[0]
    q = q0.copy()
    acc = 0.0
    S.frames_into(kin, q, R, p, w, o)
    S.geometric_jacobian_into(p[n], w, o, Jg)
    S.geometric_jacobian_dq_into(p[n], w, o, dJg)
    S.pose_task_into(R, p, R_ref, Jg, x, J)
    S.pose_task_dq_into(x, J, Jg, dJg, dJ)
    SN.null_space_into(J, N)
    for k in range(calls):
        q[k % n] += 1e-4
        if which == 0 or which == 8:
            S.frames_into(kin, q, R, p, w, o)
        if which == 1 or which == 8:
            S.geometric_jacobian_into(p[n], w, o, Jg)
        if which == 2 or which == 8:
            S.geometric_jacobian_dq_into(p[n], w, o, dJg)
        if which == 3 or which == 8:
            S.pose_task_into(R, p, R_ref, Jg, x, J)
        if which == 4 or which == 8:
            S.pose_task_dq_into(x, J, Jg, dJg, dJ)
            S.jacobian_dot_into(dJ, dq, Jd)
        if which == 5 or which == 8:
            SN.null_space_into(J, N)
        if which == 6 or which == 8:
            SN.null_space_dq_into(J, dJ, N, dN)
        if which == 7 or which == 8:
            S.capsule_points_into(kin, R, p, A, B)
        acc += p[n, 0] + N[0, 0] + dN[0, 0, 0]
    return acc


def main() -> None:
    args = arguments(__doc__, runs=7, calls=dict(type=int, default=20000))
    arm = load_arm("panda")
    n, c = arm.n, arm.kin.cap_link.shape[0]
    bufs = dict(R=np.empty((n + 1, 3, 3)), p=np.empty((n + 1, 3)), w=np.empty((n, 3)), o=np.empty((n, 3)),
                Jg=np.empty((6, n)), dJg=np.empty((n, 6, n)), x=np.empty(6), J=np.empty((6, n)),
                dJ=np.empty((n, 6, n)), Jd=np.empty((6, n)), N=np.empty((n, 1)), dN=np.empty((n, n, 1)),
                A=np.empty((c, 3)), B=np.empty((c, 3)))
    q0 = arm.q_home + 0.1
    dq = np.linspace(-0.5, 0.5, n)
    print("load average before:", load_average())
    t0 = time.perf_counter()
    run(8, 1, arm.kin, q0, dq, np.eye(3), **bufs)
    print(f"first call (compile or cache load): {time.perf_counter() - t0:.1f} s")
    results = {}
    for which, name in enumerate(KERNELS):
        times, cpu = [], []
        for _ in range(args.runs):
            t0, c0 = time.perf_counter(), time.process_time()
            run(which, args.calls, arm.kin, q0, dq, np.eye(3), **bufs)
            times.append((time.perf_counter() - t0) / args.calls * 1e6)
            cpu.append((time.process_time() - c0) / args.calls * 1e6)
        results[name] = summary(times)
        results[name + " (cpu)"] = summary(cpu)
        print(f"{name:>22}: {results[name]['median']:.3f} µs wall, {summary(cpu)['median']:.3f} µs cpu "
              f"per call (median of {args.runs})")
    ws = new_work(arm.kin)
    run_step(1, arm.kin, q0, dq, np.eye(3), ws)
    times, cpu = [], []
    for _ in range(args.runs):
        t0, c0 = time.perf_counter(), time.process_time()
        run_step(args.calls, arm.kin, q0, dq, np.eye(3), ws)
        times.append((time.perf_counter() - t0) / args.calls * 1e6)
        cpu.append((time.process_time() - c0) / args.calls * 1e6)
    results["pose_kinematics_into"] = summary(times)
    results["pose_kinematics_into (cpu)"] = summary(cpu)
    print(f"pose_kinematics_into (one call, workspace): {summary(times)['median']:.3f} µs wall, "
          f"{summary(cpu)['median']:.3f} µs cpu per call")
    import mujoco
    m = arm.model
    d = mujoco.MjData(m)
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    times, cpu = [], []
    for _ in range(args.runs):
        t0, c0 = time.perf_counter(), time.process_time()
        for k in range(args.calls // 10):
            d.qpos[k % n] += 1e-4
            mujoco.mj_kinematics(m, d)
            mujoco.mj_jacSite(m, d, jp, jr, 0)
        times.append((time.perf_counter() - t0) / (args.calls // 10) * 1e6)
        cpu.append((time.process_time() - c0) / (args.calls // 10) * 1e6)
    results["mujoco_kinematics_jacSite_from_python"] = summary(times)
    results["mujoco_kinematics_jacSite_from_python (cpu)"] = summary(cpu)
    print(f"MuJoCo mj_kinematics + mj_jacSite from Python: {summary(times)['median']:.3f} µs wall, "
          f"{summary(cpu)['median']:.3f} µs cpu per call")
    print("load average after:", load_average())
    save(args.json, {"machine": machine(), "us_per_call": results})


if __name__ == "__main__":
    main()

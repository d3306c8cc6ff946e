"""Latency of ``avsc.Controller.step`` called from Python, with the dispatch / law breakdown.

The step is called ``--calls`` times (default 100,000) along the scenario's own
closed loop (the plant is stepped between calls, outside the timing: the compiled RK4
plant for a planar arm, the scene's MuJoCo plant with the arm's firmware gravity
compensation for a spatial one such as ``panda``), so the law sees the states it
meets in a run.  Each call is timed with ``perf_counter_ns``; p50 / p99 / p99.9 and
the maximum are reported.

Breakdown: the recorded measurements are replayed on a fresh controller (so it goes
through the same states), ``--runs`` times each way:

* *law*: the compiled step alone, called from compiled code, each call timed there
  (``clock_gettime``, about 20 ns a reading), per-call median;
* *dispatch*: the compiled step called from Python (numba's argument unboxing), per-call
  median, minus the law;
* *wrapper*: ``Controller.step`` (time and shape checks), per-call median, minus the
  direct call.

Medians per call rather than means, because on a loaded machine a mean mostly measures
the time slices lost to other processes.  The means are printed too.

    python benchmarks/bench_step.py [--scenario paper|panda] [--calls 100000] [--runs 3] [--json out.json]
"""
from __future__ import annotations

import ctypes
import time

import numpy as np
from numba import njit

from common import arguments, load_average, measured, save

from avsc.control.deployed import controller_step
from avsc.control.obstacles import obstacle_state
from avsc.control.spatial_deployed import spatial_controller_step
from avsc.deploy.controller import Controller
from avsc.robot.plant import rk4_step
from avsc.sim.engines.native import address_to_voidptr
from avsc.scenario import load_scenario
from avsc.sim.models import build_models

_libc = ctypes.CDLL(None)
_clock_gettime = _libc.clock_gettime
_clock_gettime.argtypes = [ctypes.c_int, ctypes.c_void_p]
_clock_gettime.restype = ctypes.c_int
CLOCK_MONOTONIC = 1


@njit
def _now(ts):
    """``CLOCK_MONOTONIC`` [ns] from compiled code (``ts``: a (2,) int64 scratch ``timespec``)."""
    _clock_gettime(CLOCK_MONOTONIC, address_to_voidptr(ts.ctypes.data))
    return ts[0] * 1_000_000_000 + ts[1]


@njit
def replay_steps(step, fb, ib, ts, Q, DQ, OP, OV, out, clk):
    """Compiled steps (planar or spatial ``step``) on recorded measurements, each timed into ``out`` [ns]."""
    for k in range(out.shape[0]):
        a = _now(clk)
        step(fb, ib, ts[k], Q[k], DQ[k], OP[k], OV[k])
        out[k] = _now(clk) - a


def _percentiles(ns: np.ndarray) -> dict:
    p50, p99, p999 = np.percentile(ns, [50, 99, 99.9]) / 1e3
    return {"p50_us": p50, "p99_us": p99, "p99_9_us": p999, "max_us": ns.max() / 1e3, "calls": int(ns.size)}


class _Record:
    """The measurements given to the step, call by call."""

    def __init__(self, calls: int, n: int, m: int, dim: int):
        self.t = np.empty(calls)
        self.q, self.dq = np.empty((calls, n)), np.empty((calls, n))
        self.op, self.ov = np.empty((calls, m, dim)), np.empty((calls, m, dim))

    def put(self, k, t, q, dq, op, ov):
        self.t[k] = t
        self.q[k], self.dq[k], self.op[k], self.ov[k] = q, dq, op, ov


def along_trajectory(sc, calls: int) -> tuple[np.ndarray, _Record]:
    """Per-call times [ns] of ``Controller.step`` along the closed loop (planar arm, compiled RK4 plant)."""
    md = build_models(sc)
    ctl = Controller.from_scenario(sc)
    q, dq = md.q0.copy(), md.dq0.copy()
    ctl.reset(q, dq, 0.0)
    opos, ovel = np.empty((md.m, 2)), np.empty((md.m, 2))
    rec = _Record(calls, ctl.n, ctl.m, 2)
    ns = np.empty(calls, dtype=np.int64)
    clock = time.perf_counter_ns
    for k in range(calls):
        t = k * md.T
        for j in range(md.m):
            obstacle_state(md.obs_rows[j], t, opos[j], ovel[j])
        rec.put(k, t, q, dq, opos, ovel)
        a = clock()
        tau = ctl.step(t, q, dq, opos, ovel)
        ns[k] = clock() - a
        rk4_step(md.plant_dyn, md.plant_g, md.plant_visc, md.plant_coul, md.plant_vc, q, dq, tau, md.T, md.substeps)
        if not np.isfinite(q).all():  # pragma: no cover
            raise SystemExit(f"the closed loop diverged at t = {t:.3f} s")
    return ns, rec


def along_trajectory_spatial(sc, calls: int) -> tuple[np.ndarray, _Record]:
    """Per-call times [ns] of ``Controller.step`` along the closed loop with the scene's MuJoCo plant."""
    import mujoco

    from avsc.control.obstacles import obstacle_state as sphere_state, pack_obstacle
    from avsc.robot.load import load_arm
    from avsc.sim.spatial_loop import build_plant

    rb = sc.robot
    arm = load_arm(rb.model, joints=rb.joints, end_effector=rb.end_effector, capsules=rb.capsules,
                   capsule_radius=rb.capsule_radius, package_paths=rb.package_paths)
    m, d = build_plant(sc, arm)               # the plant side, with the arm's gravity compensation
    d.qpos[:], d.qvel[:] = rb.q0, rb.dq0
    mujoco.mj_forward(m, d)
    ctl = Controller.from_scenario(sc)
    rows = np.array([pack_obstacle(ob) for ob in sc.obstacles]).reshape(-1, 19)
    mo = rows.shape[0]
    opos, ovel = np.zeros((mo, 3)), np.zeros((mo, 3))
    q, dq = d.qpos.copy(), d.qvel.copy()
    ctl.reset(q, dq, 0.0)
    T, substeps = sc.simulation.control_period, sc.simulation.plant_substeps
    rec = _Record(calls, ctl.n, mo, 3)
    ns = np.empty(calls, dtype=np.int64)
    clock = time.perf_counter_ns
    for k in range(calls):
        t = k * T
        for j in range(mo):
            sphere_state(rows[j], t, opos[j], ovel[j])
        q[:], dq[:] = d.qpos, d.qvel
        rec.put(k, t, q, dq, opos, ovel)
        a = clock()
        tau = ctl.step(t, q, dq, opos, ovel)
        ns[k] = clock() - a
        d.ctrl[:] = tau
        d.mocap_pos[:] = opos
        for _ in range(substeps):
            mujoco.mj_step(m, d)
        if not np.isfinite(d.qpos).all():  # pragma: no cover
            raise SystemExit(f"the closed loop diverged at t = {t:.3f} s")
    return ns, rec


def _fresh(sc, rec: _Record) -> Controller:
    ctl = Controller.from_scenario(sc)
    ctl.reset(rec.q[0], rec.dq[0], 0.0)
    return ctl


def replay(sc, rec: _Record) -> dict:
    """Per-call medians and means [us] of the law alone, the direct compiled call and ``Controller.step``."""
    calls = rec.t.size
    step = spatial_controller_step if sc.robot.spatial else controller_step
    clock = time.perf_counter_ns
    # the law alone, from compiled code, each call timed there
    ctl = _fresh(sc, rec)
    args = (rec.t, rec.q, rec.dq, rec.op, rec.ov)
    clk = np.zeros(2, np.int64)
    law = np.empty(calls, dtype=np.int64)
    replay_steps(step, ctl._fb, ctl._ib, *args, law, clk)
    # the compiled step called from Python
    ctl = _fresh(sc, rec)
    direct = np.empty(calls, dtype=np.int64)
    for k in range(calls):
        t, q, dq, op, ov = rec.t[k], rec.q[k], rec.dq[k], rec.op[k], rec.ov[k]
        fb, ib = ctl._fb, ctl._ib
        a = clock()
        step(fb, ib, t, q, dq, op, ov)
        direct[k] = clock() - a
    # Controller.step
    ctl = _fresh(sc, rec)
    wrapped = np.empty(calls, dtype=np.int64)
    for k in range(calls):
        t, q, dq, op, ov = float(rec.t[k]), rec.q[k], rec.dq[k], rec.op[k], rec.ov[k]
        a = clock()
        ctl.step(t, q, dq, op, ov)
        wrapped[k] = clock() - a
    us = 1e-3
    return {"law_median_us": float(np.median(law)) * us, "direct_median_us": float(np.median(direct)) * us,
            "step_median_us": float(np.median(wrapped)) * us, "law_mean_us": float(law.mean()) * us,
            "direct_mean_us": float(direct.mean()) * us, "step_mean_us": float(wrapped.mean()) * us}


def main() -> None:
    args = arguments(__doc__, runs=3, runs_help="repeats of the breakdown replays", scenario=dict(default="paper"),
                     calls=dict(type=int, default=100_000))
    load_before = load_average()
    sc = load_scenario(args.scenario)
    duration = args.calls * sc.simulation.control_period
    sc = load_scenario(args.scenario, [f"simulation.duration={duration!r}"])
    run = along_trajectory_spatial if sc.robot.spatial else along_trajectory
    run(sc, 200)  # compile / load
    ns, rec = run(sc, args.calls)
    step = _percentiles(ns)
    reps = [replay(sc, rec) for _ in range(args.runs)]
    br = {k: float(np.median([r[k] for r in reps])) for k in reps[0]}
    payload = measured(load_before, {
        "scenario": args.scenario,
        "step_along_trajectory": step,
        "law_us": br["law_median_us"],
        "dispatch_us": br["direct_median_us"] - br["law_median_us"],
        "wrapper_us": br["step_median_us"] - br["direct_median_us"],
        "replays": reps,
    })
    print(f"Controller.step on {args.scenario}, {step['calls']} calls along the closed loop: "
          f"p50 {step['p50_us']:.2f} us, p99 {step['p99_us']:.2f} us, p99.9 {step['p99_9_us']:.2f} us, "
          f"max {step['max_us']:.0f} us")
    print(f"breakdown (per-call medians, median of {args.runs} replays): law {br['law_median_us']:.2f} us, "
          f"dispatch {payload['dispatch_us']:.2f} us, Python wrapper (checks) {payload['wrapper_us']:.2f} us; "
          f"step {br['step_median_us']:.2f} us")
    print(f"means: law {br['law_mean_us']:.2f} us, direct call {br['direct_mean_us']:.2f} us, "
          f"step {br['step_mean_us']:.2f} us")
    save(args.json, payload)


if __name__ == "__main__":
    main()

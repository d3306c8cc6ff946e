"""Latency of ``avsc.Controller.step`` called from Python, with the dispatch / law breakdown.

The step is called ``--calls`` times (default 100,000) along the scenario's own
closed loop (the compiled plant is stepped between calls, outside the timing),
so the law sees the states it meets in a run.  Each call is timed with
``perf_counter_ns``; p50 / p99 / p99.9 and the maximum are reported.

Breakdown (medians, measured in the same run):

* *law*: the compiled step alone, called ``--calls`` times from compiled code
  on the state reached at the end (per call: total / calls);
* *dispatch*: calling the compiled step from Python (numba's argument
  unboxing and checks) minus the law;
* *wrapper*: ``Controller.step`` (time and shape checks) minus the direct call.

    python benchmarks/bench_step.py [--scenario paper] [--calls 100000] [--runs 5] [--json out.json]
"""
from __future__ import annotations

import argparse
import time

import numpy as np
from numba import njit

from common import load_average, machine, save

from avsc.control.deployed import controller_step
from avsc.deploy.controller import Controller
from avsc.sim.models import build_models
from avsc.control.obstacles import obstacle_state
from avsc.robot.plant import rk4_step
from avsc.scenario import load_scenario


@njit(cache=True)
def law_only(buf, offs, shp, code, t0, T, q, dq, opos, ovel, calls):
    """``calls`` compiled steps at fixed measurements, the clock advancing by ``T``."""
    acc = 0.0
    for k in range(calls):
        controller_step(buf, offs, shp, code, t0 + k * T, q, dq, opos, ovel)
        acc += buf[0]
    return acc


def _percentiles(ns: np.ndarray) -> dict:
    p50, p99, p999 = np.percentile(ns, [50, 99, 99.9]) / 1e3
    return {"p50_us": p50, "p99_us": p99, "p99_9_us": p999, "max_us": ns.max() / 1e3, "calls": int(ns.size)}


def along_trajectory(sc, calls: int) -> tuple[np.ndarray, Controller, tuple]:
    """Per-call times [ns] of ``Controller.step`` along the closed loop."""
    md = build_models(sc)
    ctl = Controller.from_scenario(sc)
    q, dq = md.q0.copy(), md.dq0.copy()
    ctl.reset(q, dq, 0.0)
    opos, ovel = np.empty((md.m, 2)), np.empty((md.m, 2))
    ns = np.empty(calls, dtype=np.int64)
    clock = time.perf_counter_ns
    for k in range(calls):
        t = k * md.T
        for j in range(md.m):
            obstacle_state(md.obs_rows[j], t, opos[j], ovel[j])
        a = clock()
        tau = ctl.step(t, q, dq, opos, ovel)
        ns[k] = clock() - a
        rk4_step(md.plant_dyn, md.plant_g, md.plant_visc, md.plant_coul, md.plant_vc, q, dq, tau, md.T, md.substeps)
        if not np.isfinite(q).all():  # pragma: no cover
            raise SystemExit(f"the closed loop diverged at t = {t:.3f} s")
    return ns, ctl, (q, dq, opos, ovel)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper")
    ap.add_argument("--calls", type=int, default=100_000)
    ap.add_argument("--runs", type=int, default=5, help="repeats of the breakdown measurements")
    ap.add_argument("--json")
    args = ap.parse_args()
    load_before = load_average()
    sc = load_scenario(args.scenario)
    duration = args.calls * sc.simulation.control_period
    sc = load_scenario(args.scenario, [f"simulation.duration={duration!r}"])
    along_trajectory(sc, 200)  # compile / load
    ns, ctl, (q, dq, opos, ovel) = along_trajectory(sc, args.calls)
    step = _percentiles(ns)

    T = ctl.T
    t0 = ctl.state()["t"][0] + T
    law_only(ctl._buf, ctl._offs, ctl._shp, ctl._code, t0, T, q, dq, opos, ovel, 10)
    law, direct, wrapped = [], [], []
    n_small = min(args.calls, 20_000)
    for _ in range(args.runs):
        t0 = ctl.state()["t"][0] + T
        a = time.perf_counter()
        law_only(ctl._buf, ctl._offs, ctl._shp, ctl._code, t0, T, q, dq, opos, ovel, args.calls)
        law.append((time.perf_counter() - a) / args.calls)
        t0 = ctl.state()["t"][0] + T
        a = time.perf_counter()
        for k in range(n_small):
            controller_step(ctl._buf, ctl._offs, ctl._shp, ctl._code, t0 + k * T, q, dq, opos, ovel)
        direct.append((time.perf_counter() - a) / n_small)
        t0 = ctl.state()["t"][0] + T
        a = time.perf_counter()
        for k in range(n_small):
            ctl.step(t0 + k * T, q, dq, opos, ovel)
        wrapped.append((time.perf_counter() - a) / n_small)
    law_us, direct_us, wrapped_us = (float(np.median(x)) * 1e6 for x in (law, direct, wrapped))
    payload = {
        "machine": machine(),
        "load_average_before": load_before,
        "load_average_after": load_average(),
        "scenario": args.scenario,
        "step_along_trajectory": step,
        "law_us": law_us,
        "dispatch_us": direct_us - law_us,
        "wrapper_us": wrapped_us - direct_us,
        "step_mean_fixed_state_us": wrapped_us,
    }
    print(f"load average before/after: {load_before} / {payload['load_average_after']}")
    print(f"Controller.step on {args.scenario}, {step['calls']} calls along the closed loop: "
          f"p50 {step['p50_us']:.2f} us, p99 {step['p99_us']:.2f} us, p99.9 {step['p99_9_us']:.2f} us, "
          f"max {step['max_us']:.0f} us")
    print(f"breakdown (medians of {args.runs}): law {law_us:.2f} us, dispatch {direct_us - law_us:.2f} us, "
          f"Python wrapper (checks) {wrapped_us - direct_us:.2f} us; mean step {wrapped_us:.2f} us")
    save(args.json, payload)


if __name__ == "__main__":
    main()

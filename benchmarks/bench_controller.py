"""The controller alone: u from a measured state, n = 3 (the paper's arm).

Two compiled measurements of :func:`avsc.sim.loop.controller_sample_ws` (obstacle
states, measurement, ``X, Xdot, Je`` of eqs. 1-3, ``r``, the law (13)-(16),
actuation):

* *marginal*: the paper's closed loop run as usual, and run again with the
  controller evaluated twice per step (the second evaluation sees the same
  inputs and rewrites the same outputs, so the trajectory is unchanged); the
  difference per step is the controller's cost along the real trajectory;
* *fixed state*: the controller called for 200,000 successive periods on the
  state reached at t = 10 s (obstacle and reference move with k).

Plus the cost of calling the public :func:`avsc.sim.loop.controller_sample` from
Python once per step (what a Python-driven plant pays).

    python benchmarks/bench_controller.py [--runs 5] [--json out.json]
"""
from __future__ import annotations

import importlib
import time

import numpy as np
from numba import njit

from common import arguments, load_average, measured, repeat, save, summary

from avsc.sim import loop
from avsc.control.borrow import borrowed
from avsc.sim.models import build_models, column_names
from avsc.robot.plant import rk4_step_ws
from avsc.scenario import load_scenario

sim = importlib.import_module("avsc.sim.simulate")


@njit(cache=True)
def closed_loop(k0, k1, ctrl, plant, loopset, state, log, ws, evaluations):
    """:func:`avsc.sim.loop.run_chunk_ws` with the controller evaluated ``evaluations`` times per step."""
    ctrl, plant, loopset = borrowed(ctrl), borrowed(plant), borrowed(loopset)
    state, log, ws = borrowed(state), borrowed(log), borrowed(ws)
    T = loopset[0]
    n_logged = 0
    for k in range(k0, k1):
        for _ in range(evaluations):
            loop.controller_sample_ws(k, ctrl, loopset, state, ws.tau, ws.opos, ws.ovel, ws.X, ws.ctrl, False)
        if k % loopset[1] == 0:
            loop.log_sample_ws(log[n_logged], k, ctrl, loopset, state, ws.tau, ws.opos, ws.X, ws.ctrl, False)
            n_logged += 1
        rk4_step_ws(plant[0], plant[1], plant[2], plant[3], plant[4], state[0], state[1], ws.tau, T, plant[5], ws.plant)
        loop.advance_controller_state_ws(k, ctrl, loopset, state, ws.ctrl)
    return n_logged


@njit(cache=True)
def controller_only(k0, k1, ctrl, loopset, state, ws):
    """The controller for periods ``k0 <= k < k1`` on a fixed measured state."""
    ctrl, loopset, state, ws = borrowed(ctrl), borrowed(loopset), borrowed(state), borrowed(ws)
    acc = 0.0
    for k in range(k0, k1):
        loop.controller_sample_ws(k, ctrl, loopset, state, ws.tau, ws.opos, ws.ovel, ws.X, ws.ctrl, False)
        acc += ws.tau[0]
    return acc


def _setup(sc):
    md = build_models(sc)
    st = sim._initial_state(md)
    tup = sim.loop_tuples(md, st)
    log = np.zeros((md.n_steps // md.log_every + 1, len(column_names(md.n, md.m))))
    return md, st, tup, log


def main() -> None:
    args = arguments(__doc__)
    load_before = load_average()
    sc = load_scenario("paper")

    def run(evaluations):
        md, st, (ctrl, plant, loopset, state), log = _setup(sc)
        ws = loop.loop_workspace(md.n, md.m)
        t0 = time.perf_counter()
        closed_loop(0, md.n_steps, ctrl, plant, loopset, state, log, ws, evaluations)
        return time.perf_counter() - t0, log, st

    run(1), run(2)  # compile / load
    t1 = [run(1)[0] for _ in range(args.runs)]
    t2 = [run(2)[0] for _ in range(args.runs)]
    _, log1, st1 = run(1)
    _, log2, st2 = run(2)
    cols = column_names(3, 1)
    same = np.array_equal(log1[:, : cols.index("energy")], log2[:, : cols.index("energy")])
    n_steps = sc.simulation.n_steps
    marginal = (np.median(t2) - np.median(t1)) / n_steps

    # fixed state: the one reached at t = 10 s
    md, st, (ctrl, plant, loopset, state), log = _setup(load_scenario("paper", ["simulation.duration=10"]))
    ws = loop.loop_workspace(md.n, md.m)
    closed_loop(0, md.n_steps, ctrl, plant, loopset, state, log, ws, 1)
    K = 200_000
    controller_only(0, 10, ctrl, loopset, state, ws)
    fixed = summary(repeat(lambda: controller_only(md.n_steps, md.n_steps + K, ctrl, loopset, state, ws), args.runs))

    # from Python, the public allocating kernel
    tau, X = np.empty(md.n), np.empty(md.n)
    opos, ovel = np.empty((md.m, 2)), np.empty((md.m, 2))
    loop.controller_sample(0, ctrl, loopset, state, tau, opos, ovel, X)
    P = 20_000
    t0 = time.perf_counter()
    for k in range(P):
        loop.controller_sample(k, ctrl, loopset, state, tau, opos, ovel, X)
    python_call = (time.perf_counter() - t0) / P

    payload = measured(load_before, {
        "closed_loop_1_eval_s": summary(t1),
        "closed_loop_2_evals_s": summary(t2),
        "trajectory_unchanged_by_second_eval": bool(same),
        "controller_marginal_us": marginal * 1e6,
        "controller_fixed_state_us": fixed["median"] / K * 1e6,
        "controller_from_python_us": python_call * 1e6,
    })
    print(
        f"closed loop, 20 s: 1 controller evaluation per step {np.median(t1):.3f} s, 2 evaluations {np.median(t2):.3f} s"
        f" (trajectory unchanged: {same})"
    )
    print(f"controller, marginal cost along the paper trajectory: {marginal * 1e9:.0f} ns")
    print(f"controller, fixed state at t = 10 s, {K} periods: {fixed['median'] / K * 1e9:.0f} ns per call")
    print(f"controller_sample called from Python (dispatch + workspace allocation): {python_call * 1e6:.2f} us per call")
    save(args.json, payload)


if __name__ == "__main__":
    main()

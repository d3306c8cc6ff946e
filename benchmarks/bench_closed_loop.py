"""The paper's closed loop three ways, side by side, in one run.

(a) ours: :func:`avsc.simulate`, the compiled loop (plant, controller, reference model, log);
(b) the plant stepped by MuJoCo through its Python API (``mujoco.mj_step``, RK4 at
    the control period), our compiled controller called from Python every step
    (:func:`avsc.sim.loop.controller_sample`, ``log_sample``, ``advance_controller_state``);
(c) the plain NumPy implementation :mod:`avsc.sim.oracle`.

Each is timed as the median of ``--runs`` runs after one warm-up run, and
reported per control step; (b) and (c) run shorter durations than (a) (a
Python loop costs the same per step at any duration).  The script also
checks that (b) and (c) follow the same trajectory as (a).

    python benchmarks/bench_closed_loop.py [--runs 5] [--b-duration 2] [--c-duration 0.2] [--json out.json]
"""
from __future__ import annotations

import importlib
import time

import numpy as np

from common import arguments, load_average, measured, repeat, save, summary

import avsc
from avsc.sim import loop, oracle
from avsc.sim.models import build_models, column_names
from avsc.scenario import load_scenario

sim = importlib.import_module("avsc.sim.simulate")


def run_ours(sc):
    return avsc.simulate(sc)


def run_mujoco(sc):
    """The closed loop with MuJoCo as the plant; returns the logged rows."""
    import mujoco
    from avsc.robot.mjcf import arm_mjcf

    md = build_models(sc)
    st = sim._initial_state(md)
    ctrl, plant, loopset, state = sim.loop_tuples(md, st)
    model = mujoco.MjModel.from_xml_string(arm_mjcf(sc))
    data = mujoco.MjData(model)
    q, dq = state[0], state[1]
    data.qpos[:] = q
    data.qvel[:] = dq
    log = np.zeros((-(-md.n_steps // md.log_every), len(column_names(md.n, md.m))))
    tau, X = np.empty(md.n), np.empty(md.n)
    opos, ovel = np.empty((md.m, 2)), np.empty((md.m, 2))
    row = 0
    for k in range(md.n_steps):
        q[:] = data.qpos
        dq[:] = data.qvel
        loop.controller_sample(k, ctrl, loopset, state, tau, opos, ovel, X)
        if k % md.log_every == 0:
            loop.log_sample(log[row], k, ctrl, loopset, state, tau, opos, X)
            row += 1
        data.ctrl[:] = tau
        mujoco.mj_step(model, data)
        loop.advance_controller_state(k, ctrl, loopset, state)
        q[:] = data.qpos
        dq[:] = data.qvel
        if loop.check_state(loopset, state)[0] != loop.STATUS_OK:
            raise RuntimeError(f"the MuJoCo loop diverged at step {k}")
    return log[:row]


def mujoco_parts(sc, steps: int) -> dict:
    """Per-step cost [s] of the pieces of (b): ``mj_step`` alone, and each of our calls from Python."""
    import mujoco
    from avsc.robot.mjcf import arm_mjcf

    md = build_models(sc)
    st = sim._initial_state(md)
    ctrl, plant, loopset, state = sim.loop_tuples(md, st)
    model = mujoco.MjModel.from_xml_string(arm_mjcf(sc))
    data = mujoco.MjData(model)
    tau, X = np.zeros(md.n), np.empty(md.n)
    opos, ovel = np.empty((md.m, 2)), np.empty((md.m, 2))
    row = np.zeros(len(column_names(md.n, md.m)))
    out = {}
    t0 = time.perf_counter()
    for _ in range(steps):
        data.ctrl[:] = tau
        mujoco.mj_step(model, data)
    out["mj_step"] = (time.perf_counter() - t0) / steps
    for name, call in (
        ("controller_sample", lambda k: loop.controller_sample(k, ctrl, loopset, state, tau, opos, ovel, X)),
        ("log_sample (every step)", lambda k: loop.log_sample(row, k, ctrl, loopset, state, tau, opos, X)),
        ("advance_controller_state", lambda k: loop.advance_controller_state(k, ctrl, loopset, state)),
        ("check_state", lambda k: loop.check_state(loopset, state)),
    ):
        t0 = time.perf_counter()
        for k in range(steps):
            call(k)
        out[name] = (time.perf_counter() - t0) / steps
    return out


def main() -> None:
    args = arguments(__doc__, b_duration=dict(type=float, default=2.0, help="simulated time of (b) [s]"),
                     c_duration=dict(type=float, default=0.2, help="simulated time of (c) [s]"))

    load_before = load_average()
    sc_a = load_scenario("paper")
    sc_b = load_scenario("paper", [f"simulation.duration={args.b_duration}"])
    sc_c = load_scenario("paper", [f"simulation.duration={args.c_duration}"])
    steps = {k: s.simulation.n_steps for k, s in (("a", sc_a), ("b", sc_b), ("c", sc_c))}

    # agreement: (b) and (c) follow (a)'s trajectory
    ref_b = run_ours(sc_b)
    got_b = run_mujoco(sc_b)
    _, got_c = oracle.simulate(sc_c)
    ref_c = run_ours(sc_c)
    dev_b = float(np.max(np.abs(got_b[:, [ref_b.columns.index("x"), ref_b.columns.index("y")]] - ref_b.x)))
    dev_c = float(np.max(np.abs(got_c - ref_c.data) / (1.0 + np.abs(ref_c.data))))

    times = {
        "a": summary(repeat(lambda: run_ours(sc_a), args.runs)),
        "b": summary(repeat(lambda: run_mujoco(sc_b), args.runs)),
        "c": summary(repeat(lambda: oracle.simulate(sc_c), args.runs)),
    }
    per_step = {k: times[k]["median"] / steps[k] for k in times}
    parts = mujoco_parts(sc_b, 20_000)
    payload = measured(load_before, {
        "steps": steps,
        "times_s": times,
        "per_step_us": {k: v * 1e6 for k, v in per_step.items()},
        "ratio_b_over_a": per_step["b"] / per_step["a"],
        "ratio_c_over_a": per_step["c"] / per_step["a"],
        "mujoco_loop_parts_us": {k: v * 1e6 for k, v in parts.items()},
        "max_xy_deviation_b_vs_a_m": dev_b,
        "max_rel_deviation_c_vs_a": dev_c,
    })
    labels = {"a": "(a) ours, compiled", "b": "(b) MuJoCo plant + our controller", "c": "(c) NumPy"}
    for k in ("a", "b", "c"):
        t = times[k]
        print(
            f"{labels[k]:36s} {steps[k]:7d} steps  median {t['median']:8.3f} s  "
            f"(min {t['min']:.3f}, max {t['max']:.3f})  {per_step[k] * 1e6:9.2f} us/step"
        )
    print(f"(b)/(a) = {payload['ratio_b_over_a']:.1f}   (c)/(a) = {payload['ratio_c_over_a']:.0f}")
    print("(b) per step: " + ", ".join(f"{k} {v:.2f} us" for k, v in payload["mujoco_loop_parts_us"].items()))
    print(f"(b) vs (a): max |x - x_a| = {dev_b:.2e} m over {args.b_duration} s;  (c) vs (a): max rel. diff {dev_c:.1e}")
    save(args.json, payload)


if __name__ == "__main__":
    main()

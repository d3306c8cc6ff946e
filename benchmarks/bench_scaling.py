"""Per-step cost against the number of links n = 3, 5, 7, 10, one obstacle per link.

Two measurements for each n:

* the closed loop (:func:`avsc.simulate`), 2 s at 10 kHz, on an arm of n
  equal links (1.5 m in all, 1 kg each, uniform rods) whose obstacle j
  bounces onto link j (eq. 49 at the link's middle), with 50 N m torque
  limits and 1 N m s/rad joint damping.  The paper's gains are tuned for its
  3-link arm; the limits and the damping keep the state bounded for every n,
  which is all a timing needs (tracking quality is printed, not judged);
* the controller alone on a fixed bent pose with *every* obstacle within the
  barrier's range of its link, the worst case of the criterion: each such
  pair adds a rank-one update of the n x n Hessian.

The growth exponent is the least-squares slope of log(cost) against log(n).

    python benchmarks/bench_scaling.py [--runs 5] [--json out.json]
"""
from __future__ import annotations

import importlib

import numpy as np

from common import arguments, load_average, measured, repeat, save, summary

from avsc import compute_metrics, simulate
from avsc.sim import loop
from avsc.sim.models import build_models
from avsc.scenario import load_scenario, validate

from bench_controller import controller_only

sim = importlib.import_module("avsc.sim.simulate")
NS = (3, 5, 7, 10)


def scaling_scenario(n: int, duration: float = 2.0):
    """The timing scenario for ``n`` links (module docstring)."""
    L = 1.5 / n
    d = load_scenario("paper", [f"simulation.duration={duration}"]).model_dump()
    d["name"] = f"scaling-n{n}"
    d["robot"].update(
        link_lengths=[L] * n, link_masses=[1.0] * n, link_com=[L / 2] * n, link_inertias=[L * L / 12] * n,
        q0=[0.0] * n, dq0=[0.0] * n, viscous_friction=[1.0] * n, coulomb_friction=[0.0] * n, torque_limits=[50.0] * n,
    )
    d["obstacles"] = [
        dict(motion="paper", position=[(j + 0.5) * L, 0.05], amplitude=0.2, radius=0.03, links=[j + 1]) for j in range(n)
    ]
    return validate(d)


def worst_case_state(n: int):
    """Loop tuples for ``n`` links in a bent pose with every obstacle 0.05 m from its link's middle."""
    sc = scaling_scenario(n)
    q = np.array([(-0.4 if i == 0 else 0.25 * (-1) ** i) for i in range(n)])
    th = np.cumsum(q)
    L = 1.5 / n
    P = np.vstack([np.zeros(2), np.cumsum(L * np.stack([np.cos(th), np.sin(th)], 1), axis=0)])
    mid = 0.5 * (P[:-1] + P[1:])
    normal = np.stack([-np.sin(th), np.cos(th)], 1)
    d = sc.model_dump()
    d["robot"]["q0"] = list(q)
    d["obstacles"] = [
        dict(motion="static", position=list(mid[j] + 0.08 * normal[j] * (-1) ** j), radius=0.03, links=[j + 1]) for j in range(n)
    ]
    sc = validate(d)
    md = build_models(sc)
    st = sim._initial_state(md)
    return sc, md, sim.loop_tuples(md, st)


def slope(ns, costs) -> float:
    return float(np.polyfit(np.log(ns), np.log(costs), 1)[0])


def main() -> None:
    args = arguments(__doc__)
    load_before = load_average()
    rows = []
    for n in NS:
        sc = scaling_scenario(n)
        res = simulate(sc)  # warm-up, and the run whose quality is printed
        met = compute_metrics(res)
        clear = np.stack([res.clearance(j)[:, j] for j in range(n)])
        t = summary(repeat(lambda: simulate(sc), args.runs))
        # controller alone, every pair within range
        scw, md, (ctrl, plant, loopset, state) = worst_case_state(n)
        ws = loop.loop_workspace(md.n, md.m)
        K = 100_000
        controller_only(0, 10, ctrl, loopset, state, ws)
        loop.controller_sample_ws(0, ctrl, loopset, state, ws.tau, ws.opos, ws.ovel, ws.X, ws.ctrl, False)
        in_range = int(np.sum(np.diag(ws.ctrl.clear) < scw.criterion.d0))
        tc = summary(repeat(lambda: controller_only(0, K, ctrl, loopset, state, ws), args.runs))
        rows.append(
            {
                "n": n,
                "status": res.status,
                "loop_per_step_us": t["median"] / sc.simulation.n_steps * 1e6,
                "loop_times_s": t,
                "rms_error_second_half_mm": met["rms_error_second_half_m"] * 1e3,
                "fraction_of_samples_obstacle_within_d0": float(np.mean(clear < sc.criterion.d0)),
                "controller_worst_case_ns": tc["median"] / K * 1e9,
                "controller_worst_case_pairs_in_range": in_range,
            }
        )
    ns = [r["n"] for r in rows]
    payload = measured(load_before, {
        "rows": rows,
        "loop_exponent": slope(ns, [r["loop_per_step_us"] for r in rows]),
        "controller_worst_case_exponent": slope(ns, [r["controller_worst_case_ns"] for r in rows]),
    })
    print(" n  status  loop us/step  (vs n=3)  rms 2nd half  within d0   controller worst case ns  (pairs in range)")
    base = rows[0]
    for r in rows:
        print(
            f"{r['n']:2d}  {r['status']:6s}  {r['loop_per_step_us']:12.2f}  {r['loop_per_step_us'] / base['loop_per_step_us']:8.2f}"
            f"  {r['rms_error_second_half_mm']:9.1f} mm  {r['fraction_of_samples_obstacle_within_d0']:9.2f}"
            f"  {r['controller_worst_case_ns']:24.0f}  ({r['controller_worst_case_pairs_in_range']})"
        )
    print(
        f"growth exponent (log-log slope): closed loop {payload['loop_exponent']:.2f}, "
        f"controller worst case {payload['controller_worst_case_exponent']:.2f}; (n/3)^2 at n = 10 is {(10 / 3) ** 2:.1f}"
    )
    save(args.json, payload)


if __name__ == "__main__":
    main()

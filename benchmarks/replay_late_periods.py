"""Replay the late periods of an ``avsc robot`` run offline, with each of the robot's holds.

``python benchmarks/replay_late_periods.py RUN_DIR [--filter-ms 3,10,30,100]``

``RUN_DIR`` is the robot's run folder of a planar scene (its ``scenario.toml`` and the
``runs_without_torque`` of its ``deploy.json``).  Without a wall clock, the scene's plant
and :class:`avsc.Controller` run the robot's rules: in a period listed there the controller
is not called (its next call covers the gap) and the robot applies either the last torque
received (``--hold last``) or the first-order low-pass filtered on-time torque
(``--hold filtered``, one run per time constant).  Prints, per hold, whether the run
diverged and when, else the RMS tracking error over the second half [mm], so that the late
periods' effect is separated from everything else of the real-time run
(``docs/studies/deploy.md``, "Why one stall ... made paper-1khz diverge").
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

import avsc
from avsc.control.obstacles import obstacle_state
from avsc.control.reference import desired
from avsc.robot.kinematics import link_points_into
from avsc.robot.plant import rk4_step
from avsc.sim.models import build_models


def replay(sc, missing: set, hold: str, tau_f: float = 0.01) -> str:
    """One offline run of ``sc`` with the periods in ``missing`` answered late; a one-line outcome."""
    md = build_models(sc)
    n, m, T, K = md.n, md.m, md.T, md.n_steps
    ctl = avsc.Controller.from_scenario(sc)
    q, dq = md.q0.copy(), md.dq0.copy()
    opos, ovel = np.empty((m, 2)), np.empty((m, 2))
    last, lp = np.zeros(n), np.zeros(n)
    a = 1.0 - math.exp(-T / tau_f)
    ctl.reset(q, dq, 0.0)
    qs = np.empty((K, n))
    for k in range(K):
        t = k * T
        for j in range(m):
            obstacle_state(md.obs_rows[j], t, opos[j], ovel[j])
        if k in missing:
            tau = last if hold == "last" else lp
        else:
            last = np.clip(ctl.step(t, q, dq, opos, ovel), -md.torque_limit, md.torque_limit)
            lp = lp + a * (last - lp)
            tau = last
        qs[k] = q
        rk4_step(md.plant_dyn, md.plant_g, md.plant_visc, md.plant_coul, md.plant_vc, q, dq, tau, T, md.substeps)
        if not (np.isfinite(q).all() and np.isfinite(dq).all()) or np.abs(dq).max() > md.max_speed:
            return f"diverged at {(k + 1) * T:.3f} s"
    P = np.empty((n + 1, 2))
    Xd, _, _ = desired(md.path, np.arange(K) * T, n)
    err = []
    for k in range(K // 2, K):
        link_points_into(md.L, qs[k], P)
        err.append(math.hypot(P[n, 0] - Xd[k, 0], P[n, 1] - Xd[k, 1]))
    return f"ran to the end, RMS error over the second half {math.sqrt(np.mean(np.square(err))) * 1e3:.3f} mm"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path, help="the robot's run folder")
    ap.add_argument("--filter-ms", default="10", help="time constants of the filtered hold [ms], comma-separated")
    args = ap.parse_args()
    sc = avsc.load_scenario(args.run / "scenario.toml")
    runs = json.loads((args.run / "deploy.json").read_text())["runs_without_torque"]
    missing = {k for k0, length in runs for k in range(k0, k0 + length)}
    print(f"{args.run}: {len(missing)} periods without an on-time torque, in {len(runs)} runs")
    print(f"  hold last: {replay(sc, missing, 'last')}", flush=True)
    for ms in (float(v) for v in args.filter_ms.split(",")):
        print(f"  hold filtered ({ms:g} ms): {replay(sc, missing, 'filtered', ms * 1e-3)}", flush=True)


if __name__ == "__main__":
    main()

"""A Panda from a URDF no one here wrote, run for minutes: the bars measured against the required ones.

``python benchmarks/soak_urdf.py [--duration 600] [--json FILE]``

The arm is example-robot-data's ``panda.urdf`` (installed with ``pip install '.[test]'``), given as
a new user would give it: the file, its package folder and link capsules from the joint origins
(``robot.capsules = "joints"``, 6 cm), nothing else; the rest is the ``panda`` scene (1 kHz, the
3-D eight, the bouncing sphere; the default armature, the default start).  The run streams its rows
(no 600 000-row array is kept) and prints, for each bar, what was measured and what is required:

* no divergence (status ``ok`` to the end);
* drift: the RMS tracking error over the last 60 s at most 1.5 times that over 10-20 s, or at most
  1 mm;
* saturation: no motor at its torque limit in more than 1 % of the periods after 20 s.

Exit status 0 when every bar holds, 1 otherwise.
"""
from __future__ import annotations

import argparse
import json
import sys
from importlib import metadata
from pathlib import Path

import numpy as np

import avsc
from avsc.robot.load import arm_of
from avsc.scenario import load_scenario

WARMUP_S = 20.0
"""Saturation counts after this time [s]."""
EARLY_S = (10.0, 20.0)
"""The window [s] the last minute's RMS is compared with."""
LATE_S = 60.0
"""The last this many seconds [s]."""
DRIFT_RATIO = 1.5
"""The late RMS may be at most this many times the early one ..."""
DRIFT_FLOOR_M = 1e-3
"""... or at most this [m]."""
SATURATION_MAX = 0.01
"""Largest fraction of the periods after :data:`WARMUP_S` in which a motor is at its limit."""


def panda_urdf() -> Path:
    """example-robot-data's panda.urdf (the installed package's file)."""
    files = metadata.files("example-robot-data") or []
    hits = [f for f in files if str(f).endswith("panda_description/urdf/panda.urdf")]
    if not hits:
        raise SystemExit("example-robot-data has no panda.urdf (pip install '.[test]')")
    return Path(hits[0].locate())


def scenario(duration: float):
    """The ``panda`` scene on the URDF arm, for ``duration`` seconds."""
    urdf = panda_urdf()
    return load_scenario("panda", [f"robot.model={str(urdf)!r}", f"robot.package_paths=[{str(urdf.parents[3])!r}]",
                                   'robot.capsules="joints"', "robot.capsule_radius=0.06",
                                   f"simulation.duration={duration!r}"])


def measure(sc) -> dict:
    """Run ``sc`` streaming its rows; the bars' measured values."""
    tau_max = np.asarray(arm_of(sc.robot).tau_max, float)
    n = sc.robot.n
    acc = {"early": [0.0, 0], "late": [0.0, 0], "sat": [0, 0]}
    t_end = sc.simulation.duration
    cols = {}

    def on_chunk(rows):
        if not cols:
            from avsc.sim.spatial_loop import spatial_columns

            names = spatial_columns(n, len(sc.obstacles), n - (6 if sc.robot.task == "pose" else 3))
            cols.update({c: i for i, c in enumerate(names)})
        t = rows[:, cols["t"]]
        e2 = sum((rows[:, cols[a]] - rows[:, cols[a + "_d"]]) ** 2 for a in ("x", "y", "z"))
        for key, (lo, hi) in (("early", EARLY_S), ("late", (t_end - LATE_S, t_end))):
            sel = (t > lo) & (t <= hi)
            acc[key][0] += float(e2[sel].sum())
            acc[key][1] += int(sel.sum())
        tau = np.abs(rows[:, [cols[f"tau{i + 1}"] for i in range(n)]])
        after = t > WARMUP_S
        at_limit = np.any(tau >= tau_max * (1.0 - 1e-9), axis=1)
        acc["sat"][0] += int((at_limit & after).sum())
        acc["sat"][1] += int(after.sum())

    res = avsc.simulate(sc, on_chunk=on_chunk, keep=False)

    def rms(key):
        s, k = acc[key]
        return float(np.sqrt(s / k)) if k else float("nan")

    s, k = acc["sat"]
    return {"status": res.status, "message": res.message, "t_end_s": res.t_end, "wall_s": res.wall_time,
            "rms_10_20_s_m": rms("early"), "rms_last_60_s_m": rms("late"),
            "saturated_fraction_after_20_s": s / k if k else float("nan")}


def judge(m: dict) -> list[tuple[str, str, str, bool]]:
    """``(bar, measured, required, holds)`` rows."""
    early, late, sat = m["rms_10_20_s_m"], m["rms_last_60_s_m"], m["saturated_fraction_after_20_s"]
    drift_ok = late <= DRIFT_RATIO * early or late <= DRIFT_FLOOR_M
    return [
        ("divergence", f"status {m['status']} at t = {m['t_end_s']:g} s", "ok to the end", m["status"] == "ok"),
        ("drift", f"RMS last {LATE_S:g} s {late * 1e3:.3f} mm, 10-20 s {early * 1e3:.3f} mm "
                  f"(ratio {late / early:.2f})",
         f"<= {DRIFT_RATIO:g} x the 10-20 s RMS or <= {DRIFT_FLOOR_M * 1e3:g} mm", bool(drift_ok)),
        ("saturation", f"a motor at its limit in {100 * sat:.3f} % of the periods after {WARMUP_S:g} s",
         f"<= {100 * SATURATION_MAX:g} %", bool(sat <= SATURATION_MAX)),
    ]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=600.0, help="simulated time [s] (default 600)")
    ap.add_argument("--json", help="also write the measurements to this file")
    args = ap.parse_args(argv)
    if args.duration < EARLY_S[1] + LATE_S:
        ap.error(f"--duration: at least {EARLY_S[1] + LATE_S:g} s (the 10-20 s window and the last {LATE_S:g} s)")
    sc = scenario(args.duration)
    print(f"panda.urdf (example-robot-data), {args.duration:g} s at {1 / sc.simulation.control_period:g} Hz, "
          f"armature {sc.robot.armature[0]:g} kg m^2, q0 = {[round(v, 4) for v in sc.robot.q0]}")
    m = measure(sc)
    rows = judge(m)
    for bar, got, need, ok in rows:
        print(f"{bar:11s} {'ok  ' if ok else 'FAIL'} measured: {got}; required: {need}")
    print(f"({m['wall_s']:.1f} s wall)")
    if args.json:
        Path(args.json).write_text(json.dumps({**m, "bars": [list(r) for r in rows]}, indent=2))
    return 0 if all(r[3] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())

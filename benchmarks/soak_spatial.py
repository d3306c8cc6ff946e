"""Long runs on the spatial arms: the acceptance bars of bounded adaptation, measured.

Runs each case on the defaults of its scene (``avsc.simulate``, streamed: nothing kept in
memory but a few sums per second of simulated time) and prints, for each bar, the measured
figure, the bar and whether it holds:

* no divergence (the run reaches its duration);
* RMS tracking error over the last 60 s <= 1.5 x the RMS over 10-20 s, or <= 1 mm;
* no motor at its torque limit in more than 1 % of the control periods after 20 s
  (counted per period in the loop, :mod:`avsc.sim.saturation`);
* every kappa_hat grows by less than 2 % over the last 100 s.

Usage (from the repository root, the package installed)::

    python benchmarks/soak_spatial.py                  # the acceptance cases: 600 s and 300 s runs
    python benchmarks/soak_spatial.py --scale 0.1      # every duration x 0.1 (a smoke run)
    python benchmarks/soak_spatial.py --only iiwa14 --json out.json
    python benchmarks/soak_spatial.py --set controller.kappa_max=3   # the same cases, another setting
    python benchmarks/soak_spatial.py --urdf --only urdf   # example-robot-data's Panda URDF, 600 s

``--urdf`` adds the case of a Panda from a URDF no one here wrote: example-robot-data's
``panda.urdf`` (installed with ``pip install '.[test]'``), given as a new user would give it (the
file, its package folder and link capsules from the joint origins, 6 cm; nothing else) on the
``panda`` scene, judged by the same bars.

A 600 s case takes about a minute of CPU on the 2-core machine of the soak page's table
(``docs/studies/soak.rst``); that page lists the figures measured.
"""
from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from common import load_average

CASES = (
    ("panda", (), 600.0),
    ("iiwa14", (), 600.0),
    ("panda-payload", (), 600.0),
    ("iiwa14", ("robot.payload_mass=3",), 600.0),
    ("panda", ("simulation.control_period=0.002",), 300.0),
    ("iiwa14", ("simulation.control_period=0.002",), 300.0),
)
"""(scene, overrides, duration [s]) of the acceptance cases."""
RMS_RATIO, RMS_FLOOR_M, SAT_BAR, GROWTH_BAR = 1.5, 1e-3, 0.01, 0.02
URDF_CASE = "panda.urdf"
"""The name of the ``--urdf`` case (600 s at 1 kHz on the ``panda`` scene)."""


def panda_urdf():
    """example-robot-data's ``panda.urdf`` (the installed package's file), as a ``Path``."""
    from importlib import metadata

    files = metadata.files("example-robot-data") or []
    hits = [f for f in files if str(f).endswith("panda_description/urdf/panda.urdf")]
    if not hits:
        raise SystemExit("example-robot-data has no panda.urdf (pip install '.[test]')")
    return hits[0].locate()


def urdf_sets() -> tuple:
    """The overrides that put :func:`panda_urdf` on the ``panda`` scene: the file, its package folder, capsules."""
    urdf = panda_urdf()
    return (f"robot.model={str(urdf)!r}", f"robot.package_paths=[{str(urdf.parents[3])!r}]",
            'robot.capsules="joints"', "robot.capsule_radius=0.06")


def judge(m: dict) -> dict:
    """The bars of one measured case: ``{name: (met, measured, required)}``.

    Parameters
    ----------
    m : dict
        ``status``, ``t_end_s``, ``duration_s``, ``rms_10_20_m``, ``rms_last_60_m`` [m],
        ``saturated_fraction_after_settle`` and ``kappa_growth_last_100s`` (8 fractions).
    """
    finished = m["status"] in ("ok", "collided", "saturated") and m["t_end_s"] >= m["duration_s"] - 1e-9
    r_early, r_late, growth = m["rms_10_20_m"], m["rms_last_60_m"], max(m["kappa_growth_last_100s"])
    sat = m["saturated_fraction_after_settle"]
    return {
        "finished": (finished, f"{m['t_end_s']:g} s" if finished else m["status"], "no divergence"),
        "rms": (r_late <= max(RMS_RATIO * r_early, RMS_FLOOR_M), f"{r_late * 1e3:.3g} mm (10-20 s: {r_early * 1e3:.3g})",
                f"<= 1.5 x {r_early * 1e3:.3g} or <= 1 mm"),
        "saturation": (sat <= SAT_BAR, f"{100 * sat:.2f} %", "<= 1 %"),
        "kappa_growth": (growth < GROWTH_BAR, f"{100 * growth:.2f} %", "< 2 %"),
    }


def run_case(scene: str, sets: tuple, duration: float) -> dict:
    """One case: its bars measured (see the module docstring).

    Parameters
    ----------
    scene : str
        A built-in scene.
    sets : tuple of str
        ``--set`` overrides (``key=value``).
    duration : float
        ``simulation.duration`` [s].
    """
    from avsc.results.metrics import MetricsAccumulator
    from avsc.scenario import load_scenario
    from avsc.sim.models import scenario_columns
    from avsc.sim.simulate import simulate

    sc = load_scenario(scene, [*sets, f"simulation.duration={duration:g}"])
    cols = scenario_columns(sc)
    ix = {c: i for i, c in enumerate(cols)}
    xyz = [a for a in ("x", "y", "z") if a in ix]
    bins = int(math.ceil(duration)) + 1
    sq, cnt = np.zeros(bins), np.zeros(bins)
    kap_at = np.full((bins, 8), np.nan)           # kappa_hat at the last sample of each second
    met = MetricsAccumulator(sc, cols)
    kcols = [ix[f"kappa_hat{g + 1}"] for g in range(8)]

    def on_chunk(rows: np.ndarray) -> None:
        met.update(rows)
        t = rows[:, ix["t"]]
        e2 = sum((rows[:, ix[a]] - rows[:, ix[a + "_d"]]) ** 2 for a in xyz)
        b = np.minimum(np.floor(t).astype(int), bins - 1)
        np.add.at(sq, b, e2)
        np.add.at(cnt, b, 1.0)
        for bi in np.unique(b):
            kap_at[bi] = rows[np.flatnonzero(b == bi)[-1], kcols]

    t0 = time.process_time()
    res = simulate(sc, on_chunk=on_chunk, keep=False)
    cpu = time.process_time() - t0
    m = met.metrics(res.status, res.message, res.t_end, res.final_state.get("saturation"))

    def rms(lo: float, hi: float) -> float:
        sel = slice(int(lo), int(hi))
        n = cnt[sel].sum()
        return math.sqrt(sq[sel].sum() / n) if n else math.nan

    end = int(res.t_end)
    r_early, r_late = rms(10, 20), rms(max(end - 60, 0), end)
    k_then, k_end = kap_at[max(end - 101, 0)], kap_at[max(end - 1, 0)]
    growth = [0.0 if (a == 0.0 and b == 0.0) else (b - a) / a if a > 0 else math.inf for a, b in zip(k_then, k_end)]
    out = {
        "case": " ".join([scene, *sets]), "duration_s": duration, "status": res.status, "message": res.message,
        "t_end_s": res.t_end, "rms_10_20_m": r_early, "rms_last_60_m": r_late,
        "saturated_fraction_after_settle": m["saturated_fraction_after_settle"],
        "max_torque_step_after_settle_Nm": m["max_torque_step_after_settle_Nm"],
        "kappa_growth_last_100s": growth, "final_kappa_hat": m["final_kappa_hat"], "cpu_s": cpu,
    }
    out["bars"] = {k: {"met": bool(v[0]), "measured": v[1], "required": v[2]} for k, v in judge(out).items()}
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=float, default=1.0, help="multiply every duration (default 1)")
    ap.add_argument("--only", default=None, help="run only the cases whose text contains this")
    ap.add_argument("--set", dest="sets", action="append", default=[], help="an override added to every case")
    ap.add_argument("--urdf", action="store_true", help="add example-robot-data's Panda URDF (600 s, 1 kHz)")
    ap.add_argument("--json", default=None, help="write the results to this file")
    args = ap.parse_args()
    print(f"load average before: {load_average()}")
    cases = [(scene, sets, dur, " ".join([scene, *sets])) for scene, sets, dur in CASES]
    if args.urdf:
        cases.append(("panda", urdf_sets(), 600.0, URDF_CASE))
    out = []
    for scene, sets, dur, case in cases:
        if args.only and args.only not in case:
            continue
        r = run_case(scene, (*sets, *args.sets), dur * args.scale)
        if case == URDF_CASE:  # not the machine's paths of the file
            r["case"] = " ".join([URDF_CASE, *args.sets])
        out.append(r)
        ok = all(b["met"] for b in r["bars"].values())
        print(f"\n{r['case']}  {dur * args.scale:g} s: {r['status']}  ({r['cpu_s']:.1f} s CPU)  "
              f"{'all bars met' if ok else 'NOT MET'}")
        for name, b in r["bars"].items():
            print(f"  {name:13s} {'ok ' if b['met'] else 'NO '} measured {b['measured']:32s} required {b['required']}")
        print(f"  largest torque step after 20 s {r['max_torque_step_after_settle_Nm']:.3g} N m; final kappa_hat "
              + " ".join(f"{k:.3g}" for k in r["final_kappa_hat"]))
    print(f"\nload average after: {load_average()}")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(out, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

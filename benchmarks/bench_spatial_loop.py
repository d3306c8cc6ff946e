"""The spatial closed loop of the ``panda`` scene (1 kHz, MuJoCo plant) against MuJoCo stepping alone.

* *loop*: :func:`avsc.simulate` of the ``panda`` scene for 10 s minus the same call
  for one step (the setup: loading, compiling the model, cache loads), per step;
* *stepping alone*: ``mj_step`` of the same model (gravity compensation and the
  mocap sphere included, :func:`avsc.sim.spatial_loop.build_plant`) called by address
  from a compiled loop, per step.

Their ratio is the cost of the whole loop relative to the plant; the
difference is the controller (kinematics, criterion, law, and the loop's own
bookkeeping and logging) per step.  In the same run:

* *controller step alone*: the controller side of one period on its own, from a
  compiled loop (``controller_steps`` of ``bench_spatial_step.py``, the scene's
  state at t = 2.5 s, the barrier active);
* *process*: the whole warm ``avsc run panda --no-report`` process (it writes the
  figures; ``--no-report`` skips only ``report.html``) and the same with
  ``--no-figures``, ``--runs`` times each, after one run that fills the cache; wall
  time and the CPU time (user + system) of the child process, less sensitive to load.

    python benchmarks/bench_spatial_loop.py [--runs 5] [--no-process] [--json out.json]
"""
from __future__ import annotations

import ctypes
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from numba import njit

from common import arguments, load_average, machine, save, summary

import avsc
from avsc.sim.engines.native import call_void_pp
from avsc.robot.load import load_arm
from avsc.sim.spatial_loop import build_plant


def simulate_spatial(duration: float) -> None:
    avsc.simulate(avsc.load_scenario("panda", [f"simulation.duration={duration!r}"]), keep=False)


@njit(cache=True)
def step_only(steps, step_fn, m_addr, d_addr, qvel):
    acc = 0.0
    for _ in range(steps):
        call_void_pp(step_fn, m_addr, d_addr)
        acc += qvel[0]
    return acc


def main() -> None:
    args = arguments(__doc__, no_process=dict(action="store_true", help="skip the whole-process timings"))
    import mujoco

    print("load average before:", load_average())
    steps = 10000
    simulate_spatial(0.001)          # compile / load caches
    full, setup, cpu_full, cpu_setup = [], [], [], []
    for _ in range(args.runs):
        t0, c0 = time.perf_counter(), time.process_time()
        simulate_spatial(steps * 1e-3)
        full.append(time.perf_counter() - t0)
        cpu_full.append(time.process_time() - c0)
        t0, c0 = time.perf_counter(), time.process_time()
        simulate_spatial(0.001)
        setup.append(time.perf_counter() - t0)
        cpu_setup.append(time.process_time() - c0)
    loop_us = [(f - s) / steps * 1e6 for f, s in zip(full, setup)]
    loop_cpu = [(f - s) / steps * 1e6 for f, s in zip(cpu_full, cpu_setup)]
    arm = load_arm("panda")
    m, d = build_plant(avsc.load_scenario("panda"), arm)
    d.qpos[:] = arm.q_home
    lib = ctypes.CDLL(str(sorted(Path(mujoco.__file__).parent.glob("libmujoco.so*"))[0]))
    fn = ctypes.cast(lib.mj_step, ctypes.c_void_p).value
    step_only(1, fn, m._address, d._address, d.qvel)
    plant, plant_cpu = [], []
    for _ in range(args.runs):
        t0, c0 = time.perf_counter(), time.process_time()
        step_only(steps, fn, m._address, d._address, d.qvel)
        plant.append((time.perf_counter() - t0) / steps * 1e6)
        plant_cpu.append((time.process_time() - c0) / steps * 1e6)
    import bench_spatial_step as bs

    kw = bs.setup()
    bs.controller_steps(1, **kw)
    ctl, ctl_cpu = [], []
    calls = 100000
    for _ in range(args.runs):
        t0, c0 = time.perf_counter(), time.process_time()
        bs.controller_steps(calls, **kw)
        ctl.append((time.perf_counter() - t0) / calls * 1e6)
        ctl_cpu.append((time.process_time() - c0) / calls * 1e6)
    res = {"loop_us_per_step": summary(loop_us), "loop_cpu_us_per_step": summary(loop_cpu),
           "mj_step_us": summary(plant), "mj_step_cpu_us": summary(plant_cpu),
           "controller_step_alone_us": summary(ctl), "controller_step_alone_cpu_us": summary(ctl_cpu)}
    lm, pm = res["loop_us_per_step"]["median"], res["mj_step_us"]["median"]
    lc, pc = res["loop_cpu_us_per_step"]["median"], res["mj_step_cpu_us"]["median"]
    print(f"whole loop: {lm:.2f} µs wall, {lc:.2f} µs cpu per step; mj_step alone: {pm:.2f} µs wall, "
          f"{pc:.2f} µs cpu; ratio {lm / pm:.2f} (wall), {lc / pc:.2f} (cpu); "
          f"controller {lc - pc:.2f} µs cpu per step")
    print(f"controller step alone: {summary(ctl)['median']:.2f} µs wall, {summary(ctl_cpu)['median']:.2f} µs cpu")
    res["ratio_wall"], res["ratio_cpu"] = lm / pm, lc / pc
    if not args.no_process:
        with tempfile.TemporaryDirectory() as tmp:
            for label, extra in (("no_report", []), ("no_report_no_figures", ["--no-figures"])):
                cmd = [sys.executable, "-m", "avsc.cli", "run", "panda", "--out", str(Path(tmp) / label),
                       "--no-report", "-q", *extra]
                subprocess.run(cmd, check=True, env=os.environ.copy())      # fills the cache
                times, cpu = [], []
                for _ in range(args.runs):
                    r0, t0 = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
                    subprocess.run(cmd, check=True, env=os.environ.copy())
                    times.append(time.perf_counter() - t0)
                    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
                    cpu.append(r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime)
                res[f"process_{label}_s"] = summary(times)
                res[f"process_{label}_cpu_s"] = summary(cpu)
                print(f"warm `avsc run panda --no-report{' --no-figures' if extra else ''}`: "
                      f"{summary(times)['median']:.2f} s wall, {summary(cpu)['median']:.2f} s cpu "
                      f"(medians of {args.runs})")
    print("load average after:", load_average())
    save(args.json, {"machine": machine(), **res})


if __name__ == "__main__":
    main()

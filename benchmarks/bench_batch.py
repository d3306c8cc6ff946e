"""16 paper runs: one after another against :func:`avsc.studies.batch.simulate_many` on all cores.

Both sides go through ``simulate_many`` (``workers=1`` runs in this process),
so they do the same work per run (simulation and metrics); the parallel side
also pays for forking the workers and sending the metrics back.  Each side is
timed ``--runs`` times, alternating, and the ratio of the medians is
reported together with the load average, since the machine may be shared.

On a shared machine the wall-clock ratio says more about the other users than
about the code, so the CPU time is reported too: the CPU seconds of the
parallel side (workers and parent) over those of the serial side is the
overhead of going parallel, whatever the load.

    python benchmarks/bench_batch.py [--runs 5] [--count 16] [--workers N] [--json out.json]
"""
from __future__ import annotations

import resource
import statistics
import time

from common import arguments, load_average, measured, save, summary

from avsc.studies.batch import default_workers, simulate_many
from avsc.scenario import load_scenario


def _cpu() -> float:
    """CPU seconds of this process and its finished children."""
    me = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def main() -> None:
    args = arguments(__doc__, count=dict(type=int, default=16), workers=dict(type=int, default=default_workers()))
    load_before = load_average()
    scs = [load_scenario("paper")] * args.count
    simulate_many(scs[:1], workers=1)  # load the kernels
    serial, parallel, cpu_serial, cpu_parallel = [], [], [], []
    reference = None
    for _ in range(args.runs):
        c0 = _cpu()
        t0 = time.perf_counter()
        a = simulate_many(scs, workers=1)
        serial.append(time.perf_counter() - t0)
        c1 = _cpu()
        t0 = time.perf_counter()
        b = simulate_many(scs, workers=args.workers)
        parallel.append(time.perf_counter() - t0)
        c2 = _cpu()
        cpu_serial.append(c1 - c0)
        cpu_parallel.append(c2 - c1)
        reference = reference or a[0].metrics
        assert all(o.metrics == reference for o in a + b), "a run's outcome depended on where it ran"
    ratio = statistics.median(parallel) / statistics.median(serial)
    payload = measured(load_before, {
        "count": args.count,
        "workers": args.workers,
        "serial_s": summary(serial),
        "parallel_s": summary(parallel),
        "ratio_parallel_over_serial": ratio,
        "pairwise_ratios": [p / s for p, s in zip(parallel, serial)],
        "cpu_serial_s": summary(cpu_serial),
        "cpu_parallel_s": summary(cpu_parallel),
        "cpu_overhead_parallel_over_serial": statistics.median(cpu_parallel) / statistics.median(cpu_serial),
    })
    print(
        f"{args.count} paper runs: serial median {statistics.median(serial):.2f} s (min {min(serial):.2f}), "
        f"{args.workers} workers median {statistics.median(parallel):.2f} s (min {min(parallel):.2f}); "
        f"ratio {ratio:.3f}"
    )
    print("wall ratios run by run: " + ", ".join(f"{r:.2f}" for r in payload["pairwise_ratios"]))
    print(
        f"CPU time: serial {statistics.median(cpu_serial):.2f} s, parallel (workers + parent) "
        f"{statistics.median(cpu_parallel):.2f} s: going parallel costs "
        f"{(payload['cpu_overhead_parallel_over_serial'] - 1) * 100:+.1f} % CPU, so on {args.workers} free cores the ratio "
        f"would be about {payload['cpu_overhead_parallel_over_serial'] / args.workers:.2f}"
    )
    save(args.json, payload)


if __name__ == "__main__":
    main()

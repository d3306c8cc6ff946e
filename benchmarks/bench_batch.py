"""16 paper runs: one after another against :func:`avsc.batch.simulate_many` on all cores.

Both sides go through ``simulate_many`` (``workers=1`` runs in this process),
so they do the same work per run (simulation and metrics); the parallel side
also pays for forking the workers and sending the metrics back.  Each side is
timed ``--runs`` times, alternating, and the ratio of the medians is
reported together with the load average, since the machine may be shared.

    python benchmarks/bench_batch.py [--runs 5] [--count 16] [--workers N] [--json out.json]
"""
from __future__ import annotations

import argparse
import statistics
import time

from common import load_average, machine, save, summary

from avsc.batch import default_workers, simulate_many
from avsc.scenario import load_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--count", type=int, default=16)
    ap.add_argument("--workers", type=int, default=default_workers())
    ap.add_argument("--json")
    args = ap.parse_args()
    load_before = load_average()
    scs = [load_scenario("paper")] * args.count
    simulate_many(scs[:1], workers=1)  # load the kernels
    serial, parallel = [], []
    reference = None
    for _ in range(args.runs):
        t0 = time.perf_counter()
        a = simulate_many(scs, workers=1)
        serial.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        b = simulate_many(scs, workers=args.workers)
        parallel.append(time.perf_counter() - t0)
        reference = reference or a[0].metrics
        assert all(o.metrics == reference for o in a + b), "a run's outcome depended on where it ran"
    ratio = statistics.median(parallel) / statistics.median(serial)
    payload = {
        "machine": machine(),
        "load_average_before": load_before,
        "load_average_after": load_average(),
        "count": args.count,
        "workers": args.workers,
        "serial_s": summary(serial),
        "parallel_s": summary(parallel),
        "ratio_parallel_over_serial": ratio,
        "pairwise_ratios": [p / s for p, s in zip(parallel, serial)],
    }
    print(f"load average before/after: {load_before} / {payload['load_average_after']}")
    print(
        f"{args.count} paper runs: serial median {statistics.median(serial):.2f} s (min {min(serial):.2f}), "
        f"{args.workers} workers median {statistics.median(parallel):.2f} s (min {min(parallel):.2f}); "
        f"ratio {ratio:.3f}"
    )
    save(args.json, payload)


if __name__ == "__main__":
    main()

"""A 256-run sweep: the process pool with 2 workers against a Dask ``LocalCluster`` of 2 workers.

All three sides run the same scenarios through :func:`avsc.studies.batch.simulate_many`
and must return the same outcomes:

* ``pool``: ``workers=2`` (forks, loads the kernels before forking, terminates the pool);
* ``local:2 cold``: :func:`avsc.studies.executors.open_executor` ``("local:2")`` started,
  the sweep run, the cluster stopped, all inside the timing, which is what
  ``avsc sweep ... --cluster local:2`` pays;
* ``local:2 warm``: the sweep on a cluster started (and warmed) beforehand,
  the cost on a cluster that is already running.

The sides alternate ``--runs`` times and the ratios of the medians are
reported with the load average, since the machine may be shared.  The CPU
seconds of the workers (the pool's from ``RUSAGE_CHILDREN``, Dask's from each
worker's own ``getrusage``) and of this process are reported too: their ratio
is the overhead whatever the other users do.

    python benchmarks/bench_cluster.py [--runs 3] [--count 256] [--json out.json]
"""
from __future__ import annotations

import resource
import statistics
import time

from common import arguments, load_average, measured, save, summary

from avsc.studies.batch import simulate_many
from avsc.studies.executors import open_executor
from avsc.scenario import load_scenario
from avsc.studies.sweep import build_points, check_points


def _cpu(who: int) -> float:
    r = resource.getrusage(who)
    return r.ru_utime + r.ru_stime


def _worker_cpu() -> float:
    import resource as res

    r = res.getrusage(res.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def main() -> None:
    args = arguments(__doc__, runs=3, count=dict(type=int, default=256))
    base = load_scenario("paper-payload")
    _, points = build_points([], ["robot.payload_mass=0:3", "robot.viscous_friction=0:2"], args.count, 0, base.model_dump())
    scs = check_points("paper-payload", [], points)
    load_before = load_average()
    simulate_many(scs[:1], workers=1)  # the kernels are in the cache before anything is timed
    times: dict[str, list[float]] = {"pool": [], "cold": [], "warm": []}
    cpu: dict[str, list[float]] = {"pool": [], "warm": []}
    reference = None
    with open_executor("local:2") as warm_client:
        simulate_many(scs[:2], executor=warm_client)  # start and warm it outside the timing
        for _ in range(args.runs):
            c0 = _cpu(resource.RUSAGE_CHILDREN) + _cpu(resource.RUSAGE_SELF)
            t0 = time.perf_counter()
            a = simulate_many(scs, workers=2)
            times["pool"].append(time.perf_counter() - t0)
            cpu["pool"].append(_cpu(resource.RUSAGE_CHILDREN) + _cpu(resource.RUSAGE_SELF) - c0)

            t0 = time.perf_counter()
            with open_executor("local:2") as client:
                b = simulate_many(scs, executor=client)
            times["cold"].append(time.perf_counter() - t0)

            w0 = sum(warm_client.run(_worker_cpu).values()) + _cpu(resource.RUSAGE_SELF)
            t0 = time.perf_counter()
            c = simulate_many(scs, executor=warm_client)
            times["warm"].append(time.perf_counter() - t0)
            cpu["warm"].append(sum(warm_client.run(_worker_cpu).values()) + _cpu(resource.RUSAGE_SELF) - w0)

            reference = reference or [o.metrics for o in a]
            for side in (a, b, c):
                assert [o.metrics for o in side] == reference, "a run's outcome depended on where it ran"
    med = {k: statistics.median(v) for k, v in times.items()}
    payload = measured(load_before, {
        "count": args.count,
        "scenario": "paper-payload, robot.payload_mass 0..3 kg, robot.viscous_friction 0..2 N m s/rad",
        "pool_s": summary(times["pool"]),
        "local2_cold_s": summary(times["cold"]),
        "local2_warm_s": summary(times["warm"]),
        "ratio_cold_over_pool": med["cold"] / med["pool"],
        "ratio_warm_over_pool": med["warm"] / med["pool"],
        "pairwise_cold_over_pool": [c / p for c, p in zip(times["cold"], times["pool"])],
        "pairwise_warm_over_pool": [w / p for w, p in zip(times["warm"], times["pool"])],
        "cpu_pool_s": summary(cpu["pool"]),
        "cpu_local2_warm_s": summary(cpu["warm"]),
        "cpu_ratio_warm_over_pool": statistics.median(cpu["warm"]) / statistics.median(cpu["pool"]),
    })
    print(
        f"{args.count} runs: pool (2 workers) median {med['pool']:.2f} s, local:2 started in the timing "
        f"{med['cold']:.2f} s (ratio {payload['ratio_cold_over_pool']:.3f}), local:2 already running "
        f"{med['warm']:.2f} s (ratio {payload['ratio_warm_over_pool']:.3f})"
    )
    print("cold/pool run by run: " + ", ".join(f"{r:.2f}" for r in payload["pairwise_cold_over_pool"]))
    print("warm/pool run by run: " + ", ".join(f"{r:.2f}" for r in payload["pairwise_warm_over_pool"]))
    print(
        f"CPU seconds (workers + this process): pool {statistics.median(cpu['pool']):.2f} s, "
        f"local:2 {statistics.median(cpu['warm']):.2f} s (ratio {payload['cpu_ratio_warm_over_pool']:.3f})"
    )
    save(args.json, payload)


if __name__ == "__main__":
    main()

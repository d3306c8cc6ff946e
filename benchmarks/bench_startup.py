"""Start-up: the whole ``avsc run paper`` process, cold (compiling) and warm (cached), installed non-editable.

The package is installed with ``pip install --no-deps --target DIR`` into a
fresh folder (as into site-packages), so the first run compiles into that
folder's ``__pycache__`` and later runs load from it.  Then:

* cold: one ``avsc run paper --no-report --no-figures`` with an empty cache;
* warm: ``--runs`` times each of ``avsc run paper --no-report --no-figures``
  and ``avsc run paper --no-report`` (with the figures), as whole processes;
* where the warm time goes: a process that times its phases (imports, numba's
  start-up and cache loads, the simulation, CSV formatting and writing,
  metrics, figures) and checks that nothing was compiled.

    python benchmarks/bench_startup.py [--runs 5] [--json out.json]
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import arguments, load_average, measured, save, summary

REPO = Path(__file__).resolve().parents[1]

PHASES = r"""
import json, sys, time
T = {}
t = time.perf_counter()
import numpy, numba
T["import numpy + numba"] = time.perf_counter() - t
t = time.perf_counter()
import avsc.cli
from avsc.scenario import load_scenario
T["import avsc (pydantic scenario, kernels)"] = time.perf_counter() - t
t = time.perf_counter()
sc = load_scenario("paper")
T["load and validate the scenario"] = time.perf_counter() - t
from avsc import simulate
from avsc.sim.loop import run_chunk_ws
from avsc.results.floatfmt import format_rows_bytes
t = time.perf_counter()
simulate(load_scenario("paper", ["simulation.duration=1e-4"]))
T["numba start-up and cache loads"] = time.perf_counter() - t
t = time.perf_counter()
res = simulate(sc)
T["simulate 20 s"] = time.perf_counter() - t
from avsc.results.result import format_rows
t = time.perf_counter()
text = format_rows(res.data)
T["format trajectory.csv"] = time.perf_counter() - t
t = time.perf_counter()
open(sys.argv[1], "w").write(text)
T["write trajectory.csv"] = time.perf_counter() - t
from avsc.results.metrics import compute_metrics
t = time.perf_counter()
compute_metrics(res)
T["metrics"] = time.perf_counter() - t
t = time.perf_counter()
from avsc.views.plots import save_run_figures
T["import matplotlib (figures)"] = time.perf_counter() - t
t = time.perf_counter()
import pathlib
save_run_figures(res, pathlib.Path(sys.argv[2]))
T["render the figures"] = time.perf_counter() - t
stats = {"compiled": int(sum(run_chunk_ws.stats.cache_misses.values()) + sum(format_rows_bytes.stats.cache_misses.values())),
         "loaded_from_cache": int(sum(run_chunk_ws.stats.cache_hits.values()) + sum(format_rows_bytes.stats.cache_hits.values()))}
print(json.dumps({"phases_s": T, "kernels": stats}))
"""


def _env(site: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(site))
    env.pop("NUMBA_CACHE_DIR", None)
    return env


def _timed(cmd: list[str], env: dict) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> None:
    args = arguments(__doc__)
    load_before = load_average()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        site = tmp / "site"
        subprocess.run(
            [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(site), str(REPO)],
            check=True,
        )
        env = _env(site)
        run = [sys.executable, "-m", "avsc.cli", "run", "paper", "--no-report", "-q", "--out", str(tmp / "run")]
        cache = site / "avsc" / "__pycache__"
        cold = _timed(run + ["--no-figures"], env)
        cached_files = sorted(p.name for p in cache.glob("*.nbi"))
        warm = [_timed(run + ["--no-figures"], env) for _ in range(args.runs)]
        warm_fig = [_timed(run, env) for _ in range(args.runs)]
        figs = tmp / "figs"
        figs.mkdir()
        out = subprocess.run(
            [sys.executable, "-c", PHASES, str(tmp / "t.csv"), str(figs)], env=env, check=True, capture_output=True, text=True
        )
        phases = json.loads(out.stdout.strip().splitlines()[-1])
    payload = measured(load_before, {
        "cold_no_figures_s": cold,
        "numba_cache_index_files": len(cached_files),
        "warm_no_figures_s": summary(warm),
        "warm_with_figures_s": summary(warm_fig),
        **phases,
    })
    print(f"cold  avsc run paper --no-report --no-figures: {cold:.1f} s (compiles; {len(cached_files)} cache index files written)")
    print(f"warm  avsc run paper --no-report --no-figures: median {summary(warm)['median']:.2f} s (min {min(warm):.2f}, max {max(warm):.2f})")
    print(f"warm  avsc run paper --no-report:              median {summary(warm_fig)['median']:.2f} s (min {min(warm_fig):.2f}, max {max(warm_fig):.2f})")
    print("where a warm process spends its time:")
    for k, v in phases["phases_s"].items():
        print(f"  {k:42s} {v:6.3f} s")
    print(f"  kernels compiled in the warm process: {phases['kernels']['compiled']}, loaded from cache: {phases['kernels']['loaded_from_cache']}")
    save(args.json, payload)


if __name__ == "__main__":
    main()

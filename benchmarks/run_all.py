"""Run every benchmark in turn and keep their JSON results in one folder.

    python benchmarks/run_all.py [--out bench-results] [--runs 5] [--skip-startup]

The results of the README's "Speed" section come from this script.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
SCRIPTS = ["bench_closed_loop", "bench_controller", "bench_step", "bench_scaling", "bench_batch", "bench_cluster",
           "bench_spatial_kinematics", "bench_spatial_step", "bench_spatial_loop", "bench_startup"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="bench-results")
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--skip-startup", action="store_true", help="skip the cold-start benchmark (it compiles for about 30 s)")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for name in SCRIPTS:
        if name == "bench_startup" and args.skip_startup:
            continue
        print(f"== {name}", flush=True)
        subprocess.run(
            [sys.executable, str(HERE / f"{name}.py"), "--runs", str(args.runs), "--json", str(out / f"{name}.json")],
            check=True,
        )


if __name__ == "__main__":
    main()

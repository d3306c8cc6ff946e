"""Timing helpers shared by the benchmark scripts (plain ``time.perf_counter``)."""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Callable

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # the scripts import each other when run as files


def load_average() -> str:
    """The 1, 5 and 15 minute load averages, as ``uptime`` prints them."""
    try:
        return " ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:  # pragma: no cover
        return "n/a"


def machine() -> dict:
    """What the numbers were measured on."""
    import numba
    import numpy

    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover
        cores = os.cpu_count()
    return {
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "numba": numba.__version__,
        "cpu": platform.processor() or platform.machine(),
        "cores": cores,
        "load_average": load_average(),
    }


def repeat(fn: Callable[[], object], runs: int) -> list[float]:
    """Wall times [s] of ``runs`` calls of ``fn``."""
    out = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def summary(times: list[float]) -> dict:
    """Median, min and max of a list of times [s]."""
    return {"median": statistics.median(times), "min": min(times), "max": max(times), "runs": len(times)}


def save(path: str | None, payload: dict) -> None:
    """Write ``payload`` as JSON if a path was given."""
    if path:
        Path(path).write_text(json.dumps(payload, indent=2) + "\n", encoding="utf-8")


def arguments(doc: str, runs: int = 5, runs_help: str = "repeats of each timing", **options: dict) -> argparse.Namespace:
    """The command line of a timing script: ``--runs``, the script's own options, ``--json``.

    Parameters
    ----------
    doc : str
        The script's docstring; its first line is the description.
    runs : int
        Default of ``--runs``, the repeats of each timing.
    runs_help : str
        The help of ``--runs``.
    **options : dict
        The script's own options: ``name=keywords of add_argument`` for ``--name``
        (underscores become dashes).
    """
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--runs", type=int, default=runs, help=runs_help)
    for name, kw in options.items():
        ap.add_argument("--" + name.replace("_", "-"), **kw)
    ap.add_argument("--json")
    return ap.parse_args()


def measured(load_before: str, fields: dict) -> dict:
    """``fields`` with the machine and the load averages before and after; prints the loads.

    Parameters
    ----------
    load_before : str
        :func:`load_average` before the timings.
    fields : dict
        What the script measured.
    """
    out = {"machine": machine(), "load_average_before": load_before, "load_average_after": load_average(), **fields}
    print(f"load average before/after: {load_before} / {out['load_average_after']}")
    return out

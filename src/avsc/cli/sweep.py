"""``avsc sweep``: a grid or a random sample of scenarios over all cores, one table row per run."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..scenario import load_scenario
from .main import EXIT_OK, CliError


def _batch_progress(quiet: bool, total: int):
    """A rich progress bar over runs on stderr (a no-op when quiet or not a terminal).

    It refreshes only when a run finishes (no refresh thread), so that the
    workers are forked from a single-threaded process.
    """
    from contextlib import nullcontext

    if quiet or not sys.stderr.isatty():
        return nullcontext(None)
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    return Progress(
        TextColumn("[bold]sweep[/bold]"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("runs"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        transient=True,
        auto_refresh=False,
        console=Console(stderr=True),
    )


def cmd_sweep(args: argparse.Namespace) -> int:
    """``avsc sweep``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (``avsc sweep --help`` lists the options).

    Returns
    -------
    int
        The exit status.
    """
    import json
    import time

    from ..studies.batch import default_workers, simulate_many
    from ..studies.sweep import SweepError, build_points, check_points, table_rows, to_csv, to_markdown, write_sweep_folder

    if args.workers is not None and args.workers < 1:
        raise CliError(f"--workers: must be >= 1; got {args.workers}")
    base = load_scenario(args.scenario, args.set)
    try:
        keys, points = build_points(args.grid, args.range, args.sample, args.seed, base.model_dump())
    except SweepError as exc:
        raise CliError(str(exc)) from None
    scenarios = check_points(args.scenario, args.set, points)
    out = Path(args.out) if args.out else Path("runs") / f"sweep-{base.name}"
    workers = min(args.workers or default_workers(), len(scenarios))
    t0 = time.perf_counter()
    with _batch_progress(args.quiet, len(scenarios)) as bar:
        task = bar.add_task("runs", total=len(scenarios)) if bar else None

        def progress(done: int, total: int) -> None:
            if bar is not None:
                bar.update(task, completed=done, refresh=True)

        outcomes = simulate_many(scenarios, workers=workers, progress=progress)
    wall = time.perf_counter() - t0
    header, rows = table_rows(keys, points, outcomes)
    spec = {
        "scenario": args.scenario,
        "set": list(args.set),
        "grid": list(args.grid),
        "range": list(args.range),
        "sample": args.sample,
        "seed": args.seed,
        "runs": len(scenarios),
        "workers": workers,
        "wall_time_s": wall,
    }
    write_sweep_folder(
        out,
        {
            "sweep.csv": to_csv(header, rows),
            "sweep.md": to_markdown(header, rows),
            "sweep.json": json.dumps(spec, indent=2) + "\n",
            "scenario.toml": base.to_toml(),
        },
    )
    if not args.quiet:
        bad = sum(o.status != "ok" for o in outcomes)
        print(f"{len(outcomes)} runs ({len(outcomes) - bad} ok, {bad} not) in {wall:.2f} s on {workers} workers")
        print(f"wrote {out}/")
    return EXIT_OK

"""The ``avsc`` command line.

``avsc run SCENARIO [--out DIR] [--set section.key=value ...]``
    Simulate a scenario and write a run folder.
``avsc sweep SCENARIO (--grid KEY=V1,V2,... | --sample N --range KEY=LO:HI ...) [--out DIR]``
    Run a grid or a random sample of scenarios over all cores; write one
    table row per run (see :mod:`avsc.sweep`).
``avsc scenarios``
    List the built-in scenarios.
``avsc controllers``
    List the control laws.

Errors in the input are reported in one line naming the field, with exit
status 2 and nothing written.  A diverged run exits with status 1, an
interrupted one with 130.  A sweep exits with 0 once its table is written,
whatever the runs' status (the table says which diverged).
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Callable, Optional, Sequence

from .scenario import ScenarioError, builtin_names, load_scenario

EXIT_OK = 0
EXIT_DIVERGED = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130


class CliError(Exception):
    """A user error: printed as one line, exit status 2."""


def _progress(quiet: bool, label: str):
    """A rich progress bar on stderr (a no-op when quiet or not a terminal)."""
    from contextlib import nullcontext

    if quiet or not sys.stderr.isatty():
        return nullcontext(None)
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    return Progress(
        TextColumn(f"[bold]{label}[/bold]"),
        BarColumn(),
        TextColumn("{task.fields[t]:.2f}/{task.total:.2f} s sim"),
        TimeRemainingColumn(),
        transient=True,
        console=__import__("rich.console", fromlist=["Console"]).Console(stderr=True),
    )


def run_scenario_to_folder(
    sc,
    out: Path,
    *,
    figures: bool = True,
    quiet: bool = False,
    label: Optional[str] = None,
    extra_outputs: Optional[Callable[[object, Path], None]] = None,
):
    """Simulate ``sc`` and write its run folder atomically.

    Returns
    -------
    (Result, dict)
        The result and its metrics.
    """
    from .metrics import compute_metrics, json_safe
    from .result import RunWriter, write_json
    from .simulate import simulate
    from .models import column_names

    cols = column_names(sc.robot.n, len(sc.obstacles))
    with RunWriter(out, cols) as writer:
        (writer.path / "scenario.toml").write_text(sc.to_toml(), encoding="utf-8")
        with _progress(quiet, label or sc.name) as bar:
            task = bar.add_task("sim", total=sc.simulation.duration, t=0.0) if bar else None

            def progress(t_done: float, t_total: float) -> None:
                if bar is not None:
                    bar.update(task, completed=t_done, t=t_done)

            res = simulate(sc, progress=progress, on_chunk=writer.write_rows)
        met = compute_metrics(res)
        write_json(writer.path / "metrics.json", json_safe(met))
        if figures and len(res.t) > 1:
            from .plots import save_run_figures

            save_run_figures(res, writer.path)
        if extra_outputs is not None:
            extra_outputs(res, writer.path)
        writer.commit()
    return res, met


def _fmt_mm(v: float) -> str:
    return "n/a" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v * 1e3:.3g} mm"


def cmd_run(args: argparse.Namespace) -> int:
    sc = load_scenario(args.scenario, args.set)
    out = Path(args.out) if args.out else Path("runs") / sc.name
    res, met = run_scenario_to_folder(sc, out, figures=not args.no_figures, quiet=args.quiet)
    if not args.quiet:
        print(
            f"{sc.name}: {met['status']}  rms error (2nd half) {_fmt_mm(met['rms_error_second_half_m'])}"
            f"  min clearance {_fmt_mm(met['min_clearance_m'])}"
            f"  collision {'yes' if met['collision'] else 'no'}  ({res.wall_time:.2f} s wall)"
        )
        print(f"wrote {out}/")
    if res.status == "diverged":
        print(f"avsc: {res.message}", file=sys.stderr)
        return EXIT_DIVERGED
    if res.status == "interrupted":
        print(f"avsc: {res.message}; partial run kept in {out}", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_OK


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
    import json
    import time

    from .batch import default_workers, simulate_many
    from .sweep import SweepError, build_points, check_points, table_rows, to_csv, to_markdown, write_sweep_folder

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


def cmd_scenarios(args: argparse.Namespace) -> int:
    for name in builtin_names():
        sc = load_scenario(name)
        print(f"{name:24s} {sc.description}")
    return EXIT_OK


def cmd_controllers(args: argparse.Namespace) -> int:
    from .controllers import CONTROLLERS

    for name, info in CONTROLLERS.items():
        print(f"{name:24s} {info.summary}")
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="avsc",
        description="Adaptive variable-structure control of redundant robots with obstacle avoidance "
        "(Madani, Daachi & Benallegue 2013).",
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    r = sub.add_parser("run", help="simulate a scenario and write a run folder")
    r.add_argument("scenario", help="built-in name (see `avsc scenarios`) or path to a TOML file")
    r.add_argument("--out", help="run folder to write (default: runs/NAME)")
    r.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE", help="override a key")
    r.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    r.add_argument("--no-report", action="store_true", help="skip the HTML report")
    r.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")
    r.set_defaults(func=cmd_run)

    w = sub.add_parser(
        "sweep",
        help="run a grid or a random sample over --set keys on all cores; one table row per run",
        description="Run many variants of a scenario on all cores and write sweep.csv / sweep.md "
        "(one row per run: swept values, status, metrics).  KEY is any --set key "
        "(section.key, obstacles.0.radius).  Grid values are TOML values separated by commas "
        "(commas inside [...] or quotes do not split).  --grid and --sample combine: every grid point "
        "is crossed with the same sampled points.",
    )
    w.add_argument("scenario", help="built-in name or path to a TOML file")
    w.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="fixed override for every run")
    w.add_argument("--grid", action="append", default=[], metavar="KEY=V1,V2,...", help="grid values of KEY (repeatable; Cartesian product)")
    w.add_argument("--sample", type=int, metavar="N", help="number of random points over the --range keys")
    w.add_argument(
        "--range",
        action="append",
        default=[],
        metavar="KEY=LO:HI[:log]",
        help="sample KEY uniformly in [LO, HI] (log-uniformly with :log; integer keys draw integers)",
    )
    w.add_argument("--seed", type=int, default=0, help="seed of the random sample (default 0)")
    w.add_argument("--workers", type=int, metavar="N", help="processes (default: all cores)")
    w.add_argument("--out", help="folder to write (default: runs/sweep-NAME)")
    w.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")
    w.set_defaults(func=cmd_sweep)

    s = sub.add_parser("scenarios", help="list the built-in scenarios")
    s.set_defaults(func=cmd_scenarios)

    c = sub.add_parser("controllers", help="list the control laws")
    c.set_defaults(func=cmd_controllers)
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ScenarioError, CliError) as exc:
        print(f"avsc: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except FileNotFoundError as exc:
        print(f"avsc: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("avsc: interrupted; nothing written", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        return EXIT_OK


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

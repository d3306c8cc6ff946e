"""The ``avsc`` command line.

``avsc run SCENARIO [--out DIR] [--set section.key=value ...]``
    Simulate a scenario and write a run folder.
``avsc compare SCENARIO [--controllers a,b,...] [--out DIR] [--set ...]``
    Run several control laws on one scenario; write one run folder per law,
    ``comparison.csv``, ``comparison.md`` and overlay figures.
``avsc scenarios``
    List the built-in scenarios.
``avsc controllers``
    List the control laws.

Errors in the input are reported in one line naming the field, with exit
status 2 and nothing written.  A diverged run exits with status 1, an
interrupted one with 130.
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


def cmd_compare(args: argparse.Namespace) -> int:
    import shutil
    import tempfile

    from .compare import check_controller_names, comparison_csv, comparison_markdown, comparison_rows, controller_variants
    from .controllers import CONTROLLERS
    from .result import replace_folder

    names = check_controller_names(args.controllers.split(",")) if args.controllers else list(CONTROLLERS)
    sc = load_scenario(args.scenario, args.set)
    variants = controller_variants(sc, names)
    out = Path(args.out) if args.out else Path("runs") / f"{sc.name}-compare"
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    command = "avsc compare " + " ".join(
        [args.scenario]
        + ([f"--controllers {args.controllers}"] if args.controllers else [])
        + [f"--set {x}" for x in args.set]
    )
    try:
        metrics: dict[str, dict] = {}
        runs = []
        for i, var in enumerate(variants):
            name = var.controller.name
            label = f"[{i + 1}/{len(variants)}] {name}"
            res, met = run_scenario_to_folder(
                var, tmp / name, figures=not args.no_figures, quiet=args.quiet, label=label
            )
            if res.status == "interrupted":
                raise KeyboardInterrupt
            metrics[name] = met
            runs.append((name, res))
            if not args.quiet:
                extra = f" ({res.message})" if res.status != "ok" else ""
                print(
                    f"{label:24s} {met['status']:9s} rms error (2nd half) {_fmt_mm(met['rms_error_second_half_m'])}"
                    f"  min clearance {_fmt_mm(met['min_clearance_m'])}"
                    f"  collision {'yes' if met['collision'] else 'no'}  ({res.wall_time:.2f} s wall){extra}",
                    flush=True,
                )
        rows = comparison_rows(metrics)
        (tmp / "comparison.csv").write_text(comparison_csv(rows), encoding="utf-8")
        (tmp / "comparison.md").write_text(comparison_markdown(rows, sc, command), encoding="utf-8")
        if not args.no_figures:
            from .plots_compare import save_compare_figures

            save_compare_figures(runs, tmp)
        replace_folder(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if not args.quiet:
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

    cp = sub.add_parser(
        "compare",
        help="run several control laws on one scenario and compare them",
        description="Run every law (or those given) on one scenario, changing only controller.name. "
        "Writes one run folder per law, comparison.csv, comparison.md and overlay figures. "
        "A law that diverges is a result (its row says so), not an error.",
    )
    cp.add_argument("scenario", help="built-in name (see `avsc scenarios`) or path to a TOML file")
    cp.add_argument(
        "--controllers", metavar="A,B,...", help="comma-separated names from `avsc controllers` (default: all)"
    )
    cp.add_argument("--out", help="compare folder to write (default: runs/NAME-compare)")
    cp.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE", help="override a key")
    cp.add_argument("--no-figures", action="store_true", help="skip all figures")
    cp.add_argument("-q", "--quiet", action="store_true", help="no progress or summary")
    cp.set_defaults(func=cmd_compare)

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

"""The ``avsc`` command line.

``avsc run SCENARIO [--out DIR] [--set section.key=value ...]``
    Simulate a scenario and write a run folder.
``avsc scenarios``
    List the built-in scenarios.
``avsc controllers``
    List the control laws.
``avsc stability SCENARIO [--out DIR] [--periods-ms ...] [--key KEY] [--values ...]``
    Map stability over the control period against a scenario key (default
    ``criterion.h_scale``): a CSV and a heat-map figure.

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


def _split(text: str, what: str) -> list[str]:
    items = [x.strip() for x in text.split(",") if x.strip()]
    if not items:
        raise CliError(f"{what}: needs a comma-separated list")
    return items


def _periods_ms(text: str) -> list[float]:
    out = []
    for x in _split(text, "--periods-ms"):
        try:
            v = float(x)
        except ValueError:
            raise CliError(f"--periods-ms: {x!r} is not a number (control periods in ms)") from None
        if not (math.isfinite(v) and v > 0.0):
            raise CliError(f"--periods-ms: periods must be > 0 ms; got {x}")
        out.append(v * 1e-3)
    return out


def _cell_progress(quiet: bool, total: int, describe: Callable[[int], str]):
    """Progress over map cells: a bar on a terminal, else one line per cell on stderr."""
    from contextlib import contextmanager

    @contextmanager
    def ctx():
        if quiet:
            yield lambda done, tot, i, met: None
            return
        if sys.stderr.isatty():
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

            with Progress(TextColumn("[bold]stability[/bold]"), BarColumn(), MofNCompleteColumn(),
                          TimeRemainingColumn(), transient=True, console=Console(stderr=True)) as bar:
                task = bar.add_task("cells", total=total)
                yield lambda done, tot, i, met: bar.update(task, completed=done)
            return

        def line(done: int, tot: int, i: int, met: dict) -> None:
            print(f"[{done}/{tot}] {describe(i)}: {met['status']}", file=sys.stderr, flush=True)

        yield line

    return ctx()


def _write_folder_atomically(out: Path, write: Callable[[Path], None]) -> None:
    """Fill a temporary sibling of ``out`` with ``write(folder)``, then rename it into place."""
    import os
    import shutil
    import tempfile

    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        write(tmp)
        if out.exists():
            trash = Path(tempfile.mkdtemp(prefix=f".{out.name}.old.", dir=out.parent))
            os.replace(out, trash / "old")
            os.replace(tmp, out)
            shutil.rmtree(trash, ignore_errors=True)
        else:
            os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def cmd_stability(args: argparse.Namespace) -> int:
    from . import stability as st

    periods = _periods_ms(args.periods_ms) if args.periods_ms else list(st.DEFAULT_PERIODS)
    values = _split(args.values, "--values") if args.values else list(st.DEFAULT_VALUES)
    if args.values is None and args.key != st.DEFAULT_KEY:
        raise CliError(f"--values: needed with --key {args.key} (the defaults are for {st.DEFAULT_KEY})")
    if args.jobs is not None and args.jobs < 1:
        raise CliError(f"--jobs: must be >= 1; got {args.jobs}")
    base = load_scenario(args.scenario, args.set)
    cells = st.build_cells(args.scenario, args.set, periods, args.key, values, args.duration)
    out = Path(args.out) if args.out else Path("runs") / f"stability-{base.name}"
    jobs = args.jobs or st.default_jobs()

    def describe(i: int) -> str:
        return f"T = {cells[i].period * 1e3:g} ms, {args.key} = {cells[i].requested}"

    with _cell_progress(args.quiet, len(cells), describe) as prog:
        metrics = st.simulate_cells([c.scenario for c in cells], jobs=jobs, progress=prog)
    rows = st.stability_rows(cells, metrics, args.key)

    def write(folder: Path) -> None:
        (folder / "scenario.toml").write_text(base.to_toml(), encoding="utf-8")
        st.write_csv(folder / "stability.csv", rows)
        if not args.no_figures:
            _save_stability_figure(st.grid_arrays(rows), folder, args.key)

    _write_folder_atomically(out, write)
    if not args.quiet:
        g = st.grid_arrays(rows)
        for i, v in enumerate(g["values"]):
            ok = g["periods"][g["stable"][i]]
            lim = f"stable up to {ok.max() * 1e3:.3g} ms" if ok.size else "never stable"
            gaps = " (with gaps)" if ok.size and not g["stable"][i][g["periods"] <= ok.max()].all() else ""
            print(f"{args.key} = {v:.4g}{' (auto)' if g['requested'][i] == 'auto' else ''}: {lim}{gaps}")
        print(f"wrote {out}/")
    return EXIT_OK


def _save_stability_figure(g: dict, folder: Path, key: str) -> None:
    import matplotlib.pyplot as plt

    from .plots import STYLE, save_figure
    from .stability_plot import plot_stability_map

    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(1.2 + 0.75 * len(g["periods"]), 1.4 + 0.42 * len(g["values"])))
        plot_stability_map(g["periods"], g["values"], g["rms"], g["stable"], t_end=g["t_end"],
                           collision=g["collision"], requested=g["requested"], key=key, ax=ax)
        save_figure(fig, folder, "stability_map")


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

    s = sub.add_parser("scenarios", help="list the built-in scenarios")
    s.set_defaults(func=cmd_scenarios)

    c = sub.add_parser("controllers", help="list the control laws")
    c.set_defaults(func=cmd_controllers)

    m = sub.add_parser("stability", help="map stable/diverged over the control period against a scenario key")
    m.add_argument("scenario", help="built-in name or path to a TOML file (the base of every cell)")
    m.add_argument("--out", help="folder to write (default: runs/stability-NAME)")
    m.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE", help="override a key in every cell")
    m.add_argument("--periods-ms", help="comma-separated control periods [ms] (default: 0.05,0.1,0.2,0.35,0.5,0.75,1,1.5,2)")
    m.add_argument("--key", default="criterion.h_scale", help="the scenario key of the rows (default: criterion.h_scale)")
    m.add_argument("--values", help="comma-separated values of --key (default for h_scale: 0.05,0.1,0.2,auto,0.5,0.7,1)")
    m.add_argument("--duration", type=float, help="simulated time per cell [s] (default: the scenario's)")
    m.add_argument("--jobs", type=int, help="worker processes (default: the usable cores, at most 2)")
    m.add_argument("--no-figures", action="store_true", help="write the CSV only")
    m.add_argument("-q", "--quiet", action="store_true", help="no progress or summary")
    m.set_defaults(func=cmd_stability)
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

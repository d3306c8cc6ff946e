"""The ``avsc`` command line.

``avsc run SCENARIO [--out DIR] [--set section.key=value ...]``
    Simulate a scenario and write a run folder.
``avsc soak SCENARIO [--duration 600] [--window 20] [--out DIR] [--set ...]``
    A long run, with the metrics of every window (``windows.csv``) and ``soak.png``.
``avsc scenarios``
    List the built-in scenarios.
``avsc controllers``
    List the control laws.

Errors in the input are reported in one line naming the field, with exit
status 2 and nothing written.  A diverged run exits with status 1, an
interrupted one with 130: the first Ctrl-C during the simulation keeps the
samples so far in a run folder marked ``"status": "interrupted"``; a Ctrl-C
(or SIGTERM) at any other moment leaves no folder.
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import signal
import sys
import time
from pathlib import Path
from typing import Callable, Optional, Sequence

from .scenario import ScenarioError, builtin_names, load_scenario

EXIT_OK = 0
EXIT_DIVERGED = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130

FIGURE_ROWS = 50_000
"""Logged samples kept in memory for the figures at most; longer runs keep a decimated copy."""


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
    window: Optional[float] = None,
    figure_rows: int = FIGURE_ROWS,
):
    """Simulate ``sc`` and write its run folder atomically, streaming the log.

    Every chunk of logged rows goes to ``trajectory.csv`` and to a
    :class:`~avsc.metrics.MetricsAccumulator` as it is produced; only a copy
    decimated to at most ``figure_rows`` rows (all rows for shorter runs) is
    kept, for the figures and ``extra_outputs``.  Memory therefore does not
    grow with the duration.

    Parameters
    ----------
    sc : Scenario
    out : Path
        The run folder; an existing one is replaced only if it is an earlier avsc output.
    figures : bool
        Write the per-run figures.
    quiet : bool
        No progress bar.
    label : str, optional
        Progress-bar label (default: the scenario's name).
    extra_outputs : callable, optional
        ``extra_outputs(result, folder)`` writes more files into the temporary folder.
    window : float, optional
        Also write ``windows.csv``: the metrics of consecutive windows of this many
        seconds, with ``wall_s``, the wall-clock time each window took (simulation
        and writing), so that a slow-down would show.
    figure_rows : int
        Rows kept for the figures at most.

    Returns
    -------
    (Result, dict)
        The result (its ``data`` is the kept copy, ``stride`` says how it was
        decimated) and the metrics of all the rows.
    """
    from .metrics import WINDOW_COLUMNS, MetricsAccumulator, json_safe
    from .models import column_names
    from .result import RowDecimator, RunWriter, write_json, write_windows
    from .simulate import simulate

    cols = column_names(sc.robot.n, len(sc.obstacles))
    expected_rows = sc.simulation.n_steps // sc.simulation.log_every + 1
    with RunWriter(out, cols) as writer:
        (writer.path / "scenario.toml").write_text(sc.to_toml(), encoding="utf-8")
        acc = MetricsAccumulator(sc, cols, window=window)
        kept = RowDecimator(expected_rows, figure_rows)
        wall: dict[int, float] = {}  # window index -> wall-clock seconds
        clock = [time.perf_counter()]

        def on_chunk(rows) -> None:
            writer.write_rows(rows)
            acc.update(rows)
            kept.update(rows)
            if window is not None:
                now = time.perf_counter()
                w = int(rows[-1, 0] // window)
                wall[w] = wall.get(w, 0.0) + now - clock[0]
                clock[0] = now

        with _progress(quiet, label or sc.name) as bar:
            task = bar.add_task("sim", total=sc.simulation.duration, t=0.0) if bar else None

            def progress(t_done: float, t_total: float) -> None:
                if bar is not None:
                    bar.update(task, completed=t_done, t=t_done)

            res = simulate(sc, progress=progress, on_chunk=on_chunk, keep=False)
        res = dataclasses.replace(res, data=kept.data(len(cols)), stride=kept.stride)
        met = acc.metrics(res.status, res.message, res.t_end)
        write_json(writer.path / "metrics.json", json_safe(met))
        if window is not None:
            windows = acc.windows()
            for rec in windows:
                rec["wall_s"] = wall.get(int(round(rec["t_start"] / window)), 0.0)
            write_windows(writer.path / "windows.csv", windows, WINDOW_COLUMNS + ["wall_s"])
        if figures and len(res.t) > 1:
            from .plots import save_run_figures

            save_run_figures(res, writer.path)
            if window is not None:
                from .plots import save_soak_figure

                save_soak_figure(res, windows, writer.path)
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
        if met["collision"]:
            print(
                f"collision: first at t = {met['first_collision_time_s']:g} s, "
                f"{met['collision_time_s']:g} s in all, link(s) {', '.join(map(str, met['collided_links']))}"
            )
        if met["faults"]["active"]:
            print(f"faults: {_fault_line(met['faults'])}")
        print(f"wrote {out}/")
    if res.status == "diverged":
        print(f"avsc: {res.message}", file=sys.stderr)
        return EXIT_DIVERGED
    if res.status == "interrupted":
        print(f"avsc: {res.message}; partial run kept in {out}", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_OK


def _fault_line(f: dict) -> str:
    """One line of what the faults did (the ``faults`` table of metrics.json)."""
    parts = []
    for name in f["active"]:
        if name == "measurement_noise":
            parts.append(f"noise q {f['q_noise_std']:g} rad, dq {f['dq_noise_std']:g} rad/s (seed {f['seed']})")
        elif name == "dropped_samples":
            parts.append(f"{f['dropped_samples']} of {f['control_samples']} samples dropped")
        elif name == "delay":
            parts.append("one-sample delay")
        elif name == "torque_saturation":
            parts.append(f"torque at its limit in {100 * f['saturated_fraction']:.1f} % of samples")
        elif name == "actuator_failure":
            parts.append(f"joint {f['failed_joint']} actuator off from t = {f['failure_time_s']:g} s")
    return "; ".join(parts)


def cmd_soak(args: argparse.Namespace) -> int:
    if not args.window > 0:
        raise CliError(f"--window: must be > 0 s; got {args.window:g}")
    overrides = [f"simulation.duration={args.duration!r}"] + args.set
    sc = load_scenario(args.scenario, overrides)
    out = Path(args.out) if args.out else Path("runs") / f"{sc.name}-soak"
    res, met = run_scenario_to_folder(sc, out, figures=not args.no_figures, quiet=args.quiet, window=args.window)
    if not args.quiet:
        print(
            f"{sc.name} soak: {met['status']} at t = {met['t_end']:g} s  rms error (2nd half) "
            f"{_fmt_mm(met['rms_error_second_half_m'])}  chattering {met['torque_variation_per_s']:.4g} N m/s  "
            f"largest kappa_hat {max(met['max_kappa_hat']):.4g}  ({res.wall_time:.1f} s wall)"
        )
        print(f"wrote {out}/ (windows.csv: one row per {args.window:g} s)")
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

    k = sub.add_parser("soak", help="a long run with windowed metrics (windows.csv, soak.png)")
    k.add_argument("scenario", help="built-in name or path to a TOML file")
    k.add_argument("--duration", type=float, default=600.0, help="simulated time [s] (default 600)")
    k.add_argument("--window", type=float, default=20.0, help="window of windows.csv [s] (default 20)")
    k.add_argument("--out", help="run folder to write (default: runs/NAME-soak)")
    k.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE", help="override a key")
    k.add_argument("--no-figures", action="store_true", help="skip the figures")
    k.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")
    k.set_defaults(func=cmd_soak)

    s = sub.add_parser("scenarios", help="list the built-in scenarios")
    s.set_defaults(func=cmd_scenarios)

    c = sub.add_parser("controllers", help="list the control laws")
    c.set_defaults(func=cmd_controllers)
    return p


def _terminate(signum, frame) -> None:
    # SIGTERM (kill, a scheduler's time limit) unwinds like Ctrl-C, so that no
    # temporary folder is left behind
    raise KeyboardInterrupt


def main(argv: Optional[Sequence[str]] = None) -> int:
    from .result import OutputError

    parser = build_parser()
    args = parser.parse_args(argv)
    previous_term = None
    try:
        if signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:
            previous_term = signal.signal(signal.SIGTERM, _terminate)
    except ValueError:  # not the main thread
        pass
    try:
        return args.func(args)
    except (ScenarioError, CliError, OutputError) as exc:
        print(f"avsc: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt as exc:
        print(f"avsc: interrupted; {exc.args[0] if exc.args else 'nothing written'}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        return EXIT_OK
    except OSError as exc:  # disk full, permissions: the run folder was not committed
        print(f"avsc: error: {exc}; nothing written", file=sys.stderr)
        return EXIT_USAGE
    finally:
        if previous_term is not None:
            signal.signal(signal.SIGTERM, previous_term)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

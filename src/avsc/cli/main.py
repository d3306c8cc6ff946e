"""The ``avsc`` command line.

``avsc run SCENARIO [--out DIR] [--set section.key=value ...] [--duration S] [--no-figures] [--svg] [--no-report]``
    Simulate a scenario and write a run folder (PNG figures and ``report.html`` included;
    ``--svg`` adds an SVG of every figure, ``--no-figures`` skips the figures, ``--no-report`` the report).
``avsc animate RUN_DIR [--fps 25] [--no-mp4] [--still T] [--engine {auto,2d,mujoco}] [--out FILE]``
    Write ``animation.gif`` (and ``animation.mp4`` where ffmpeg exists) from a saved planar run;
    a spatial arm's run (the default ``--engine auto``, or ``--engine mujoco``) is rendered in
    3-D off-screen by MuJoCo (EGL), the 2-D animation being the fallback where EGL is missing.
``avsc report DIR``
    Write ``report.html`` for a run folder or a compare folder, from the saved files.
``avsc compare SCENARIO [--controllers a,b,...] [--out DIR] [--set ...] [--duration S] [--workers N]``
    Run several control laws on one scenario; write one run folder per law,
    ``comparison.csv``, ``comparison.md``, overlay figures (Figs. 11-13) and ``report.html``.
``avsc soak SCENARIO [--duration 600] [--window 20] [--out DIR] [--set ...]``
    A long run, with the metrics of every window (``windows.csv``) and ``soak.png``.
``avsc sweep SCENARIO (--grid KEY=V1,V2,... | --sample N --range KEY=LO:HI ...) [--workers N] [--out DIR] [--cluster C]``
    Run a grid or a random sample of scenarios over all cores (or a Dask
    cluster, :mod:`avsc.studies.executors`); write one table row per run (see :mod:`avsc.studies.sweep`)
    and ``robustness.png`` (:mod:`avsc.views.sweep_plot`).
``avsc tune SCENARIO [--trials 200] [--range KEY=LO:HI[:log] ...] [--robust K] [--workers N] [--out DIR]``
    Tune the law's gains with Optuna (see :mod:`avsc.cli.tune`).
``avsc scenarios``
    List the built-in scenarios.
``avsc controllers``
    List the control laws.
``avsc envelope SCENARIO [--speeds ...] [--offsets ...] [--out DIR] [--set ...]``
    Map obstacle speed against approach offset (:mod:`avsc.studies.envelope`): avoided,
    collided, lost tracking or diverged per cell; a CSV, a heat map and a report section.
``avsc robot SCENARIO --listen 127.0.0.1:PORT --token-file PATH [--out DIR] [--watchdog N]``
    The scenario's plant in real time at the control rate, driven over UDP (:mod:`avsc.deploy`).
``avsc drive SCENARIO --robot udp://127.0.0.1:PORT --token-file PATH [--out DIR]``
    :class:`avsc.Controller` against such a robot, with nothing but its packets (:mod:`avsc.cli.deploy`).
``avsc stability SCENARIO [--out DIR] [--periods-ms ...] [--key KEY] [--values ...] [--workers N]``
    Map stability over the control period against a scenario key (default
    ``criterion.h_scale``): a CSV and a heat-map figure.

Errors in the input are reported in one line naming the field, with exit
status 2 and nothing written.  A diverged run exits with status 1, a run that
finished with a link inside an obstacle (``"status": "collided"``) with 3, an
interrupted one with 130: the first Ctrl-C during the simulation keeps the
samples so far in a run folder marked ``"status": "interrupted"`` and draws its
figures; a second Ctrl-C while they are drawn skips the figures and the report
and keeps the data (trajectory, metrics, scenario).  A Ctrl-C (or SIGTERM) at any
other moment leaves no folder.  A sweep exits with 0 once its table is written,
whatever the runs' status (the table says which diverged); stopped by Ctrl-C, it keeps the rows
finished so far and exits with 130.  ``sweep``, ``compare``, ``stability``, ``tune`` and
``envelope`` take ``--cluster ADDRESS`` (a Dask scheduler) or ``--cluster local:N``.

The options several commands share (``--out``, ``--set``, ``--duration``, ``--workers``,
``--no-figures``, ``--svg``, ``--no-report``, ``-q``) mean the same on each: :mod:`avsc.cli.options`.
Without ``--out`` a command writes ``runs/NAME`` plus its suffix, NAME being the run's name
(:mod:`avsc.cli.folders`).
"""
# One piece on purpose (about 400 lines of code, 680 with docstrings): the dispatcher holds every subcommand's arguments in one
# parser, so that `avsc --help` and the options of all commands read in one place, beside the
# path of a single run (run, soak) that compare reuses.  The other subcommands are modules of
# their own (animate, compare, report, stability, sweep).
from __future__ import annotations

import argparse
import dataclasses
import math
import signal
import sys
import time
from contextlib import nullcontext
from pathlib import Path
from typing import Callable, Optional, Sequence

from ..results.outcomes import saturation_line
from ..scenario import ScenarioError, builtin_names, load_scenario
from ..scenario.notes import notes_to
from .folders import output_folder, shown
from .options import (add_cluster_option, add_duration, add_out, add_outputs, add_quiet, add_scenario, add_svg,
                      add_set, add_workers, overrides)
from .._glossary import COMMAND
from .exits import (  # noqa: F401 (the exit codes and CliError are part of avsc.cli.main's interface)
    EXIT_CODES, EXIT_COLLIDED, EXIT_DIVERGED, EXIT_HELP, EXIT_INTERRUPTED, EXIT_OK, EXIT_SATURATED, EXIT_USAGE,
    CliError, _exit_status, exit_code,
)

FIGURE_ROWS = 50_000
"""Logged samples kept in memory for the figures at most; longer runs keep a decimated copy."""


def _progress(quiet: bool, label: str, unit: str = "{task.fields[t]:.2f}/{task.total:.2f} s sim"):
    """A rich progress bar on stderr (a no-op when quiet or not a terminal)."""
    if quiet or not sys.stderr.isatty():
        return nullcontext(None)
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    return Progress(
        TextColumn(f"[bold]{label}[/bold]"),
        BarColumn(),
        TextColumn(unit),
        TimeRemainingColumn(),
        transient=True,
        console=__import__("rich.console", fromlist=["Console"]).Console(stderr=True),
    )


def compile_notice(sc, quiet: bool) -> bool:
    """Say on stderr, before it happens, that the first run compiles (else the bar sits at 0).

    The figure said is :data:`avsc.sim.compile_progress.COMPILE_CPU_S`.

    Parameters
    ----------
    sc : Scenario
        The scenario about to be run (its loop: built-in, MuJoCo or spatial).
    quiet : bool
        Say nothing.

    Returns
    -------
    bool
        Whether it was said (the loop compiles and ``quiet`` is False).
    """
    from ..sim.simulate import compile_notice_text, loop_kind
    from ..sim.simulate import compile_pending

    if quiet or not compile_pending(sc):
        return False
    print(f"avsc: {compile_notice_text(loop_kind(sc))}", file=sys.stderr, flush=True)
    return True


def run_scenario_to_folder(
    sc,
    out: Path,
    *,
    figures: bool = True,
    svg: bool = False,
    report: bool = True,
    quiet: bool = False,
    label: Optional[str] = None,
    extra_outputs: Optional[Callable[[object, Path], None]] = None,
    window: Optional[float] = None,
    figure_rows: int = FIGURE_ROWS,
    result=None,
):
    """Simulate ``sc`` and write its run folder atomically, streaming the log.

    The folder gets ``scenario.toml``, ``trajectory.csv``, ``metrics.json``, the figures,
    whatever ``extra_outputs(result, folder)`` writes, and ``report.html``.
    Every chunk of logged rows goes to ``trajectory.csv`` and to a
    :class:`~avsc.results.metrics.MetricsAccumulator` as it is produced; only a copy
    decimated to at most ``figure_rows`` rows (all rows for shorter runs) is
    kept, for the figures and ``extra_outputs``.  Memory therefore does not
    grow with the duration.

    Parameters
    ----------
    sc : Scenario
    out : Path
        The run folder; an existing one is replaced only if it is an earlier avsc output.
    figures : bool
        Write the per-run figures (:data:`avsc.views.plots.RUN_FIGURES`), as PNG.
    svg : bool
        Also write each figure as SVG.
    report : bool
        Write ``report.html``.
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
    result : Result, optional
        A run already simulated (elsewhere: a worker, a cluster) with all its rows: it is
        written instead of simulating ``sc`` again.

    Returns
    -------
    (Result, dict)
        The result (its ``data`` is the kept copy, ``stride`` says how it was
        decimated) and the metrics of all the rows.
    """
    from ..results.metrics import WINDOW_COLUMNS, MetricsAccumulator, json_safe
    from ..sim.models import scenario_columns
    from ..results.result import RowDecimator, RunWriter, sigint_deferred, write_json, write_windows
    from ..sim.simulate import simulate

    cols = scenario_columns(sc)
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

        if result is not None:
            res = result
            if len(res.data):
                on_chunk(res.data)
        else:
            from ..sim.compile_progress import compile_progress
            from ..sim.simulate import loop_kernel

            compiling = compile_progress(loop_kernel(sc)) if compile_notice(sc, quiet) else nullcontext()
            with compiling, _progress(quiet, label or sc.name) as bar:
                task = bar.add_task("sim", total=sc.simulation.duration, t=0.0) if bar else None

                def progress(t_done: float, t_total: float) -> None:
                    if bar is not None:
                        bar.update(task, completed=t_done, t=t_done)

                res = simulate(sc, progress=progress, on_chunk=on_chunk, keep=False)
        res = dataclasses.replace(res, data=kept.data(len(cols)), stride=kept.stride)
        met = acc.metrics(res.status, res.message, res.t_end, res.final_state.get("saturation"),
                          contact=res.final_state.get("contact"))
        write_json(writer.path / "metrics.json", json_safe(met))
        if window is not None:
            windows = acc.windows()
            for rec in windows:
                rec["wall_s"] = wall.get(int(round(rec["t_start"] / window)), 0.0)
            write_windows(writer.path / "windows.csv", windows, WINDOW_COLUMNS + ["wall_s"])
        partial = res.status == "interrupted"
        drawing = (figures and len(res.t) > 1) or extra_outputs is not None or report
        if partial and drawing:  # the first Ctrl-C: say what happens now, and what a second one does
            print(f"avsc: {res.message}; keeping the partial run, drawing its figures "
                  "(Ctrl-C again skips them; the data is kept)", file=sys.stderr, flush=True)
        kept = {p.name for p in writer.path.iterdir()}
        try:
            _draw(res, sc, writer.path, figures=figures, svg=svg, report=report, extra_outputs=extra_outputs,
                  windows=windows if window is not None else None)
        except KeyboardInterrupt:
            if not partial:  # a run interrupted only now: nothing is kept (module docstring)
                raise
            # the second Ctrl-C: drop what was being drawn (a figure may be half written), keep the data
            with sigint_deferred():
                for p in writer.path.iterdir():
                    if p.name not in kept:
                        p.unlink()
                writer.commit()
            print(f"avsc: Ctrl-C again: figures and report skipped (`avsc report {out}` draws them "
                  "from the saved data)", file=sys.stderr, flush=True)
            return res, met
        writer.commit()
    return res, met


def _draw(res, sc, folder: Path, *, figures: bool, svg: bool, report: bool, extra_outputs, windows) -> None:
    """The figures (PNG, and SVG with ``svg``), the extra outputs and ``report.html`` of a run folder being written."""
    if figures and len(res.t) > 1:
        from ..views.plots import save_arm_figures

        save_arm_figures(res, folder, svg=svg)
        if windows is not None:
            from ..views.plots import save_soak_figure

            save_soak_figure(res, windows, folder, svg=svg)
    if extra_outputs is not None:
        extra_outputs(res, folder)
    if report:
        from ..views.report import write_report

        write_report(folder, render_missing=False)


def _fmt_mm(v: float) -> str:
    return "n/a" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v * 1e3:.3g} mm"


@COMMAND
def cmd_run(args: argparse.Namespace) -> int:
    """``avsc run``."""
    sc = load_scenario(args.scenario, overrides(args))
    out = output_folder(args.out, args.scenario, name=sc.name, quiet=args.quiet)
    res, met = run_scenario_to_folder(
        sc, out, figures=not args.no_figures, svg=args.svg, report=not args.no_report, quiet=args.quiet
    )
    if not args.quiet:
        print(
            f"{sc.name}: {met['status']}  rms error (2nd half) {_fmt_mm(met['rms_error_second_half_m'])}"
            + (f", orientation {met['rms_orientation_error_second_half_rad']:.3g} rad"
               if "rms_orientation_error_second_half_rad" in met else "")
            + f"  min clearance {_fmt_mm(met['min_clearance_m'])}"
            f"  collision {'yes' if met['collision'] else 'no'}  ({res.wall_time:.2f} s wall)"
        )
        if met["collision"]:
            touch = met.get("first_contact_time_s")  # seen at every control period (sim.contact)
            first = touch if touch is not None else met["first_collision_time_s"]
            print(
                f"collision: first at t = {first:g} s, "
                f"{met['collision_time_s']:g} s in all in the log, link(s) {', '.join(map(str, met['collided_links']))}"
                + ("" if touch is None else f"; first contact {met['first_contact_depth_m'] * 1e3:.3g} mm deep "
                   f"(link {met['first_contact_link']}), deepest {met['max_penetration_m'] * 1e3:.3g} mm")
            )
        if met["faults"]["active"]:
            print(f"faults: {_fault_line(met['faults'])}")
        print(saturation_line(met))
        print(f"wrote {out}/")
    return _exit_status(res, out)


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


@COMMAND
def cmd_soak(args: argparse.Namespace) -> int:
    """``avsc soak``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (``avsc soak --help`` lists the options).

    Returns
    -------
    int
        The exit status of the run (:func:`exit_code`).
    """
    if not args.window > 0:
        raise CliError(f"--window: must be > 0 s; got {args.window:g}")
    sc = load_scenario(args.scenario, overrides(args))
    out = output_folder(args.out, args.scenario, "-soak", name=sc.name, quiet=args.quiet)
    res, met = run_scenario_to_folder(
        sc, out, figures=not args.no_figures, svg=args.svg, report=not args.no_report, quiet=args.quiet,
        window=args.window
    )
    if not args.quiet:
        print(
            f"{sc.name} soak: {met['status']} at t = {met['t_end']:g} s  rms error (2nd half) "
            f"{_fmt_mm(met['rms_error_second_half_m'])}  chattering {met['torque_variation_per_s']:.4g} N m/s  "
            f"largest kappa_hat {max(met['max_kappa_hat']):.4g}  ({res.wall_time:.1f} s wall)"
        )
        print(saturation_line(met))
        print(f"wrote {out}/ (windows.csv: one row per {args.window:g} s)")
    return _exit_status(res, out)


def _run_dir(path: str) -> Path:
    folder = shown(path)
    if not folder.is_dir():
        raise CliError(f"RUN_DIR {path}: no such folder")
    if not ((folder / "trajectory.csv").is_file() and (folder / "scenario.toml").is_file()):
        raise CliError(f"RUN_DIR {path}: not a run folder (needs trajectory.csv and scenario.toml)")
    return folder


@COMMAND
def cmd_scenarios(args: argparse.Namespace) -> int:
    """``avsc scenarios``."""
    for name in builtin_names():
        sc = load_scenario(name)
        print(f"{name:24s} {sc.description}")
    return EXIT_OK


@COMMAND
def cmd_show(args: argparse.Namespace) -> int:
    """``avsc show``: print the fully resolved scenario as TOML (what a run writes as ``scenario.toml``).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line: ``scenario`` (a built-in name or a TOML path) and ``set``
        (the ``--set KEY=VALUE`` overrides).
    """
    sc = load_scenario(args.scenario, args.set)
    sys.stdout.write(sc.to_toml())
    return EXIT_OK


@COMMAND
def cmd_controllers(args: argparse.Namespace) -> int:
    """``avsc controllers``."""
    from ..control.controllers import CONTROLLERS

    for name, info in CONTROLLERS.items():
        print(f"{name:24s} {info.summary}")
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``avsc`` with every subcommand."""
    # imported here: the subcommands' modules import this one (run_scenario_to_folder, the helpers)
    from .animate import cmd_animate
    from .compare import cmd_compare
    from .report import cmd_report
    from .stability import cmd_stability
    from .sweep import cmd_sweep

    p = argparse.ArgumentParser(
        prog="avsc",
        description="Adaptive variable-structure control of redundant robots with obstacle avoidance "
        "(Madani, Daachi & Benallegue 2013).",
    )
    from .. import __version__

    p.add_argument("--version", action="version", version=f"avsc {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    r = sub.add_parser("run", help="simulate a scenario and write a run folder", epilog=EXIT_HELP)
    add_scenario(r)
    add_out(r)
    add_set(r)
    add_duration(r)
    add_outputs(r)
    add_svg(r)
    add_quiet(r)
    r.set_defaults(func=cmd_run)

    k = sub.add_parser("soak", help="a long run with windowed metrics (windows.csv, soak.png)", epilog=EXIT_HELP)
    add_scenario(k)
    add_duration(k, default=600.0)
    k.add_argument("--window", type=float, default=20.0, help="window of windows.csv [s] (default 20)")
    add_out(k, "-soak")
    add_set(k)
    add_outputs(k)
    add_svg(k)
    add_quiet(k)
    k.set_defaults(func=cmd_soak)

    a = sub.add_parser("animate", help="write animation.gif (and .mp4) of a saved run, or a 3-D MuJoCo view")
    a.add_argument("run_dir", metavar="RUN_DIR", help="a run folder written by `avsc run`")
    a.add_argument(
        "--engine", choices=["auto", "2d", "mujoco"], default="auto",
        help="2-D figure or MuJoCo's 3-D view (EGL); auto (default): 2-D for a planar arm, 3-D for a spatial one"
    )
    a.add_argument("--out", help="with --engine mujoco: output file, .mp4 or .gif (default: in RUN_DIR)")
    a.add_argument("--fps", type=float, default=25.0, help="frames per second of simulated time (default 25)")
    a.add_argument("--no-mp4", action="store_true", help="skip animation.mp4 even if ffmpeg is available")
    a.add_argument(
        "--still", type=float, metavar="T", help="write only the frame at time T [s] as animation_frame.png"
    )
    add_quiet(a)
    a.set_defaults(func=cmd_animate)

    rp = sub.add_parser("report", help="write report.html for a run or compare folder")
    rp.add_argument("dir", metavar="DIR", help="a run folder (`avsc run`) or a compare folder (`avsc compare`)")
    add_quiet(rp)
    rp.set_defaults(func=cmd_report)
    cp = sub.add_parser(
        "compare",
        help="run several control laws on one scenario and compare them",
        description="Run every law (or those given) on one scenario, changing only controller.name. "
        "Writes one run folder per law, comparison.csv, comparison.md and overlay figures. "
        "A law that diverges is a result (its row says so), not an error.",
    )
    add_scenario(cp)
    cp.add_argument(
        "--controllers", metavar="A,B,...", help="comma-separated names from `avsc controllers` (default: all)"
    )
    add_out(cp, "-compare")
    add_set(cp, "every law")
    add_duration(cp)
    add_workers(cp)
    add_outputs(cp)
    add_svg(cp)
    add_quiet(cp)
    add_cluster_option(cp)
    cp.set_defaults(func=cmd_compare)
    w = sub.add_parser(
        "sweep",
        help="run a grid or a random sample over --set keys on all cores; one table row per run",
        description="Run many variants of a scenario on all cores and write sweep.csv / sweep.md "
        "(one row per run: swept values, status, metrics).  KEY is any --set key "
        "(section.key, obstacles.0.radius).  Grid values are TOML values separated by commas "
        "(commas inside [...] or quotes do not split).  --grid and --sample combine: every grid point "
        "is crossed with the same sampled points.",
    )
    add_scenario(w)
    add_set(w, "every run")
    add_duration(w, each="per run")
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
    add_workers(w)
    add_out(w, "-sweep")
    add_outputs(w, report=False)
    add_svg(w)
    add_quiet(w)
    add_cluster_option(w)
    w.set_defaults(func=cmd_sweep)

    from .tune import register as register_tune

    register_tune(sub)

    s = sub.add_parser("scenarios", help="list the built-in scenarios")
    s.set_defaults(func=cmd_scenarios)

    sh = sub.add_parser(
        "show",
        help="print a scenario fully resolved, as TOML (a template for your own)",
        description="Print the scenario with every default written out, exactly as a run folder's "
        "scenario.toml holds it: save it, edit it, and run it with `avsc run FILE`.",
    )
    add_scenario(sh)
    add_set(sh)
    sh.set_defaults(func=cmd_show)

    c = sub.add_parser("controllers", help="list the control laws")
    c.set_defaults(func=cmd_controllers)

    m = sub.add_parser("stability", help="map stable/diverged over the control period against a scenario key")
    add_scenario(m, "the base of every cell")
    add_out(m, "-stability")
    add_set(m, "every cell")
    m.add_argument("--periods-ms", help="comma-separated control periods [ms] (default: 0.05,0.1,0.2,0.35,0.5,0.75,1,1.5,2)")
    m.add_argument("--key", default="criterion.h_scale", help="the scenario key of the rows (default: criterion.h_scale)")
    m.add_argument("--values", help="comma-separated values of --key (default for h_scale: 0.05,0.1,0.2,auto,0.5,0.7,1)")
    add_duration(m, each="per cell")
    add_workers(m, old="--jobs")
    add_outputs(m, report=False)
    add_svg(m)
    add_quiet(m)
    add_cluster_option(m)
    m.set_defaults(func=cmd_stability)
    from .envelope import add_envelope_parser

    add_envelope_parser(sub)
    from .deploy import add_deploy_parsers

    add_deploy_parsers(sub)
    return p


def _terminate(signum, frame) -> None:
    # SIGTERM (kill, a scheduler's time limit) unwinds like Ctrl-C, so that no
    # temporary folder is left behind
    raise KeyboardInterrupt


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the ``avsc`` command.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments after ``avsc`` (None: ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0 ok, 1 a run diverged, 2 bad input (one line on stderr, nothing
        written), 3 a run collided, 4 a run saturated (a motor at its torque limit in more than 1 % of
        the periods after the settle time), 130 interrupted: :func:`exit_code` of the run's status for
        ``run``, ``soak``, ``robot`` and ``drive`` (a safe stop is 1).
    """
    from ..results.result import OutputError
    from ..studies.executors import ClusterError

    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:  # a bare `avsc`: the help, not an error
        parser.print_help()
        return EXIT_OK
    previous_term = None
    try:
        if signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:
            previous_term = signal.signal(signal.SIGTERM, _terminate)
    except ValueError:  # not the main thread
        pass
    said: set = set()

    def say(text: str) -> None:  # a scenario's notes (a default applied), each once, on stderr
        if text not in said and not getattr(args, "quiet", False):
            said.add(text)
            print(f"avsc: note: {text}", file=sys.stderr, flush=True)

    try:
        with notes_to(say):
            return args.func(args)
    except (ScenarioError, CliError, OutputError, ClusterError) as exc:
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

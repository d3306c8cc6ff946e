"""The ``avsc`` command line.

``avsc run SCENARIO [--out DIR] [--set section.key=value ...] [--no-figures] [--no-report]``
    Simulate a scenario and write a run folder (figures and ``report.html`` included;
    ``--no-report`` writes only the trajectory, metrics and resolved scenario).
``avsc animate RUN_DIR [--fps 25] [--no-mp4] [--still T] [--engine {2d,mujoco}] [--out FILE]``
    Write ``animation.gif`` (and ``animation.mp4`` where ffmpeg exists) from a saved run;
    ``--engine mujoco`` renders a 3-D view off-screen (EGL) instead, falling back to the
    2-D animation in one line where EGL is missing.
``avsc report DIR``
    Write ``report.html`` for a run folder or a compare folder, from the saved files.
``avsc compare SCENARIO [--controllers a,b,...] [--out DIR] [--set ...] [--no-report]``
    Run several control laws on one scenario; write one run folder per law,
    ``comparison.csv``, ``comparison.md``, overlay figures (Figs. 11-13) and ``report.html``.
``avsc soak SCENARIO [--duration 600] [--window 20] [--out DIR] [--set ...]``
    A long run, with the metrics of every window (``windows.csv``) and ``soak.png``.
``avsc sweep SCENARIO (--grid KEY=V1,V2,... | --sample N --range KEY=LO:HI ...) [--out DIR] [--cluster C]``
    Run a grid or a random sample of scenarios over all cores (or a Dask
    cluster, :mod:`avsc.executors`); write one table row per run (see :mod:`avsc.sweep`).
``avsc scenarios``
    List the built-in scenarios.
``avsc controllers``
    List the control laws.
``avsc stability SCENARIO [--out DIR] [--periods-ms ...] [--key KEY] [--values ...]``
    Map stability over the control period against a scenario key (default
    ``criterion.h_scale``): a CSV and a heat-map figure.

Errors in the input are reported in one line naming the field, with exit
status 2 and nothing written.  A diverged run exits with status 1, an
interrupted one with 130: the first Ctrl-C during the simulation keeps the
samples so far in a run folder marked ``"status": "interrupted"``; a Ctrl-C
(or SIGTERM) at any other moment leaves no folder.  A sweep exits with 0 once its table is written,
whatever the runs' status (the table says which diverged); stopped by Ctrl-C, it keeps the rows
finished so far and exits with 130.  ``sweep``, ``compare`` and ``stability`` take
``--cluster ADDRESS`` (a Dask scheduler) or ``--cluster local:N``.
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


def _progress(quiet: bool, label: str, unit: str = "{task.fields[t]:.2f}/{task.total:.2f} s sim"):
    """A rich progress bar on stderr (a no-op when quiet or not a terminal)."""
    from contextlib import nullcontext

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


def run_scenario_to_folder(
    sc,
    out: Path,
    *,
    figures: bool = True,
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
        Write the per-run figures (:data:`avsc.plots.RUN_FIGURES`).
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
        A finished run of ``sc`` with all its logged rows (``simulate_many(..., keep=True)``):
        its folder is written from it instead of simulating again.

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

            if result is None:
                res = simulate(sc, progress=progress, on_chunk=on_chunk, keep=False)
            else:
                res = result
                if len(res.data):
                    on_chunk(res.data)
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
        if report:
            from .report import write_report

            write_report(writer.path, render_missing=False)
        writer.commit()
    return res, met


def _fmt_mm(v: float) -> str:
    return "n/a" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v * 1e3:.3g} mm"


def cmd_run(args: argparse.Namespace) -> int:
    sc = load_scenario(args.scenario, args.set)
    out = Path(args.out) if args.out else Path("runs") / sc.name
    # --no-report skips the visual outputs (the report and the figures it shows): they can be
    # drawn later from the saved folder with `avsc report DIR`
    res, met = run_scenario_to_folder(
        sc, out, figures=not (args.no_figures or args.no_report), report=not args.no_report, quiet=args.quiet
    )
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
    return _exit_status(res, out)


def _exit_status(res, out: Path) -> int:
    """Exit status of a finished run, saying on stderr why it stopped early."""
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
    res, met = run_scenario_to_folder(
        sc, out, figures=not args.no_figures, report=not args.no_report, quiet=args.quiet, window=args.window
    )
    if not args.quiet:
        print(
            f"{sc.name} soak: {met['status']} at t = {met['t_end']:g} s  rms error (2nd half) "
            f"{_fmt_mm(met['rms_error_second_half_m'])}  chattering {met['torque_variation_per_s']:.4g} N m/s  "
            f"largest kappa_hat {max(met['max_kappa_hat']):.4g}  ({res.wall_time:.1f} s wall)"
        )
        print(f"wrote {out}/ (windows.csv: one row per {args.window:g} s)")
    return _exit_status(res, out)


def _run_dir(path: str) -> Path:
    folder = Path(path)
    if not folder.is_dir():
        raise CliError(f"RUN_DIR {path}: no such folder")
    if not ((folder / "trajectory.csv").is_file() and (folder / "scenario.toml").is_file()):
        raise CliError(f"RUN_DIR {path}: not a run folder (needs trajectory.csv and scenario.toml)")
    return folder


def _animate_2d(args: argparse.Namespace) -> int:
    """The 2-D animation (``--engine 2d``, and the fallback of the 3-D view)."""
    from .result import load_run

    folder = _run_dir(args.run_dir)
    if not 1 <= args.fps <= 100:
        raise CliError(f"--fps: must be within [1, 100] frames per second; got {args.fps:g}")
    res = load_run(folder)
    if len(res.t) < 2:
        raise CliError(f"RUN_DIR {args.run_dir}: the run has fewer than 2 logged samples")
    if args.still is not None:
        from .animate import save_still

        if not res.t[0] <= args.still <= res.t[-1]:
            raise CliError(f"--still: t must be within [{res.t[0]:g}, {res.t[-1]:g}] s; got {args.still:g}")
        path = save_still(res, args.still, folder / "animation_frame.png")
        if not args.quiet:
            print(f"wrote {path}")
        return EXIT_OK
    from .animate import ffmpeg_available, frame_times, write_animation

    mp4 = False if args.no_mp4 else ffmpeg_available()
    total = len(frame_times(res, args.fps))
    with _progress(args.quiet, "animate", "{task.completed:.0f}/{task.total:.0f} frames") as bar:
        task = bar.add_task("frames", total=total) if bar else None

        def progress(done: int, n: int) -> None:
            if bar is not None:
                bar.update(task, completed=done)

        paths = write_animation(res, folder, fps=args.fps, mp4=mp4, progress=progress)
    if (folder / "report.html").is_file():
        from .report import write_report

        paths.append(write_report(folder, render_missing=False))
    if not args.quiet:
        for p in paths:
            print(f"wrote {p} ({p.stat().st_size / 1e6:.2f} MB)")
        if not mp4 and not args.no_mp4:
            print("no ffmpeg: animation.mp4 skipped (pip install 'avsc[video]')")
    return EXIT_OK


def cmd_report(args: argparse.Namespace) -> int:
    from .report import write_report

    folder = Path(args.dir)
    if not folder.is_dir():
        raise CliError(f"DIR {args.dir}: no such folder")
    path = write_report(folder)
    if not args.quiet:
        print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB)")
    return EXIT_OK


def cmd_compare(args: argparse.Namespace) -> int:
    from .compare import check_controller_names, comparison_csv, comparison_markdown, comparison_rows, controller_variants
    from .controllers import CONTROLLERS
    from .result import atomic_folder, check_replaceable

    names = check_controller_names(args.controllers.split(",")) if args.controllers else list(CONTROLLERS)
    sc = load_scenario(args.scenario, args.set)
    variants = controller_variants(sc, names)
    out = Path(args.out) if args.out else Path("runs") / f"{sc.name}-compare"
    check_replaceable(out)  # before any simulation
    command = "avsc compare " + " ".join(
        [args.scenario]
        + ([f"--controllers {args.controllers}"] if args.controllers else [])
        + [f"--set {x}" for x in args.set]
    )
    from .batch import default_workers, simulate_many

    with _executor(args.cluster) as ex, atomic_folder(out) as tmp:
        labels = [f"[{i + 1}/{len(variants)}] {var.controller.name}" for i, var in enumerate(variants)]

        def finished(i: int, o) -> None:  # one line per law as it finishes
            if o.status == "interrupted":
                raise KeyboardInterrupt
            if not args.quiet:
                met = o.metrics
                extra = f" ({o.message})" if o.status != "ok" else ""
                print(
                    f"{labels[i]:24s} {met['status']:9s} rms error (2nd half) {_fmt_mm(met['rms_error_second_half_m'])}"
                    f"  min clearance {_fmt_mm(met['min_clearance_m'])}"
                    f"  collision {'yes' if met['collision'] else 'no'}  ({o.wall_time:.2f} s wall){extra}",
                    flush=True,
                )

        # the laws run as one batch (the pool or --cluster); their run folders are written here
        outcomes = simulate_many(variants, keep=True, workers=min(default_workers(), len(variants)),
                                 on_outcome=finished, executor=ex)
        metrics: dict[str, dict] = {}
        runs = []
        for var, o in zip(variants, outcomes):
            name = var.controller.name
            if o.result is None:  # the run raised: a row, no run folder
                metrics[name] = o.metrics
                continue
            res, metrics[name] = run_scenario_to_folder(
                var, tmp / name, figures=not args.no_figures, report=not args.no_report, quiet=True, result=o.result
            )
            runs.append((name, res))
        rows = comparison_rows(metrics)
        (tmp / "comparison.csv").write_text(comparison_csv(rows), encoding="utf-8")
        (tmp / "comparison.md").write_text(comparison_markdown(rows, sc, command), encoding="utf-8")
        if not args.no_figures:
            from .plots_compare import save_compare_figures

            save_compare_figures(runs, tmp)
        if not args.no_report:
            from .report import write_report

            write_report(tmp, render_missing=False)
    if not args.quiet:
        print(f"wrote {out}/")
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
    import resource
    import time

    from .batch import default_workers, simulate_many
    from .result import atomic_folder, check_replaceable
    from .sweep import SweepError, TableWriter, build_points, check_points, to_markdown

    if args.workers is not None and args.workers < 1:
        raise CliError(f"--workers: must be >= 1; got {args.workers}")
    base = load_scenario(args.scenario, args.set)
    try:
        keys, points = build_points(args.grid, args.range, args.sample, args.seed, base.model_dump())
    except SweepError as exc:
        raise CliError(str(exc)) from None
    scenarios = check_points(args.scenario, args.set, points)
    out = Path(args.out) if args.out else Path("runs") / f"sweep-{base.name}"
    check_replaceable(out)  # before any cluster starts or run begins
    workers = min(args.workers or default_workers(), len(scenarios))
    interrupted = False
    with _executor(args.cluster) as ex, atomic_folder(out) as tmp:
        if ex is not None:
            workers = len(ex.nthreads())
        table = TableWriter(tmp / "sweep.csv", keys, points)
        t0 = time.perf_counter()
        try:
            with _batch_progress(args.quiet, len(scenarios)) as bar:
                task = bar.add_task("runs", total=len(scenarios)) if bar else None

                def on_outcome(i: int, o) -> None:
                    if o.status == "interrupted":  # Ctrl-C during an in-process run
                        raise KeyboardInterrupt
                    table.add(i, o)

                def progress(done: int, total: int) -> None:
                    if bar is not None:
                        bar.update(task, completed=done, refresh=True)

                simulate_many(scenarios, workers=workers, progress=progress, on_outcome=on_outcome, executor=ex)
        except KeyboardInterrupt:  # keep the rows finished so far
            interrupted = True
        wall = time.perf_counter() - t0
        table.close()
        rows = table.rows
        spec = {
            "scenario": args.scenario,
            "set": list(args.set),
            "grid": list(args.grid),
            "range": list(args.range),
            "sample": args.sample,
            "seed": args.seed,
            "runs": len(scenarios),
            "runs_done": len(rows),
            "interrupted": interrupted,
            "executor": args.cluster or "pool",
            "workers": workers,
            "wall_time_s": wall,
            "client_peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        }
        (tmp / "sweep.md").write_text(to_markdown(table.header, rows), encoding="utf-8")
        (tmp / "sweep.json").write_text(json.dumps(spec, indent=2) + "\n", encoding="utf-8")
        (tmp / "scenario.toml").write_text(base.to_toml(), encoding="utf-8")
    if interrupted:
        raise KeyboardInterrupt(f"the {len(rows)} of {len(scenarios)} runs finished are kept in {out}/")
    if not args.quiet:
        status = table.header.index("status")
        bad = sum(r[status] != "ok" for r in rows)
        where = f"on {workers} workers" + (f" of {args.cluster}" if args.cluster else "")
        print(f"{len(rows)} runs ({len(rows) - bad} ok, {bad} not) in {wall:.2f} s {where}")
        print(f"wrote {out}/")
    return EXIT_OK


def _executor(spec: Optional[str]):
    """The executor of ``--cluster`` (:func:`avsc.executors.open_executor`); ``None`` is the process pool."""
    from .executors import open_executor

    return open_executor(spec)


def _add_cluster_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--cluster",
        metavar="ADDRESS|local:N",
        help="run on a Dask cluster: a scheduler address (tcp://host:8786) or local:N, N single-threaded "
        "worker processes started here (needs avsc[cluster])",
    )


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
    from .result import check_replaceable

    check_replaceable(out)  # before the map is computed
    from .batch import default_workers

    jobs = args.jobs or default_workers()

    def describe(i: int) -> str:
        return f"T = {cells[i].period * 1e3:g} ms, {args.key} = {cells[i].requested}"

    with _executor(args.cluster) as ex, _cell_progress(args.quiet, len(cells), describe) as prog:
        metrics = st.simulate_cells([c.scenario for c in cells], jobs=jobs, progress=prog, executor=ex)
    rows = st.stability_rows(cells, metrics, args.key)

    def write(folder: Path) -> None:
        (folder / "scenario.toml").write_text(base.to_toml(), encoding="utf-8")
        st.write_csv(folder / "stability.csv", rows)
        if not args.no_figures:
            _save_stability_figure(st.grid_arrays(rows), folder, args.key)

    from .result import atomic_folder

    with atomic_folder(out) as folder:
        write(folder)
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


def cmd_animate(args: argparse.Namespace) -> int:
    if args.engine == "mujoco":
        from .animate_mujoco import RenderUnavailable, render_mujoco_animation

        run_dir = _run_dir(args.run_dir)
        out = Path(args.out) if args.out else None
        try:
            with _frames_progress(args.quiet) as progress:
                path = render_mujoco_animation(run_dir, out, fps=args.fps, progress=progress)
        except RenderUnavailable as exc:
            print(f"avsc: no 3-D view: {exc}; falling back to the 2-D animation", file=sys.stderr)
            return _animate_2d(args)
        except ValueError as exc:
            raise CliError(str(exc)) from None
        if not args.quiet:
            print(f"wrote {path}")
        return EXIT_OK
    return _animate_2d(args)


def _frames_progress(quiet: bool):
    """A context giving ``progress(done, total)`` for rendered frames (a no-op when quiet or not a terminal)."""
    from contextlib import contextmanager

    @contextmanager
    def bar():
        if quiet or not sys.stderr.isatty():
            yield None
            return
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

        with Progress(
            TextColumn("[bold]frames[/bold]"), BarColumn(), MofNCompleteColumn(), transient=True, console=Console(stderr=True)
        ) as prog:
            task = prog.add_task("frames", total=None)
            yield lambda done, total: prog.update(task, completed=done, total=total)

    return bar()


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
    r.add_argument("--no-figures", action="store_true", help="skip the figures (PNG and SVG); the report shows none")
    r.add_argument(
        "--no-report",
        action="store_true",
        help="skip report.html and the figures (draw both later with `avsc report DIR`)",
    )
    r.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")
    r.set_defaults(func=cmd_run)

    k = sub.add_parser("soak", help="a long run with windowed metrics (windows.csv, soak.png)")
    k.add_argument("scenario", help="built-in name or path to a TOML file")
    k.add_argument("--duration", type=float, default=600.0, help="simulated time [s] (default 600)")
    k.add_argument("--window", type=float, default=20.0, help="window of windows.csv [s] (default 20)")
    k.add_argument("--out", help="run folder to write (default: runs/NAME-soak)")
    k.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE", help="override a key")
    k.add_argument("--no-figures", action="store_true", help="skip the figures")
    k.add_argument("--no-report", action="store_true", help="skip the HTML report")
    k.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")
    k.set_defaults(func=cmd_soak)

    a = sub.add_parser("animate", help="write animation.gif (and .mp4) of a saved run, or a 3-D MuJoCo view")
    a.add_argument("run_dir", metavar="RUN_DIR", help="a run folder written by `avsc run`")
    a.add_argument(
        "--engine", choices=["2d", "mujoco"], default="2d", help="2-D figure (default) or MuJoCo's 3-D view (EGL)"
    )
    a.add_argument("--out", help="with --engine mujoco: output file, .mp4 or .gif (default: in RUN_DIR)")
    a.add_argument("--fps", type=float, default=25.0, help="frames per second of simulated time (default 25)")
    a.add_argument("--no-mp4", action="store_true", help="skip animation.mp4 even if ffmpeg is available")
    a.add_argument(
        "--still", type=float, metavar="T", help="write only the frame at time T [s] as animation_frame.png"
    )
    a.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")
    a.set_defaults(func=cmd_animate)

    rp = sub.add_parser("report", help="write report.html for a run or compare folder")
    rp.add_argument("dir", metavar="DIR", help="a run folder (`avsc run`) or a compare folder (`avsc compare`)")
    rp.add_argument("-q", "--quiet", action="store_true", help="no summary")
    rp.set_defaults(func=cmd_report)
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
    cp.add_argument("--no-report", action="store_true", help="skip the HTML reports")
    _add_cluster_option(cp)
    cp.add_argument("-q", "--quiet", action="store_true", help="no progress or summary")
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
    _add_cluster_option(w)
    w.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")
    w.set_defaults(func=cmd_sweep)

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
    _add_cluster_option(m)
    m.add_argument("-q", "--quiet", action="store_true", help="no progress or summary")
    m.set_defaults(func=cmd_stability)
    return p


def _terminate(signum, frame) -> None:
    # SIGTERM (kill, a scheduler's time limit) unwinds like Ctrl-C, so that no
    # temporary folder is left behind
    raise KeyboardInterrupt


def main(argv: Optional[Sequence[str]] = None) -> int:
    from .executors import ClusterError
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

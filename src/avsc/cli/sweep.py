"""``avsc sweep``: a grid or a random sample of scenarios over all cores, one table row per run."""
from __future__ import annotations

import argparse
from pathlib import Path

from ..results.outcomes import STATUSES
from ..scenario import load_scenario
from .folders import announce_folder, output_folder
from .exits import EXIT_OK, CliError
from .main import compile_notice
from .options import executor_for
from .options import check_workers, overrides
from .._glossary import COMMAND


def _batch_progress(quiet: bool, total: int):
    """A progress bar over runs (:func:`avsc.cli.progress.progress_bar`); ``total`` is set by the caller."""
    from .progress import progress_bar

    return progress_bar(quiet, "sweep", "runs", count=True)


@COMMAND
def cmd_sweep(args: argparse.Namespace) -> int:
    """``avsc sweep``."""
    import json
    import resource
    import time

    from ..results.result import atomic_folder, check_replaceable
    from ..studies.batch import default_workers, simulate_many
    from ..studies.sweep import SweepError, TableWriter, build_points, check_points, to_markdown

    check_workers(args.workers)
    fixed = overrides(args)
    base = load_scenario(args.scenario, fixed)
    try:
        keys, points = build_points(args.grid, args.range, args.sample, args.seed, base.model_dump())
    except SweepError as exc:
        raise CliError(str(exc)) from None
    scenarios = check_points(args.scenario, fixed, points)
    out = output_folder(args.out, args.scenario, "-sweep", name=base.name, quiet=True)  # said once the cluster answers
    check_replaceable(out)  # before any cluster starts or run begins
    workers = min(args.workers or default_workers(), len(scenarios))
    interrupted = False
    with executor_for(args.cluster) as ex, atomic_folder(out) as tmp:
        announce_folder(args.out, out, args.scenario, "-sweep", name=base.name, quiet=args.quiet)
        if ex is not None:
            workers = len(ex.nthreads())
        else:
            compile_notice(scenarios[0], args.quiet)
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
            "duration_s": args.duration,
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
        if not args.no_figures and rows and not interrupted:
            _save_robustness_figure(tmp, args.svg)
    if interrupted:
        raise KeyboardInterrupt(f"the {len(rows)} of {len(scenarios)} runs finished are kept in {out}/")
    if not args.quiet:
        from collections import Counter

        counts = Counter(r[table.header.index("status")] for r in rows)
        tally = ", ".join(f"{counts[st]} {st}" for st in STATUSES if counts[st]) or "none"
        where = f"on {workers} workers" + (f" of {args.cluster}" if args.cluster else "")
        print(f"{len(rows)} runs ({tally}) in {wall:.2f} s {where}")
        print(f"wrote {out}/")
    return EXIT_OK


def _save_robustness_figure(folder: Path, svg: bool) -> None:
    """``robustness.png`` (and ``.svg`` with ``svg``): the table against the paper's bar (:mod:`avsc.views.sweep_plot`)."""
    import matplotlib.pyplot as plt

    from ..views.plots import STYLE, figure_formats, save_figure
    from ..views.sweep_plot import meets_bar, read_table, robustness_figure

    table = read_table(folder / "sweep.csv")
    ok = meets_bar(table)
    with plt.rc_context(STYLE):
        fig = robustness_figure(table, title=f"{ok.sum()} of {ok.size} runs ({100 * ok.mean():.1f} %) meet the bar")
        save_figure(fig, folder, "robustness", figure_formats(svg))

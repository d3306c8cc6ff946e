"""``avsc compare``: several control laws on one scenario, one folder per law and their comparison."""
from __future__ import annotations

import argparse
from pathlib import Path

from ..scenario import load_scenario
from .folders import announce_folder, output_folder
from .exits import EXIT_OK
from .main import _fmt_mm, compile_notice, run_scenario_to_folder
from .options import executor_for
from .options import check_workers, overrides
from .._glossary import COMMAND


@COMMAND
def cmd_compare(args: argparse.Namespace) -> int:
    """``avsc compare``."""
    from ..studies.compare import check_controller_names, comparison_csv, comparison_markdown, comparison_rows, controller_variants
    from ..control.controllers import CONTROLLERS
    from ..results.result import atomic_folder, check_replaceable

    names = check_controller_names(args.controllers.split(",")) if args.controllers else list(CONTROLLERS)
    check_workers(args.workers)
    fixed = overrides(args)
    sc = load_scenario(args.scenario, fixed)
    if sc.robot.spatial and not args.controllers:  # the laws the spatial loop runs so far
        from ..scenario.spatial import spatial_laws

        names = [nm for nm in names if nm in spatial_laws(sc.robot.task)]
    variants = controller_variants(sc, names)
    out = output_folder(args.out, args.scenario, "-compare", name=sc.name, quiet=True)  # said once the cluster answers
    check_replaceable(out)  # before any simulation
    command = "avsc compare " + " ".join(
        [args.scenario]
        + ([f"--controllers {args.controllers}"] if args.controllers else [])
        + ([f"--duration {args.duration:g}"] if args.duration is not None else [])
        + [f"--set {x}" for x in args.set]
    )
    from ..studies.batch import default_workers, simulate_many

    with executor_for(args.cluster) as ex, atomic_folder(out) as tmp:
        announce_folder(args.out, out, args.scenario, "-compare", name=sc.name, quiet=args.quiet)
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

        compile_notice(variants[0], args.quiet)
        # the laws run as one batch (the pool or --cluster); their run folders are written here
        outcomes = simulate_many(variants, keep=True, workers=min(args.workers or default_workers(), len(variants)),
                                 on_outcome=finished, executor=ex)
        metrics: dict[str, dict] = {}
        runs = []
        for var, o in zip(variants, outcomes):
            name = var.controller.name
            if o.result is None:  # the run raised: a row, no run folder
                metrics[name] = o.metrics
                continue
            res, metrics[name] = run_scenario_to_folder(
                var, tmp / name, figures=not args.no_figures, svg=args.svg, report=not args.no_report, quiet=True,
                result=o.result
            )
            runs.append((name, res))
        rows = comparison_rows(metrics)
        (tmp / "comparison.csv").write_text(comparison_csv(rows), encoding="utf-8")
        (tmp / "comparison.md").write_text(comparison_markdown(rows, sc, command), encoding="utf-8")
        if not args.no_figures:
            from ..views.plots_compare import save_compare_figures

            save_compare_figures(runs, tmp, svg=args.svg)
        if not args.no_report:
            from ..views.report import write_report

            write_report(tmp, render_missing=False, title=out.name)
    if not args.quiet:
        print(f"wrote {out}/")
    return EXIT_OK

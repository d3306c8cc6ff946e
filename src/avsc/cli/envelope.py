"""``avsc envelope SCENE``: the outcome map of moving obstacles (:mod:`avsc.studies.envelope`).

Every cell is also run with a baseline law (``--baseline``, default ``qp-damper``), drawn beside
the scene's law; the counts of both are printed.  Writes ``envelope.csv``,
``envelope_map.png`` (and ``.svg`` with ``--svg``), ``envelope.md`` (a report section) and the base
``scenario.toml`` into one folder (default
``runs/NAME-envelope``, numbered if taken, as :mod:`avsc.cli.folders` says), atomically.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from .._glossary import CLI
from .._glossary import COMMAND


def _numbers(text: str, what: str) -> tuple:
    out = []
    for x in (t.strip() for t in text.split(",")):
        try:
            v = float(x)
        except ValueError:
            raise ValueError(f"{what}: {x!r} is not a number") from None
        if not math.isfinite(v):
            raise ValueError(f"{what}: {x!r} is not finite")
        out.append(v)
    return tuple(out)


@COMMAND
def cmd_envelope(args: argparse.Namespace) -> int:
    """Run the map and write its folder; returns the exit status."""
    from .folders import announce_folder, output_folder
    from .exits import EXIT_OK, CliError
    from .options import executor_for
    from .options import check_duration, check_workers
    from ..studies.envelope import EnvelopeSpec, report_section, run_envelope, write_csv
    from ..results.result import atomic_folder, check_replaceable
    from ..scenario import load_scenario

    try:
        kw = {}
        if args.speeds:
            kw["speeds"] = _numbers(args.speeds, "--speeds")
        if args.offsets:
            kw["offsets"] = _numbers(args.offsets, "--offsets")
        if args.links:
            kw["links"] = tuple(int(v) for v in _numbers(args.links, "--links"))
        check_duration(args.duration)
        for key in ("depth", "amplitude", "duration", "radius"):
            if getattr(args, key) is not None:
                kw[key] = getattr(args, key)
        if args.lost_mm is not None:
            kw["lost_m"] = args.lost_mm * 1e-3
        kw["baseline"] = "" if args.baseline == "none" else args.baseline
        spec = EnvelopeSpec(**kw)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    check_workers(args.workers)
    base = load_scenario(args.scenario, args.set)
    if spec.baseline:
        from ..control.controllers import CONTROLLERS

        if spec.baseline not in CONTROLLERS:
            raise CliError(f"--baseline: must be one of {', '.join(sorted(CONTROLLERS))} or none; got {spec.baseline!r}")
    if base.robot.spatial:
        from ..studies.envelope_spatial import approach_point

        try:
            for o in spec.offsets:
                approach_point(base, o)
        except ValueError as exc:
            raise CliError(str(exc)) from None
    out = output_folder(args.out, args.scenario, "-envelope", name=base.name, quiet=True)  # said once the cluster answers
    check_replaceable(out)
    n = len(spec.speeds) * len(spec.offsets)
    spatial = base.robot.spatial

    def progress(done: int, total: int) -> None:
        if not args.quiet:
            print(f"[{done}/{total}] runs", file=sys.stderr, flush=True)

    with executor_for(args.cluster) as ex:
        announce_folder(args.out, out, args.scenario, "-envelope", name=base.name, quiet=args.quiet)
        rows = run_envelope(args.scenario, args.set, spec, workers=args.workers, progress=progress, executor=ex)
    period = base.simulation.control_period
    with atomic_folder(out) as folder:
        (folder / "scenario.toml").write_text(base.to_toml(), encoding="utf-8")
        write_csv(folder / "envelope.csv", rows)
        (folder / "envelope.md").write_text(report_section(base.name, spec, rows, period, spatial), encoding="utf-8")
        if not args.no_figures:
            from ..views.envelope_plot import save_envelope_figure

            xlabel = ("approach point [fraction of the arm's length]" if spatial else
                      "approach offset [m]\n(the obstacle crosses (offset, 0))")
            save_envelope_figure(rows, folder, f"{base.name}, T = {period * 1e3:g} ms: outcome (min clearance [mm])",
                                 law=base.controller.name, baseline=spec.baseline, xlabel=xlabel, svg=args.svg)
    if not args.quiet:
        from ..studies.envelope import outcome_counts

        for who, key in [(base.controller.name, "outcome")] + ([(spec.baseline, "baseline_outcome")] if spec.baseline else []):
            counts = outcome_counts(rows, key)
            print(f"{who}: " + ", ".join(f"{k} {v}" for k, v in counts.items()) + f" of {n} cells")
        print(f"wrote {out}/")
    return EXIT_OK


@CLI
def add_envelope_parser(sub) -> None:
    """Register ``avsc envelope`` on the CLI's subparsers."""
    e = sub.add_parser("envelope", help="map obstacle speed against approach offset: avoided / collided / lost tracking / diverged")
    from .options import add_cluster_option
    from .options import add_duration, add_out, add_outputs, add_quiet, add_scenario, add_set, add_svg, add_workers

    add_scenario(e, "its obstacles are replaced")
    e.add_argument("--speeds", help="comma-separated peak obstacle speeds [m/s] (default 0.1,0.2,0.5,1,2,5)")
    e.add_argument("--offsets", help="comma-separated approach abscissae [m] (spatial arms: fractions of the arm's "
                   "length from the base) (default 0.2,0.3,...,0.9)")
    e.add_argument("--links", help="comma-separated constrained links (default 1,2; spatial arms: every link)")
    e.add_argument("--depth", type=float, help="how far below links 1-2 of the working posture the obstacle reaches [m] (default 0.1)")
    e.add_argument("--amplitude", type=float, help="bounce amplitude [m] (default 0.2)")
    e.add_argument("--radius", type=float, help="obstacle radius [m] (default 0.05)")
    add_duration(e, default=12.0, each="per cell")  # EnvelopeSpec.duration
    e.add_argument("--baseline", default="qp-damper",
                   help="a law run on every cell beside the scene's, drawn beside it (default qp-damper; none: skip)")
    e.add_argument("--lost-mm", type=float, help="lost tracking: max |x - x_m| after 3 s above this [mm] (default 20)")
    add_out(e, "-envelope")
    add_set(e, "every cell")
    add_workers(e, old="--jobs")
    add_outputs(e, report=False)
    add_svg(e)
    add_quiet(e)
    add_cluster_option(e)
    e.set_defaults(func=cmd_envelope)

"""``avsc tune SCENARIO``: the command line of :mod:`avsc.studies.tune` (registered by :mod:`avsc.cli.main`).

Every input is checked before anything runs (one line naming the key, exit
status 2).  The study's journal is ``runs/NAME-tune.journal`` (``OUT.journal`` beside
``--out OUT``) unless ``--journal`` says otherwise: running the same command again
resumes the study, and several processes given the same ``--journal`` and ``--study``
share it.  As every command's, the folder of a re-run without ``--out`` is a new
numbered one (``runs/NAME-tune-2``, with every trial of the resumed study): the
earlier folder and its figures are kept.  Ctrl-C keeps every finished trial in the
journal (exit status 130) and writes no folder; the folder is written once, at the end.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from ..studies.tune_space import DEFAULT_PERTURB, DEFAULT_SPACE, Weights
from .folders import announce_folder, base_folder, output_folder, shown
from .options import (add_duration, add_out, add_outputs, add_quiet, add_scenario, add_set, add_workers,
                      check_workers, overrides)
from .._glossary import CLI


def _space_help() -> str:
    return ", ".join(f"{k.split('.', 1)[1]} {lo:g}:{hi:g}{':log' if log else ''}" for k, (lo, hi, log) in DEFAULT_SPACE.items())


@CLI
def register(sub) -> None:
    """Add the ``tune`` subcommand to the ``avsc`` subparsers ``sub``."""
    t = sub.add_parser(
        "tune",
        help="find the law's gains for a scenario (Optuna: CMA-ES or TPE), on all cores",
        description="Search the gains of the control law for a scenario.  Score: RMS error over the second "
        "half + a weight on chattering and on peak torque; collisions, divergence and torque-limit hits are "
        f"penalised.  Default space (controller.*): {_space_help()}.",
    )
    add_scenario(t)
    t.add_argument("--trials", type=int, default=200, help="finished trials the study should hold (default 200)")
    t.add_argument("--seed", type=int, default=0, help="seed of the sampler (default 0)")
    t.add_argument("--sampler", choices=["cmaes", "tpe"], default="cmaes", help="CMA-ES (default) or TPE")
    add_workers(t)
    t.add_argument("--batch", type=int, metavar="N", help="candidates run together (default: --workers)")
    t.add_argument("--timeout", type=float, metavar="S", help="start no new batch after S seconds")
    t.add_argument("--range", action="append", default=[], metavar="KEY=LO:HI[:log]",
                   help="search KEY (controller.* or criterion.*) in [LO, HI], replacing its default range "
                   "(the keys: `avsc show SCENARIO`, or the docs page 'Scenario reference')")
    add_set(t, "every run, fixed (not searched)")
    add_duration(t, each="per run")
    t.add_argument("--robust", type=int, default=0, metavar="K", help="score every candidate on K perturbed plants")
    t.add_argument("--robust-seed", type=int, default=0, help="seed of the perturbed plants (default 0)")
    t.add_argument("--robust-score", choices=["worst", "mean-std"], default="worst",
                   help="worst plant (default), or mean + C x std")
    t.add_argument("--robust-c", type=float, default=1.0, metavar="C", help="C of mean-std (default 1)")
    t.add_argument("--perturb", action="append", default=[], metavar="NAME=LO:HI",
                   help="range of a plant perturbation; defaults: "
                   + ", ".join(f"{k} {lo:g}:{hi:g}" for k, (lo, hi) in DEFAULT_PERTURB.items()))
    t.add_argument("--chatter-weight", type=float, default=Weights.chatter,
                   help=f"score weight on torque_variation_per_s [m s/(N m)] (default {Weights.chatter:g})")
    t.add_argument("--peak-weight", type=float, default=Weights.peak,
                   help=f"score weight on peak_torque [m/(N m)] (default {Weights.peak:g})")
    add_out(t, "-tune", note="numbered -2, -3, ... if taken; a re-run resumes the study from its journal and "
            "writes every trial into the next numbered folder")
    t.add_argument("--study", help="study name in the journal (default: tune-NAME)")
    t.add_argument("--journal", help="Optuna journal file (default: runs/NAME-tune.journal, or OUT.journal "
                   "beside --out OUT)")
    add_outputs(t)
    add_quiet(t)
    from .options import add_cluster_option

    add_cluster_option(t)
    t.set_defaults(func=cmd_tune)


def _bar(quiet: bool):
    """A progress bar over trials (:func:`avsc.cli.progress.progress_bar`)."""
    from .progress import progress_bar

    return progress_bar(quiet, "tune", "{task.completed:.0f}/{task.total:.0f} trials", "best {task.fields[best]}")


def _mm(v) -> str:
    return "n/a" if v is None or v != v else f"{v * 1e3:.4g} mm"


def cmd_tune(args: argparse.Namespace) -> int:
    """``avsc tune``: search the law's gains and write the tuning folder.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (``avsc tune --help`` lists the options).

    Returns
    -------
    int
        The exit status.

    Raises
    ------
    CliError
        One line naming the option, for a malformed request (a bad range, perturbation or
        weight, a study made for another problem).
    """
    from .exits import EXIT_OK, CliError
    from ..results.result import check_replaceable
    from ..scenario import load_scenario
    from ..studies.tune_space import Robust, TuneError, parse_perturb

    try:
        from ..studies.tune import _optuna

        _optuna()
        for name, v in (("--chatter-weight", args.chatter_weight), ("--peak-weight", args.peak_weight)):
            if not 0.0 <= v < float("inf"):
                raise TuneError(f"{name}: must be >= 0 and finite; got {v}")
        if args.robust_c < 0.0:
            raise TuneError(f"--robust-c: must be >= 0; got {args.robust_c}")
        ranges = parse_perturb(args.perturb)
        check_workers(args.workers)
        args.set = overrides(args)  # --duration is one more fixed override, kept in tuned.toml
        base = load_scenario(args.scenario, args.set)
        # numbered like the other commands' folders (said once the cluster answers), with one
        # journal for them all: the same command resumes its study into a new folder
        out = output_folder(args.out, args.scenario, "-tune", name=base.name, quiet=True)
        check_replaceable(out)
        named = shown(args.out) if args.out else base_folder(args.scenario, "-tune", base.name)
        journal = shown(args.journal) if args.journal else named.with_name(named.name + ".journal")
        robust = Robust(k=args.robust, seed=args.robust_seed, mode=args.robust_score, c=args.robust_c, ranges=ranges)
        weights = Weights(chatter=args.chatter_weight, peak=args.peak_weight)
        return _run(args, base, out, journal, robust, weights, EXIT_OK)
    except TuneError as exc:
        raise CliError(str(exc)) from None


def _run(args, base, out, journal, robust, weights, exit_ok) -> int:
    from ..studies.tune import tune
    from ..studies.tune_output import write_tune_folder
    from .options import executor_for

    # the study and its journal stay here; with --cluster the trials' runs go to the workers
    with executor_for(args.cluster) as ex:
        announce_folder(args.out, out, args.scenario, "-tune", name=base.name, quiet=args.quiet)
        with _bar(args.quiet) as bar:
            task = bar.add_task("tune", total=args.trials, best="-") if bar else None

            def progress(done: float, total: int, best: float) -> None:
                if bar is not None:
                    bar.update(task, completed=min(done, total), best=_mm(best), refresh=True)

            result = tune(args.scenario, trials=args.trials, space=args.range, fixed=args.set, robust=robust,
                          weights=weights, sampler=args.sampler, seed=args.seed, workers=args.workers,
                          batch=args.batch, timeout=args.timeout, journal=journal, study=args.study, progress=progress,
                          executor=ex)
            request = {k: v for k, v in vars(args).items() if k != "func"}
            info = write_tune_folder(out, result, extends=args.scenario, fixed=args.set, figures=not args.no_figures,
                                     report=not args.no_report, workers=args.workers, request=request, executor=ex)
    if not args.quiet:
        d, t = info["default_nominal"], info["tuned_nominal"]
        print(f"{result.study_name}: {len(result.rows)} trials ({result.new_trials} new, {result.wall_time:.1f} s wall); "
              f"best trial {result.best_trial}, score {_mm(result.best_value)}")
        print(f"  default gains: rms error (2nd half) {_mm(d['rms_error_second_half_m'])}, "
              f"collision {'yes' if d['collision'] else 'no'}")
        print(f"  tuned gains:   rms error (2nd half) {_mm(t['rms_error_second_half_m'])}, "
              f"collision {'yes' if t['collision'] else 'no'}")
        if info["best_failure"]:
            print(f"  no trial passed: the best one failed ({info['best_failure']}); widen the space with --range")
        if "plants_worst" in info:
            pw = info["plants_worst"]
            print(f"  worst of {robust.k} plants: default {_mm(pw['default_rms_2nd_half_m'])} "
                  f"(score {_mm(pw['default_score_m'])}), tuned {_mm(pw['tuned_rms_2nd_half_m'])} "
                  f"(score {_mm(pw['tuned_score_m'])})")
        cpu = info["cpu"]
        print(f"  cpu: {cpu['cores']} cores, load average {', '.join(f'{x:.1f}' for x in cpu['load_average_1_5_15min'])}")
        print(f"wrote {out}/ (journal {journal})")
    return exit_ok

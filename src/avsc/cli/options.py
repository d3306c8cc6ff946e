"""The options several ``avsc`` subcommands share: one spelling, one help text each.

Every subcommand that takes one of these options adds it through the function here, so
that ``--out``, ``--set``, ``--duration``, ``--workers``, ``--no-figures``, ``--svg``,
``--no-report`` and ``-q`` read the same in every ``avsc COMMAND --help``:

* ``--no-figures`` skips the figures (PNG and SVG) and nothing else; ``--no-report`` skips
  ``report.html`` and nothing else; ``--svg`` adds an SVG beside every PNG (``run``, ``soak``,
  ``compare``, ``sweep``, ``stability``, ``envelope``: PNG only without it).  A report written without the figures shows none
  (``avsc report DIR`` draws them later for a run folder).
* ``--workers N`` is the number of worker processes of a command that runs many runs.
* ``--duration SECONDS`` is the simulated time of a command that simulates: it sets
  ``simulation.duration`` (of every run, or every cell of a map).  Where it is a plain shorthand
  for ``--set simulation.duration=SECONDS`` (``run``, ``soak``, ``compare``, ``sweep``,
  ``tune``, ``robot``, ``drive``) it comes before the ``--set`` items, so that an explicit
  ``--set simulation.duration=...`` wins.
"""
from __future__ import annotations

import argparse
import math
from typing import Optional

from .._glossary import CLI

SCENARIO_HELP = "built-in name (see `avsc scenarios`) or path to a TOML file"
SET_HELP = (
    "override a key; VALUE is a TOML value: 1e-3, [0.5, 0.5, 0.5], true, 'text' (bare words are text); "
    "list entries by index: obstacles.0.radius=0.06, robot.q0.1=0.2 (repeatable)"
)
NO_FIGURES_HELP = "skip the figures (PNG and SVG)"
NO_FIGURES_REPORT_HELP = NO_FIGURES_HELP + "; report.html is then written without them"
NO_REPORT_HELP = "skip report.html (the figures are still written)"
SVG_HELP = "also write every figure as STEM.svg beside STEM.png (default: PNG only; the SVGs add about 60%% to the figures' time)"
WORKERS_HELP = "worker processes on this machine (default: all cores)"
QUIET_HELP = "no progress or summary"
DURATION_HELP = "simulated time [s]{each}: sets simulation.duration (default: {default})"


def out_help(suffix: str = "", note: str = "numbered -2, -3, ... if taken") -> str:
    """The help of ``--out`` for a command whose default folder is ``runs/NAME<suffix>``.

    Parameters
    ----------
    suffix : str
        The command's suffix (``"-soak"``, ...; ``""`` for ``run``), as given to
        :func:`avsc.cli.folders.output_folder`.
    note : str
        What happens when the default folder is taken.

    Returns
    -------
    str
    """
    return (f"folder to write; an earlier avsc output there is replaced (default: runs/NAME{suffix}, {note}; "
            "NAME is the scenario's name)")


@CLI
def add_scenario(p: argparse.ArgumentParser, note: str = "") -> None:
    """The positional ``scenario`` argument.

    Parameters
    ----------
    note : str
        Appended in parentheses (how the command uses the scenario), or ``""``.
    """
    p.add_argument("scenario", help=SCENARIO_HELP + (f" ({note})" if note else ""))


@CLI
def add_out(p: argparse.ArgumentParser, suffix: str = "", note: Optional[str] = None) -> None:
    """``--out DIR`` (see :func:`out_help`).

    Parameters
    ----------
    suffix : str
        The suffix of the default folder.
    note : str, optional
        What happens when the default folder is taken (default: it is numbered).
    """
    p.add_argument("--out", metavar="DIR", help=out_help(suffix) if note is None else out_help(suffix, note))


@CLI
def add_set(p: argparse.ArgumentParser, each: str = "") -> None:
    """``--set SECTION.KEY=VALUE`` (repeatable).

    Parameters
    ----------
    each : str
        What the overrides apply to (``"every run"``, ...), or ``""``.
    """
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help=SET_HELP + (f"; applies to {each}" if each else ""))


@CLI
def add_duration(p: argparse.ArgumentParser, default: Optional[float] = None, each: str = "") -> None:
    """``--duration SECONDS``: the simulated time.

    Parameters
    ----------
    default : float, optional
        The command's own default [s]; None keeps the scenario's ``simulation.duration``.
    each : str
        What the duration is of (``"per run"``, ``"per cell"``), or ``""``.
    """
    p.add_argument("--duration", type=float, default=default, metavar="SECONDS",
                   help=DURATION_HELP.format(each=f" {each}" if each else "",
                                             default="the scenario's" if default is None else f"{default:g}"))


@CLI
def add_workers(p: argparse.ArgumentParser, old: Optional[str] = None) -> None:
    """``--workers N``; ``old`` is an earlier spelling kept working, hidden from the help.

    Parameters
    ----------
    old : str, optional
        The earlier spelling (``"--jobs"``), or None.
    """
    p.add_argument("--workers", type=int, metavar="N", help=WORKERS_HELP)
    if old is not None:
        p.add_argument(old, dest="workers", type=int, metavar="N", help=argparse.SUPPRESS)


@CLI
def add_outputs(p: argparse.ArgumentParser, report: bool = True) -> None:
    """``--no-figures`` (and ``--no-report`` where the command writes ``report.html``).

    Parameters
    ----------
    report : bool
        The command writes a report: add ``--no-report`` too.
    """
    p.add_argument("--no-figures", action="store_true", help=NO_FIGURES_REPORT_HELP if report else NO_FIGURES_HELP)
    if report:
        p.add_argument("--no-report", action="store_true", help=NO_REPORT_HELP)


@CLI
def add_svg(p: argparse.ArgumentParser) -> None:
    """``--svg``: an SVG beside every PNG the command draws (a run's figures, a study's map).

    Without it a command writes its figures as PNG only (:func:`avsc.views.plots.figure_formats`).
    """
    p.add_argument("--svg", action="store_true", help=SVG_HELP)


@CLI
def add_quiet(p: argparse.ArgumentParser) -> None:
    """``-q/--quiet``."""
    p.add_argument("-q", "--quiet", action="store_true", help=QUIET_HELP)


def check_workers(workers: Optional[int]) -> None:
    """Refuse ``--workers`` below 1, in one line.

    Parameters
    ----------
    workers : int or None
        The parsed ``--workers`` (None: the default).

    Raises
    ------
    CliError
    """
    from .exits import CliError

    if workers is not None and workers < 1:
        raise CliError(f"--workers: must be >= 1; got {workers}")


def check_duration(duration: Optional[float]) -> None:
    """Refuse a ``--duration`` that is not a positive finite number of seconds, in one line.

    Parameters
    ----------
    duration : float or None
        The parsed ``--duration`` [s] (None: the default).

    Raises
    ------
    CliError
    """
    from .exits import CliError

    if duration is not None and not (math.isfinite(duration) and duration > 0.0):
        raise CliError(f"--duration: must be > 0 s and finite (it sets simulation.duration); got {duration:g}")


def overrides(args: argparse.Namespace) -> list[str]:
    """The ``--set`` items of a command, with ``--duration`` first as ``simulation.duration=...``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (its ``set`` and, where the command has it, ``duration``).

    Returns
    -------
    list of str
        ``section.key=value`` items for :func:`avsc.load_scenario`.
    """
    duration = getattr(args, "duration", None)
    check_duration(duration)
    return ([] if duration is None else [f"simulation.duration={duration!r}"]) + list(args.set)


def executor_for(spec: Optional[str]):
    """The executor of ``--cluster`` (:func:`avsc.studies.executors.open_executor`).

    Parameters
    ----------
    spec : str or None
        The ``--cluster`` value (``ADDRESS`` or ``local:N``); None for the process pool.

    Returns
    -------
    context manager
        Entering it gives ``None`` (the process pool) or a ``dask.distributed.Client``.
    """
    from ..studies.executors import open_executor

    return open_executor(spec)


def add_cluster_option(p: argparse.ArgumentParser) -> None:
    """``--cluster ADDRESS|local:N`` on a subcommand that runs many simulations.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The subcommand's parser.
    """
    p.add_argument(
        "--cluster",
        metavar="ADDRESS|local:N",
        help="run on a Dask cluster: a scheduler address (tcp://host:8786) or local:N, N single-threaded "
        "worker processes started here (needs avsc[cluster])",
    )

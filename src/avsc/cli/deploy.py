"""``avsc robot`` and ``avsc drive``: the plant in real time and :class:`avsc.Controller` against it.

See :mod:`avsc.deploy`.  Both write a run folder in the format of ``avsc run``
(default ``runs/NAME-robot`` and ``runs/NAME-drive``, numbered if taken, as
:mod:`avsc.cli.folders` says), and exit with the status of that run as ``avsc run`` does
(:func:`avsc.cli.main.exit_code`).
"""
from __future__ import annotations

import argparse


def cmd_robot(args: argparse.Namespace) -> int:
    """Serve the scenario's plant over UDP until its duration ends or the watchdog stops it.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed ``avsc robot`` arguments (:func:`add_deploy_parsers`): ``scenario``,
        ``set``, ``listen``, ``allow_remote``, ``token_file``, ``watchdog``, ``hold``,
        ``hold_filter_ms`` [ms], ``connect_timeout`` [s], ``out``,
        ``no_figures``, ``no_report``, ``quiet``, ``realtime``.

    Returns
    -------
    int
        The exit code of the run's status (:func:`avsc.cli.main.exit_code`): 0 ok, 1 diverged
        or a safe stop, 3 collided, 4 saturated.
    """
    from ..deploy.protocol import parse_address
    from ..deploy.robot import DeployError, run_robot
    from ..scenario import load_scenario
    from .folders import output_folder
    from .exits import CliError, exit_code
    from .options import overrides

    try:
        host, port = parse_address(args.listen)
    except ValueError as exc:
        raise CliError(f"--listen {exc}") from None
    sc = load_scenario(args.scenario, overrides(args))
    out = output_folder(args.out, args.scenario, "-robot", name=sc.name, quiet=args.quiet)
    try:
        rep = run_robot(sc, host, port, token_file=args.token_file, out=out, allow_remote=args.allow_remote,
                        watchdog=args.watchdog, hold=args.hold, hold_filter=args.hold_filter_ms * 1e-3,
                        connect_timeout=args.connect_timeout,
                        realtime=args.realtime, figures=not args.no_figures,
                        report=not args.no_report, quiet=args.quiet)
    except DeployError as exc:
        raise CliError(str(exc)) from None
    return exit_code(rep["status"])


def cmd_drive(args: argparse.Namespace) -> int:
    """Run the scenario's controller against an ``avsc robot``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed ``avsc drive`` arguments (:func:`add_deploy_parsers`): ``scenario``,
        ``set``, ``robot``, ``token_file``, ``out``, ``inject_drop``, ``inject_delay``,
        ``inject_delay_ms`` [ms], ``inject_seed``, ``inject_stall`` (``AT:MS`` strings), ``connect_timeout`` [s], ``no_figures``,
        ``no_report``, ``quiet``,
        ``realtime``.

    Returns
    -------
    int
        The exit code of the run's status (:func:`avsc.cli.main.exit_code`): 0 ok, 1 a safe stop
        of the robot or no packet from it for a while (``"link-lost"``), 3 collided, 4 saturated,
        130 interrupted (Ctrl-C).
    """
    from ..deploy.drive import run_drive
    from ..deploy.protocol import parse_address
    from ..scenario import load_scenario
    from .folders import output_folder
    from .exits import CliError, exit_code
    from .options import overrides

    try:
        host, port = parse_address(args.robot, scheme="udp")
        sc = load_scenario(args.scenario, overrides(args))
        out = output_folder(args.out, args.scenario, "-drive", name=sc.name, quiet=args.quiet)
        rep = run_drive(sc, host, port, token_file=args.token_file, out=out, drop_rate=args.inject_drop,
                        delay_rate=args.inject_delay, delay=args.inject_delay_ms * 1e-3, seed=args.inject_seed,
                        stalls=[_stall(v) for v in args.inject_stall], connect_timeout=args.connect_timeout,
                        realtime=args.realtime, figures=not args.no_figures,
                        report=not args.no_report, quiet=args.quiet)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    return exit_code(rep["status"])


def _stall(text: str) -> tuple[float, float]:
    """``AT:MS`` -> ``(at [s], duration [s])``; ValueError in one line."""
    at, sep, ms = text.partition(":")
    try:
        a, d = float(at), float(ms)
    except ValueError:
        a = d = float("nan")
    if not sep or not (a >= 0.0 and 0.0 < d <= 1e4):
        raise ValueError(f"--inject-stall {text!r}: expected AT:MS with AT >= 0 [s] and MS in (0, 10000] [ms]")
    return a, d * 1e-3


DRIVE_CONNECT_TIMEOUT_S = 120.0
"""``avsc drive --connect-timeout`` default [s]: as long as ``avsc robot`` waits for its controller."""


def _common(p) -> None:
    from .options import add_duration, add_outputs, add_quiet, add_set

    add_set(p)
    add_duration(p)
    add_outputs(p)
    add_quiet(p)
    p.add_argument("--realtime", type=int, nargs="?", const=50, metavar="PRIORITY",
                   help="run under SCHED_FIFO at PRIORITY (default 50) if permitted (root or CAP_SYS_NICE)")


def add_deploy_parsers(sub) -> None:
    """Register ``avsc robot`` and ``avsc drive`` on the CLI's subparsers.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The subparsers of the ``avsc`` parser (from ``add_subparsers``); each new parser
        sets ``func`` to :func:`cmd_robot` or :func:`cmd_drive`.
    """
    from .exits import EXIT_HELP

    rb = sub.add_parser("robot", help="run the scenario's plant in real time, driven by torques over UDP",
                        epilog=EXIT_HELP)
    from .options import add_out, add_scenario

    add_scenario(rb)
    rb.add_argument("--listen", default="127.0.0.1:47017", metavar="HOST:PORT",
                    help="UDP address to serve (default 127.0.0.1:47017; loopback only unless --allow-remote)")
    rb.add_argument("--allow-remote", action="store_true",
                    help="allow a non-loopback --listen address (the protocol is neither authenticated nor encrypted)")
    rb.add_argument("--token-file", required=True, metavar="PATH", help="write the session token here (mode 0600)")
    rb.add_argument("--watchdog", type=int, default=20, metavar="N",
                    help="safe stop after N periods without a valid torque (default 20)")
    rb.add_argument("--hold", choices=("filtered", "last"), default="filtered",
                    help="what a period without its torque gets: the low-pass filtered on-time torque (default) "
                         "or the newest torque received")
    rb.add_argument("--hold-filter-ms", type=float, default=10.0, metavar="MS",
                    help="time constant of the --hold filtered low-pass filter [ms] (default 10)")
    rb.add_argument("--connect-timeout", type=float, default=120.0, metavar="SECONDS",
                    help="wait at most SECONDS for a controller to open the session (default 120)")
    add_out(rb, "-robot")
    _common(rb)
    rb.set_defaults(func=cmd_robot)
    dr = sub.add_parser("drive", help="run avsc.Controller against an `avsc robot`, over UDP", epilog=EXIT_HELP)
    add_scenario(dr, "the controller's side of it")
    dr.add_argument("--robot", required=True, metavar="udp://HOST:PORT", help="the robot's address")
    dr.add_argument("--token-file", required=True, metavar="PATH", help="the session token written by `avsc robot`")
    add_out(dr, "-drive")
    dr.add_argument("--inject-drop", type=float, default=0.0, metavar="P",
                    help="fault injection: withhold a torque packet with probability P")
    dr.add_argument("--inject-delay", type=float, default=0.0, metavar="P",
                    help="fault injection: delay a torque packet with probability P")
    dr.add_argument("--inject-delay-ms", type=float, default=5.0, metavar="MS", help="the injected delay [ms] (default 5)")
    dr.add_argument("--inject-seed", type=int, default=0, help="seed of the fault injection (default 0)")
    dr.add_argument("--inject-stall", action="append", default=[], metavar="AT:MS",
                    help="fault injection: at the first state of time >= AT [s], stop reading for MS ms "
                         "(repeatable)")
    dr.add_argument("--connect-timeout", type=float, default=DRIVE_CONNECT_TIMEOUT_S, metavar="SECONDS",
                    help="wait at most SECONDS for the robot's first state, then fail in one line "
                         f"(default {DRIVE_CONNECT_TIMEOUT_S:g}: a robot started at the same time may still be compiling)")
    _common(dr)
    dr.set_defaults(func=cmd_drive)

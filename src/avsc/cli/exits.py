"""Exit statuses of the CLI and the one user-error type: how a command ends.

Every command that ends with one run (``run``, ``soak``, ``robot``, ``drive``) exits with
:func:`exit_code` of that run's status; a :class:`CliError` is printed as one line and exits
:data:`EXIT_USAGE`.
"""
from __future__ import annotations

import sys
from pathlib import Path

EXIT_OK = 0
EXIT_DIVERGED = 1
"""The run stopped early: diverged, or (``avsc robot`` / ``avsc drive``) a safe stop."""
EXIT_USAGE = 2
EXIT_COLLIDED = 3
"""The run finished, but a link entered an obstacle (``"collided"``)."""
EXIT_SATURATED = 4
"""The run finished, but a motor was at its torque limit in more than 1 % of the control periods
after the settle time (``"saturated"``, :mod:`avsc.sim.saturation`)."""
EXIT_INTERRUPTED = 130

EXIT_CODES = {"ok": EXIT_OK, "diverged": EXIT_DIVERGED, "safe-stop": EXIT_DIVERGED, "link-lost": EXIT_DIVERGED,
              "collided": EXIT_COLLIDED,
              "saturated": EXIT_SATURATED, "interrupted": EXIT_INTERRUPTED}
"""The exit status of a command that ends with one run (``run``, ``soak``, ``robot``, ``drive``), by
the run's status (:data:`avsc.results.outcomes.STATUSES`, and a deploy's ``"safe-stop"`` and
``"link-lost"``)."""
EXIT_HELP = ("exit status: 0 ok, 1 diverged (robot, drive: or a safe stop; drive: or no packet from the robot), "
             "2 bad input (nothing written), "
             "3 collided, 4 saturated (a motor at its torque limit in more than 1 % of the periods after the "
             "settle time), 130 interrupted (Ctrl-C)")
"""The epilog of ``avsc COMMAND --help`` of those commands: the codes of :data:`EXIT_CODES`."""


class CliError(Exception):
    """A user error: printed as one line, exit status 2."""


def exit_code(status: str) -> int:
    """The exit status of a command that ends with one run, from the run's status (:data:`EXIT_CODES`).

    Parameters
    ----------
    status : str
        The run's final status (``metrics.json``'s ``status``).

    Returns
    -------
    int
        0 ok, 1 diverged or a safe stop, 3 collided, 4 saturated, 130 interrupted; 1 for any
        other status (a run that did not finish).
    """
    return EXIT_CODES.get(status, EXIT_DIVERGED)


def _exit_status(res, out: Path) -> int:
    """Exit status of a finished run (:func:`exit_code`), saying on stderr why it is not 0."""
    if res.status == "interrupted":
        print(f"avsc: {res.message}; partial run kept in {out}", file=sys.stderr)
    elif res.status in ("collided", "saturated"):
        print(f"avsc: {res.status}: {res.message}", file=sys.stderr)
    elif res.status != "ok":
        print(f"avsc: {res.message}", file=sys.stderr)
    return exit_code(res.status)

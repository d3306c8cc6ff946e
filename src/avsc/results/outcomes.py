"""The words that say how a run ended: its status, and its outcome in the envelope study.

Kept here, with the other things measured from a run, so that the metrics, the commands and
the studies that read a status (compare, sweep, stability, tune, envelope, the report) share
one definition, and the view that draws the envelope map (:mod:`avsc.views.envelope_plot`)
shares :data:`OUTCOMES` without importing the study.
"""

OUTCOMES = ("avoided", "collided", "lost tracking", "diverged")
"""Every outcome, in the order of the envelope map's colour scale."""

STATUSES = ("ok", "collided", "saturated", "diverged", "interrupted", "error")
"""Every run status of ``metrics.json``:

``"ok"``
    the simulation reached its duration and no link ever entered an obstacle;
``"collided"``
    the simulation reached its duration, but some clearance was negative (a link entered an
    obstacle; ``first_collision_time_s`` and ``collided_links`` say when and which);
``"saturated"``
    the simulation reached its duration without a collision, but some motor was at its torque
    limit in more than 1 % of the control periods after the settle time
    (:mod:`avsc.sim.saturation`): the law chatters between the limits;
``"diverged"``
    the simulation stopped early on a non-finite or runaway state;
``"interrupted"``
    stopped by Ctrl-C;
``"error"``
    the run raised (a study's row; no run folder).
"""

FINISHED = ("ok", "collided", "saturated")
"""The statuses of a simulation that reached its duration (stable, whatever the clearance)."""


def run_status(status: str, collision: bool) -> str:
    """The status of a run: the simulation's own status, ``"collided"`` if it finished with a collision.

    Parameters
    ----------
    status : str
        How the simulation ended (``"ok"``, ``"diverged"``, ``"interrupted"``, ...).
    collision : bool
        Whether some logged clearance was negative.

    Returns
    -------
    str
        ``"collided"`` for a run that finished (``"ok"``) with a collision, else ``status``:
        a diverged or interrupted run keeps its status, its ``collision`` key tells the rest.
    """
    return "collided" if status == "ok" and collision else status


def collision_message(first_time_s: float, links) -> str:
    """The one-line ``message`` of a collided run.

    Parameters
    ----------
    first_time_s : float
        First logged time with a negative clearance [s].
    links : sequence of int
        The links (1-based) that had a negative clearance.
    """
    which = ", ".join(map(str, links))
    return f"a link entered an obstacle: first at t = {first_time_s:g} s, link(s) {which}"


SATURATED_FRACTION = 0.01
"""A finished run with a motor at its limit in more than this fraction of the control periods after
the settle time is ``"saturated"`` (:mod:`avsc.sim.saturation`)."""


def saturation_message(summary: dict) -> str:
    """The one-line ``message`` of a ``"saturated"`` run.

    Parameters
    ----------
    summary : dict
        :func:`avsc.results.metrics.saturation_summary` of the run.
    """
    return (f"a motor was at its torque limit in {100 * summary['saturated_fraction_after_settle']:.1f} % of the "
            f"control periods after t = {summary['settle_time_s']:g} s (more than "
            f"{100 * SATURATED_FRACTION:g} %), largest torque step {summary['max_torque_step_after_settle_Nm']:.3g} N m "
            "per period: the law chatters between the limits")

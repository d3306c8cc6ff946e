"""The words that say how a run ended: its status, and its outcome in the envelope study.

Kept here, with the other things measured from a run, so that the metrics, the commands and
the studies that read a status (compare, sweep, stability, tune, envelope, the report) share
one definition, and the view that draws the envelope map (:mod:`avsc.views.envelope_plot`)
shares :data:`OUTCOMES` without importing the study.
"""
import math

import numpy as np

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


def collision_message(first_time_s: float, links, depth_m=None) -> str:
    """The one-line ``message`` of a collided run.

    Parameters
    ----------
    first_time_s : float
        First time with a negative clearance [s].
    links : sequence of int
        The links (1-based) that had a negative clearance.
    depth_m : float, optional
        How deep the first contact went [m] (None: not known).
    """
    which = ", ".join(map(str, links))
    deep = "" if depth_m is None else f", {depth_m * 1e3:.3g} mm deep"
    return f"a link entered an obstacle: first at t = {first_time_s:g} s{deep}, link(s) {which}"


SATURATED_FRACTION = 0.01
"""A finished run with a motor at its limit in more than this fraction of the control periods after
the settle time is ``"saturated"`` (:mod:`avsc.sim.saturation`)."""


def is_saturated(status: str, summary: dict) -> bool:
    """Whether a run that ended ``status`` with these saturation figures is ``"saturated"``.

    Only a run that finished ``"ok"`` can be: a collided, diverged or interrupted run keeps its status.

    Parameters
    ----------
    status : str
        How the run ended before saturation is looked at (``"ok"``, ``"collided"``, ...).
    summary : dict
        :func:`avsc.results.metrics.saturation_summary` of the run (or metrics that hold its keys).

    Returns
    -------
    bool
        ``status == "ok"`` and a motor at its limit in more than :data:`SATURATED_FRACTION` of the
        periods after the settle time (False when nothing was counted: the fraction is NaN).
    """
    return status == "ok" and summary["saturated_fraction_after_settle"] > SATURATED_FRACTION


def saturation_line(met: dict) -> str:
    """One line of a run's per-period saturation metrics, as the commands print it (:mod:`avsc.sim.saturation`).

    Parameters
    ----------
    met : dict
        The run's metrics (``settle_time_s``, ``saturated_fraction_after_settle``,
        ``max_torque_step_after_settle_Nm``).
    """
    frac = met.get("saturated_fraction_after_settle", math.nan)
    if not frac == frac:                       # NaN: nothing counted after the settle time
        return f"torque limits: no control period after t = {met.get('settle_time_s', math.nan):g} s"
    return (f"torque limits: a motor at its limit in {100 * frac:.2f} % of the periods after "
            f"t = {met['settle_time_s']:g} s, largest torque step {met['max_torque_step_after_settle_Nm']:.3g} N m")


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


def contact_summary(c, period: float) -> dict:
    """The metrics of a contact record: the first contact's time, depth and link, the deepest penetration.

    Parameters
    ----------
    c : (7,) array_like or None
        The record of :mod:`avsc.sim.contact` (None: the run did not keep one, e.g. a run
        folder read back).
    period : float
        The control period [s].

    Returns
    -------
    dict
        ``first_contact_time_s`` [s], ``first_contact_depth_m`` [m], ``first_contact_link``
        (1-based), ``max_penetration_m`` [m] and ``contact_periods_s`` (periods in contact
        times the period) [s]; None / 0 where there was no contact; an empty dict for ``c``
        None.
    """
    if c is None:
        return {}
    c = np.asarray(c, float)
    hit = not math.isnan(c[0])
    return {
        "first_contact_time_s": float(c[0]) if hit else None,
        "first_contact_depth_m": float(c[1]) if hit else None,
        "first_contact_link": int(c[4]) if hit else None,
        "max_penetration_m": float(c[3]),
        "contact_periods_s": float(c[6]) * period,
    }

"""The words that say how a run ended: its status, and its outcome in the envelope study.

Kept here, with the other things measured from a run, so that the metrics, the commands and
the studies that read a status (compare, sweep, stability, tune, envelope, the report) share
one definition, and the view that draws the envelope map (:mod:`avsc.views.envelope_plot`)
shares :data:`OUTCOMES` without importing the study.
"""

OUTCOMES = ("avoided", "collided", "lost tracking", "diverged")
"""Every outcome, in the order of the envelope map's colour scale."""

STATUSES = ("ok", "collided", "diverged", "interrupted", "error")
"""Every run status of ``metrics.json``:

``"ok"``
    the simulation reached its duration and no link ever entered an obstacle;
``"collided"``
    the simulation reached its duration, but some clearance was negative (a link entered an
    obstacle; ``first_collision_time_s`` and ``collided_links`` say when and which);
``"diverged"``
    the simulation stopped early on a non-finite or runaway state;
``"interrupted"``
    stopped by Ctrl-C;
``"error"``
    the run raised (a study's row; no run folder).
"""

FINISHED = ("ok", "collided")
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

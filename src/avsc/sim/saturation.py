"""Torque saturation counted per control period, inside the compiled loops.

The planar loop (:mod:`avsc.sim.loop`) and the spatial one (:mod:`avsc.sim.spatial_loop`)
carry :data:`SAT_FIELDS` accumulators in their ``acc`` array, from offset ``o``
(:func:`saturation_offset`)::

    acc[o]      the settle time t_s [s] (written before the run: settle_time)
    acc[o + 1]  control periods with t >= t_s
    acc[o + 2]  of them, the periods with some motor at its torque limit (|tau_j| >= limit_j)
    acc[o + 3]  the largest change of a torque from one period to the next, max_j |tau_j(k) - tau_j(k-1)|,
                over the periods with t >= t_s [N m]

Counted on the torque applied (after the controller's clip, a delay and the actuators'
limits), at every period, not at the logged samples.  :func:`~avsc.results.metrics.saturation_summary` turns them
into the metrics ``saturated_fraction_after_settle`` and ``max_torque_step_after_settle_Nm``
(:func:`avsc.results.metrics.saturation_summary`), and a finished run that spends more than
:data:`avsc.results.outcomes.SATURATED_FRACTION` of its periods after ``t_s`` with a motor at its
limit ends ``"saturated"`` (:data:`avsc.results.outcomes.STATUSES`).
"""
from __future__ import annotations

from numba import njit

SAT_FIELDS = 4
"""Accumulators of :func:`count_saturation` in the loops' ``acc``."""
SETTLE_TIME_MAX = 20.0
"""The settle time is ``min(SETTLE_TIME_MAX, duration / 2)`` [s]: 20 s on long runs, the second half on short ones."""


def settle_time(duration: float) -> float:
    """``t_s = min(20 s, duration / 2)`` [s]: when saturation starts to count.

    Parameters
    ----------
    duration : float
        The run's ``simulation.duration`` [s].
    """
    return min(SETTLE_TIME_MAX, duration / 2.0)


def saturation_offset(spatial: bool, n: int) -> int:
    """Where the saturation accumulators start in a loop's ``acc``.

    Parameters
    ----------
    spatial : bool
        The spatial loop (``acc = [energy, variation, saturation...]``) or the planar one
        (``acc = [energy, variation, tau_prev (n), saturation...]``).
    n : int
        Number of joints.
    """
    return 2 if spatial else 2 + n


@njit(cache=True, inline="always")
def count_saturation(acc, o, t, tau, prev, p0, limit, first):
    """Add one control period at ``t`` [s] to the saturation accumulators ``acc[o : o + 4]``.

    Parameters
    ----------
    acc : float array, in/out
        The loop's accumulators (module docstring); ``acc[o]`` is the settle time.
    o : int
        Offset of the saturation accumulators.
    t : float
        The period's time [s].
    tau : (n,) float array
        The torque applied over the period [N m].
    prev : float array
        Holds the torque of the previous period [N m] at ``prev[p0 : p0 + n]`` (unused on the first).
    p0 : int
        Where it starts in ``prev``.
    limit : (n,) float array
        The motors' limits [N m] (inf: none).
    first : bool
        Whether this is the run's first period (no previous torque).
    """
    if t < acc[o]:
        return
    n = tau.shape[0]
    at = False
    step = 0.0
    for j in range(n):
        if abs(tau[j]) >= limit[j]:
            at = True
        if not first:
            step = max(step, abs(tau[j] - prev[p0 + j]))
    acc[o + 1] += 1.0
    if at:
        acc[o + 2] += 1.0
    acc[o + 3] = max(acc[o + 3], step)


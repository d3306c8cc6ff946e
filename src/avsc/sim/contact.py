"""Contact seen at every control period, on the true state: the first contact's time and depth.

The logged clearances are sampled every ``log_every`` periods (10 ms by default), so a link can
enter an obstacle and leave it between two log rows unseen.  Both loops
(:func:`avsc.sim.loop.run_chunk_ws`, the planar MuJoCo engine and
:func:`avsc.sim.spatial_loop.run_spatial_chunk`) call :func:`record_contact` at every control
period with the smallest clearance of the true state over every obstacle-link pair, and keep
the record below in the loop state (``contact``, :data:`CONTACT_SLOTS` floats)::

    [0] t_first       time of the first period in contact [s] (NaN: never)
    [1] depth_first   deepest penetration during the first contact, until every clearance is
                      positive again [m]
    [2] in_first      1 while the first contact lasts
    [3] depth_max     deepest penetration of the run [m]
    [4] link_first    link of the first contact (1-based; 0: none)
    [5] obst_first    obstacle of the first contact (1-based; 0: none)
    [6] periods       control periods in contact

:func:`avsc.results.outcomes.contact_summary` turns it into the metrics' keys.
"""
from __future__ import annotations

import numpy as np
from numba import njit

CONTACT_SLOTS = 7
"""Floats of the contact record (module docstring)."""


def new_contact() -> np.ndarray:
    """An empty contact record (no contact yet), (:data:`CONTACT_SLOTS`,) float array."""
    c = np.zeros(CONTACT_SLOTS)
    c[0] = np.nan
    return c


@njit(cache=True, inline="always")
def record_contact(c, o, t, d, link, obst):
    """Add one control period to the record ``c[o:o + CONTACT_SLOTS]``.

    Parameters
    ----------
    c : float array, in/out
        Holds the record from index ``o`` on.
    o : int
        Offset of the record in ``c``.
    t : float
        Time of the period [s].
    d : float
        The smallest clearance of the true state over the obstacle-link pairs [m].
    link, obst : int
        The pair of that clearance (0-based link and obstacle).
    """
    if d < 0.0:
        if np.isnan(c[o]):
            c[o] = t
            c[o + 2] = 1.0
            c[o + 4] = link + 1.0
            c[o + 5] = obst + 1.0
        if c[o + 2] != 0.0 and -d > c[o + 1]:
            c[o + 1] = -d
        if -d > c[o + 3]:
            c[o + 3] = -d
        c[o + 6] += 1.0
    elif not np.isnan(c[o]):
        c[o + 2] = 0.0

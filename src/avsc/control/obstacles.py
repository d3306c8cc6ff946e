"""Obstacle motions: position and velocity as functions of time.

Each obstacle is a circle of radius ``R`` [m].  Its motion is packed in a row
of 8 floats ``[kind, px, py, vx, vy, amp, f, phase]``:

============  ====  =============================================================
kind          code  position at time t
============  ====  =============================================================
``paper``     0     eq. (49): ``(px, py + amp (1 - |sin(pi f t)|))``; the paper has
                    ``px = 0.1, py = 0, amp = 0.2 m, f = fo = 0.5 Hz``
``static``    1     ``(px, py)``
``linear``    2     ``(px, py) + (vx, vy) t``
``circular``  3     ``(px, py) + amp (cos(2 pi f t + phase), sin(2 pi f t + phase))``
============  ====  =============================================================
"""
from __future__ import annotations

import numpy as np
from numba import njit
from .._glossary import ARM

KINDS = {"paper": 0, "static": 1, "linear": 2, "circular": 3}


@njit(cache=True)
@ARM
def obstacle_state(row, t, pos, vel):
    """Position (2,) [m] and velocity (2,) [m/s] of one obstacle at time ``t`` [s].

    For eq. (49) the velocity jumps at the kinks ``sin(pi f t) = 0``
    (t = 0, 2, 4, ... s for f = 0.5 Hz); the right-hand derivative is used there.

    Parameters
    ----------
    row : (8,) float array
        Packed motion of one obstacle (:func:`avsc.sim.models.build_models`).
    pos : (2,) float array
        Output: position [m].
    vel : (2,) float array
        Output: velocity [m/s].
    """
    kind = int(row[0])
    if kind == 0:
        # |sin(pi f t)| = sin(pi u) with u the fractional part of f t, snapped to 0
        # just below an integer so that the kinks use the right-hand derivative
        ft = row[6] * t
        u = ft - np.floor(ft)
        if u > 1.0 - 1e-9:
            u = 0.0
        pos[0] = row[1]
        pos[1] = row[2] + row[5] * (1.0 - np.sin(np.pi * u))
        vel[0] = 0.0
        vel[1] = -row[5] * np.pi * row[6] * np.cos(np.pi * u)
    elif kind == 1:
        pos[0] = row[1]
        pos[1] = row[2]
        vel[0] = 0.0
        vel[1] = 0.0
    elif kind == 2:
        pos[0] = row[1] + row[3] * t
        pos[1] = row[2] + row[4] * t
        vel[0] = row[3]
        vel[1] = row[4]
    else:
        w = 2.0 * np.pi * row[6]
        ph = w * t + row[7]
        pos[0] = row[1] + row[5] * np.cos(ph)
        pos[1] = row[2] + row[5] * np.sin(ph)
        vel[0] = -row[5] * w * np.sin(ph)
        vel[1] = row[5] * w * np.cos(ph)


def obstacle_path(row: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions (m, 2) and velocities (m, 2) of one obstacle at times ``t`` (m,).

    Parameters
    ----------
    row : (8,) float array
        Packed motion of one obstacle.
    t : (m,) float array
        Times [s].
    """
    row = np.ascontiguousarray(row, dtype=float)
    t = np.atleast_1d(np.asarray(t, dtype=float))
    pos = np.empty((t.size, 2))
    vel = np.empty((t.size, 2))
    for k, tk in enumerate(t):
        obstacle_state(row, float(tk), pos[k], vel[k])
    return pos, vel

"""Obstacle motions in 3-D: spheres moving as the planar circles do (:mod:`avsc.control.obstacles`).

Each sphere's motion is packed in a row of 19 floats
``[kind, p (3), v (3), amp, f, phase, d (3), e1 (3), e2 (3)]`` with ``d`` the unit direction of the
bounce, ``e1`` a unit vector normal to the orbit's axis ``a`` and ``e2 = a x e1``:

============  ====  ==============================================================
kind          code  position at time t
============  ====  ==============================================================
``paper``     0     eq. (49) along ``d``: ``p + amp (1 - |sin(pi f t)|) d``
``static``    1     ``p``
``linear``    2     ``p + v t``
``circular``  3     ``p + amp (cos(2 pi f t + phase) e1 + sin(2 pi f t + phase) e2)``
============  ====  ==============================================================

With ``d = y`` and ``a = z`` (``e1 = x``, ``e2 = y``) the motions are the planar ones in x-y.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .obstacles import KINDS
from .._glossary import ARM

ROW = 19


def orbit_frame(axis) -> tuple[np.ndarray, np.ndarray]:
    """Unit ``e1, e2`` (3,) spanning the plane normal to ``axis``: ``e1`` is x projected (y if x is the axis).

    Parameters
    ----------
    axis : (3,) array_like
        The orbit's axis ``a`` (any non-zero length; normalised here).

    Returns
    -------
    e1, e2 : (3,) float arrays
        Orthonormal, with ``e2 = a x e1``.
    """
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    ref = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = ref - (ref @ a) * a
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(a, e1)


def pack_obstacle(ob) -> np.ndarray:
    """The row (19,) of one validated :class:`avsc.scenario.Obstacle` with 3-entry position and velocity.

    Parameters
    ----------
    ob : avsc.scenario.Obstacle
        A validated obstacle with 3-entry ``position`` [m], ``velocity`` [m/s],
        ``direction`` and ``axis``; ``amplitude`` [m], ``frequency`` [Hz], ``phase`` [rad].

    Returns
    -------
    (19,) float array
        ``[kind, p (3), v (3), amp, f, phase, d (3), e1 (3), e2 (3)]`` (module docstring).
    """
    d = np.asarray(ob.direction, float)
    e1, e2 = orbit_frame(ob.axis)
    return np.array([KINDS[ob.motion], *ob.position, *ob.velocity, ob.amplitude, ob.frequency, ob.phase,
                     *(d / np.linalg.norm(d)), *e1, *e2])


@njit(cache=True)
@ARM
def sphere_state(row, t, pos, vel):
    """Position (3,) [m] and velocity (3,) [m/s] of one sphere at ``t`` [s] (row of :func:`pack_obstacle`).

    At the bounce's kinks the right-hand derivative is used, as in the planar motion.

    Parameters
    ----------
    row : (19,) float array
        The packed motion (:func:`pack_obstacle`).
    pos : (3,) float array, out
        Centre [m] at ``t``.
    vel : (3,) float array, out
        Velocity [m/s] at ``t``.
    """
    kind = int(row[0])
    if kind == 0:
        ft = row[8] * t
        u = ft - np.floor(ft)
        if u > 1.0 - 1e-9:
            u = 0.0
        s = row[7] * (1.0 - np.sin(np.pi * u))
        ds = -row[7] * np.pi * row[8] * np.cos(np.pi * u)
        for a in range(3):
            pos[a] = row[1 + a] + s * row[10 + a]
            vel[a] = ds * row[10 + a]
    elif kind == 1:
        for a in range(3):
            pos[a] = row[1 + a]
            vel[a] = 0.0
    elif kind == 2:
        for a in range(3):
            pos[a] = row[1 + a] + row[4 + a] * t
            vel[a] = row[4 + a]
    else:
        w = 2.0 * np.pi * row[8]
        ph = w * t + row[9]
        c, s = np.cos(ph), np.sin(ph)
        for a in range(3):
            pos[a] = row[1 + a] + row[7] * (c * row[13 + a] + s * row[16 + a])
            vel[a] = row[7] * w * (-s * row[13 + a] + c * row[16 + a])

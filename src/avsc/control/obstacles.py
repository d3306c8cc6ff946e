"""Obstacle motions, for every arm: centre and velocity as functions of time.

Each obstacle is a sphere of radius ``R`` [m] (a circle in a planar arm's x-y plane).  Its
motion is packed in a row of 19 floats ``[kind, p (3), v (3), amp, f, phase, d (3), e1 (3),
e2 (3)]``, with ``d`` the unit direction of the bounce, ``e1`` a unit vector normal to the
orbit's axis ``a`` and ``e2 = a x e1``:

============  ====  ==============================================================
kind          code  centre at time t
============  ====  ==============================================================
``paper``     0     eq. (49) along ``d``: ``p + amp (1 - |sin(pi f t)|) d``; the paper has
                    ``p = (0.1, 0), d = +y, amp = 0.2 m, f = fo = 0.5 Hz``
``static``    1     ``p``
``linear``    2     ``p + v t``
``circular``  3     ``p + amp (cos(2 pi f t + phase) e1 + sin(2 pi f t + phase) e2)``
============  ====  ==============================================================

A planar arm's obstacles have ``z = 0`` (:func:`pack_obstacle` fills the third entry of a
2-entry position or velocity with 0), ``d`` in the x-y plane and ``a = z``
(``e1 = x, e2 = y``), and :func:`obstacle_state` writes their first two coordinates only: the
same compiled function moves the obstacles of both kinds of arm.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .._glossary import ARM

KINDS = {"paper": 0, "static": 1, "linear": 2, "circular": 3}
ROW = 19
"""Floats per packed obstacle motion (module docstring)."""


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
    """The row (19,) of one validated :class:`avsc.scenario.Obstacle`.

    Parameters
    ----------
    ob : avsc.scenario.Obstacle
        A validated obstacle: ``position`` [m] and ``velocity`` [m/s] of 2 entries (planar
        arms: z = 0) or 3, ``direction`` and ``axis``; ``amplitude`` [m], ``frequency`` [Hz],
        ``phase`` [rad].

    Returns
    -------
    (19,) float array
        ``[kind, p (3), v (3), amp, f, phase, d (3), e1 (3), e2 (3)]`` (module docstring).
    """
    p = [*ob.position, 0.0][:3]
    v = [*ob.velocity, 0.0, 0.0][:3]
    d = np.asarray(ob.direction, float)
    e1, e2 = orbit_frame(ob.axis)
    return np.array([KINDS[ob.motion], *p, *v, ob.amplitude, ob.frequency, ob.phase,
                     *(d / np.linalg.norm(d)), *e1, *e2])


def pack_obstacles(obstacles) -> np.ndarray:
    """The rows (m, 19) of a scenario's obstacles (:func:`pack_obstacle`).

    Parameters
    ----------
    obstacles : list of avsc.scenario.Obstacle
        The validated obstacles (``scenario.obstacles``), planar or spatial.
    """
    return np.array([pack_obstacle(ob) for ob in obstacles], float).reshape(len(obstacles), ROW)


@njit(cache=True)
@ARM
def obstacle_state(row, t, pos, vel):
    """Centre (dim,) [m] and velocity (dim,) [m/s] of one obstacle at ``t`` [s] (row of :func:`pack_obstacle`).

    ``dim`` is 3 on a spatial arm, 2 on a planar one (the x-y coordinates).  At the kinks of
    eq. (49), ``sin(pi f t) = 0`` (t = 0, 2, 4, ... s for f = 0.5 Hz), the right-hand
    derivative is used.

    Parameters
    ----------
    row : (19,) float array
        The packed motion (:func:`pack_obstacle`).
    pos : (dim,) float array, out
        Centre [m] at ``t``.
    vel : (dim,) float array, out
        Velocity [m/s] at ``t``.
    """
    kind = int(row[0])
    dim = pos.shape[0]
    if kind == 0:
        # |sin(pi f t)| = sin(pi u) with u the fractional part of f t, snapped to 0
        # just below an integer so that the kinks use the right-hand derivative
        ft = row[8] * t
        u = ft - np.floor(ft)
        if u > 1.0 - 1e-9:
            u = 0.0
        s = row[7] * (1.0 - np.sin(np.pi * u))
        ds = -row[7] * np.pi * row[8] * np.cos(np.pi * u)
        for a in range(dim):
            pos[a] = row[1 + a] + s * row[10 + a]
            vel[a] = ds * row[10 + a]
    elif kind == 1:
        for a in range(dim):
            pos[a] = row[1 + a]
            vel[a] = 0.0
    elif kind == 2:
        for a in range(dim):
            pos[a] = row[1 + a] + row[4 + a] * t
            vel[a] = row[4 + a]
    else:
        w = 2.0 * np.pi * row[8]
        ph = w * t + row[9]
        c, s = np.cos(ph), np.sin(ph)
        for a in range(dim):
            pos[a] = row[1 + a] + row[7] * (c * row[13 + a] + s * row[16 + a])
            vel[a] = row[7] * w * (-s * row[13 + a] + c * row[16 + a])


def obstacle_path(row: np.ndarray, t: np.ndarray, dim: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Centres (k, dim) [m] and velocities (k, dim) [m/s] of one obstacle at times ``t`` (k,) [s].

    Parameters
    ----------
    row : (19,) float array
        Packed motion of one obstacle (:func:`pack_obstacle`).
    t : (k,) float array
        Times [s].
    dim : int, default 2
        Coordinates: 2 (a planar arm's x-y) or 3.
    """
    row = np.ascontiguousarray(row, dtype=float)
    t = np.atleast_1d(np.asarray(t, dtype=float))
    pos = np.empty((t.size, dim))
    vel = np.empty((t.size, dim))
    for k, tk in enumerate(t):
        obstacle_state(row, float(tk), pos[k], vel[k])
    return pos, vel
